#include "core/coupling.hpp"

#include <cmath>
#include <algorithm>
#include <array>
#include <stdexcept>

namespace lbdem {

using namespace d3q15;

template <class T>
ParticleCoupling<T>::ParticleCoupling(Fluid<T>& fluid, Particles& particles, int bin, bool galilean)
    : fl_(fluid), p_(particles),
      mapper_(fluid.shape().nx, fluid.shape().ny, fluid.shape().nz, !fluid.params().walls, bin),
      galilean_(galilean) {
  if (fl_.params().scheme != Scheme::AA)
    throw std::invalid_argument("particles need the AA streaming scheme (lattice.scheme = \"aa\")");
  const Shape& s = fl_.shape();
  owner_.assign(std::size_t(s.interior()), -1);
  owner_prev_ = owner_;
}

template <class T>
Eigen::Vector3d ParticleCoupling<T>::lever(int i, double x, double y, double z) const {
  const Shape& s = fl_.shape();
  const double Ly = fl_.params().walls ? 1e300 : s.ny;
  return {min_image(x - p_.x[i], s.nx), min_image(y - p_.y[i], Ly), min_image(z - p_.z[i], s.nz)};
}

template <class T>
Eigen::Vector3d ParticleCoupling<T>::surface_velocity(int i, const Eigen::Vector3d& r) const {
  return p_.velocity(i) + p_.omega(i).cross(r);
}

template <class T>
void ParticleCoupling<T>::remap() {
  owner_prev_.swap(owner_);
  mapper_.map(p_, owner_.data());
  // The first map only marks the cells a particle starts in: their fluid is not
  // handed over (the particle's own velocity was set by the caller).
  const bool first = !mapped_;
  mapped_ = true;
  ++remaps_;
  build_covered();
  handle_changes(first);
}

template <class T>
void ParticleCoupling<T>::build_covered() {
  const Shape& s = fl_.shape();
  // Covered flags in the bulk kernels' row length (nxv; ghost/padding cells: 0).
  covered_.assign(std::size_t(s.nxv) * s.ny * s.nz, 0);
  LBDEM_HOST_FOR
  for (long r = 0; r < long(s.ny) * s.nz; ++r)
    for (int x = 0; x < s.nx; ++x) covered_[std::size_t(s.nxv) * r + x] = owner_[long(s.nx) * r + x] >= 0;
  if (exec::kChunkSkip && chunk_skip_) {
    constexpr int W = int(64 / sizeof(T));
    const int nch = s.nxv / W;
    full_.assign(std::size_t(nch) * s.ny * s.nz, 0);
    LBDEM_HOST_FOR
    for (long r = 0; r < long(s.ny) * s.nz; ++r)
      for (int c = 0; c < nch; ++c) {
        bool all = true;
        for (int x = c * W; x < (c + 1) * W && all; ++x) all = covered_[std::size_t(s.nxv) * r + x] != 0;
        full_[std::size_t(nch) * r + c] = all;
      }
  }
}

template <class T>
void ParticleCoupling<T>::handle_changes(bool first) {
  const Shape& s = fl_.shape();
  // Cover / uncover, in cell order (deterministic). Natural layout: slot q of the cell.
  const std::size_t n = p_.size();
  impulse_f_.assign(3 * n, 0.0);
  impulse_t_.assign(3 * n, 0.0);
  fl_.download();
  T* f = fl_.populations();
  const long cells = s.cells;
  const bool per_y = !fl_.params().walls;
  // Changed cells, found row-parallel, then handled in cell order.
  const long rows = long(s.ny) * s.nz;
  std::vector<std::vector<long>> changed(rows);
  LBDEM_HOST_FOR
  for (long r = 0; r < rows; ++r)
    for (int x = 0; x < s.nx; ++x) {
      const long m = x + long(s.nx) * r;
      if (owner_[m] != owner_prev_[m]) changed[r].push_back(m);
    }
  for (long r = 0; r < rows; ++r)
    for (const long m : changed[r]) {
        const int x = int(m % s.nx), y = int((m / s.nx) % s.ny), z = int(m / (long(s.nx) * s.ny));
        const int now = owner_[m], before = owner_prev_[m];
        const long c = s.idx(x, y, z);
        if (before < 0 && !first) {  // newly covered: its momentum goes to the particle
          Eigen::Vector3d j(0, 0, 0);
          for (int q = 0; q < Q; ++q) j += double(f[q * cells + c]) * Eigen::Vector3d(cx[q], cy[q], cz[q]);
          const Eigen::Vector3d r = lever(now, x + 0.5, y + 0.5, z + 0.5);
          const Eigen::Vector3d t = r.cross(j);
          for (int d = 0; d < 3; ++d) { impulse_f_[3 * now + d] += j[d]; impulse_t_[3 * now + d] += t[d]; }
        }
        if (now < 0) {  // uncovered: refill at the surface velocity of the particle it left
          double rho = 0;
          int count = 0;
          const bool extrapolate = refill_ == Refill::Extrapolated;
          std::array<double, Q> neq{};
          for (int q = 1; q < Q; ++q) {
            const int X = ((x + cx[q]) % s.nx + s.nx) % s.nx, Z = ((z + cz[q]) % s.nz + s.nz) % s.nz;
            int Y = y + cy[q];
            if (per_y) Y = (Y + s.ny) % s.ny;
            if (Y < 0 || Y >= s.ny) continue;
            const long mn = X + long(s.nx) * (Y + long(s.ny) * Z);
            if (owner_[mn] >= 0 || owner_prev_[mn] >= 0) continue;
            const long cn = s.idx(X, Y, Z);
            double r = 1;
            for (int k = 0; k < Q; ++k) r += double(f[k * cells + cn]);
            rho += r;
            ++count;
            if (extrapolate) {  // the neighbour's f - f_eq(rho_n, u_n) (shifted populations)
              double jx = 0, jy = 0, jz = 0;
              for (int k = 0; k < Q; ++k) {
                const double fk = double(f[k * cells + cn]);
                jx += fk * cx[k]; jy += fk * cy[k]; jz += fk * cz[k];
              }
              const double ux = jx / r, uy = jy / r, uz = jz / r;
              for (int k = 0; k < Q; ++k)
                neq[k] += double(f[k * cells + cn]) -
                          equilibrium_shifted<double>(k, r - 1, r, ux, uy, uz, ux * ux + uy * uy + uz * uz);
            }
          }
          rho = count ? rho / count : 1.0;
          if (count)
            for (double& v : neq) v /= count;
          const Eigen::Vector3d r = lever(before, x + 0.5, y + 0.5, z + 0.5);
          const Eigen::Vector3d u = surface_velocity(before, r);
          for (int q = 0; q < Q; ++q)
            f[q * cells + c] = T(equilibrium_shifted<double>(q, rho - 1, rho, u.x(), u.y(), u.z(), u.squaredNorm()) +
                                 neq[q]);
          const Eigen::Vector3d j = rho * u, t = r.cross(j);
          for (int d = 0; d < 3; ++d) { impulse_f_[3 * before + d] -= j[d]; impulse_t_[3 * before + d] -= t[d]; }
        }
      }
  fl_.upload();
  build_links();
}

// Links: a row-parallel pass finds, for every fluid cell, the directions whose
// neighbour is covered (a bit mask); rows are then filled in cell order and the
// links are grouped by particle with a stable counting sort, so each particle's
// links keep cell order and every sum over them is deterministic.
template <class T>
void ParticleCoupling<T>::build_links() {
  const Shape& s = fl_.shape();
  const std::size_t n = p_.size();
  const bool per_y = !fl_.params().walls;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  const long rows = long(ny) * nz;
  mask_.resize(std::size_t(s.interior()));
  row_count_.assign(rows + 1, 0);
  post_count_.assign(rows + 1, 0);
  all_count_.assign(rows + 1, 0);
  // A row's links run inside the kernel only if the row and all rows it can link
  // into are swept by the same thread (OpenMP static partition of the ny*nz rows):
  // covered cells store back what they loaded, which must not interleave with a
  // link write from another thread. Rows on periodic boundary planes need the
  // ghost fill / fold first. Either way the same rule is applied, so results do
  // not depend on which pass (or how many threads) applied a link.
  const int nthreads = exec::kRowFusion ? exec::max_threads() : 1;
  auto chunk = [&](long row) {  // libgomp static schedule: nthreads contiguous blocks
    const long q = rows / nthreads, rem = rows % nthreads;
    const long big = (q + 1) * rem;
    return row < big ? row / (q + 1) : rem + (row - big) / std::max(1L, q);
  };
  auto post_row = [&](long r, int y, int z) {
    if (z == 0 || z == nz - 1 || (per_y && (y == 0 || y == ny - 1))) return true;
    const long c = chunk(r);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        const int Y = y + dy;
        if (Y < 0 || Y >= ny) continue;
        if (chunk(Y + long(ny) * (z + dz)) != c) return true;
      }
    return false;
  };
  const int* own = owner_.data();
  // Covered flags with one ghost layer (periodic copies in x, z and, without walls, y),
  // so that the mask pass below is shifted byte loads with no wrap-around branches.
  const long gx = nx + 2, gxy = gx * (ny + 2);
  cov_ghost_.assign(std::size_t(gxy) * (nz + 2), 0);
  auto G = [&](int x, int y, int z) { return (x + 1) + gx * (y + 1) + gxy * (z + 1); };
  LBDEM_HOST_FOR
  for (long r = 0; r < rows; ++r) {
    const int y = int(r % ny), z = int(r / ny);
    unsigned char* g = &cov_ghost_[G(0, y, z)];
    const int* o = own + long(nx) * r;
    for (int x = 0; x < nx; ++x) g[x] = o[x] >= 0;
    g[-1] = g[nx - 1];
    g[nx] = g[0];
  }
  for (int z = 0; z < nz; ++z)
    if (per_y) {
      std::copy_n(&cov_ghost_[G(-1, ny - 1, z)], gx, &cov_ghost_[G(-1, -1, z)]);
      std::copy_n(&cov_ghost_[G(-1, 0, z)], gx, &cov_ghost_[G(-1, ny, z)]);
    }
  std::copy_n(&cov_ghost_[G(-1, -1, nz - 1)], gxy, &cov_ghost_[G(-1, -1, -1)]);
  std::copy_n(&cov_ghost_[G(-1, -1, 0)], gxy, &cov_ghost_[G(-1, -1, nz)]);
  const unsigned char* cg = cov_ghost_.data();
  LBDEM_HOST_FOR
  for (long r = 0; r < rows; ++r) {
    const int y = int(r % ny), z = int(r / ny);
    const unsigned char* nb[Q];
    for (int q = 0; q < Q; ++q) nb[q] = cg + G(cx[q], y + cy[q], z + cz[q]);
    long count = 0, count_post = 0;
    const bool plane_row = post_row(r, y, z);
    const long base = long(nx) * r;
    for (int x = 0; x < nx; ++x) {
      unsigned m = 0;
      for (int q = 1; q < Q; ++q) m |= unsigned(nb[q][x]) << q;
      if (nb[0][x]) m = 0;  // covered cells have no links
      mask_[base + x] = static_cast<unsigned short>(m);
      if (plane_row || x == 0 || x == nx - 1) count_post += __builtin_popcount(m);
      else count += __builtin_popcount(m);
    }
    row_count_[r + 1] = count;
    post_count_[r + 1] = count_post;
    all_count_[r + 1] = count + count_post;
  }
  for (long r = 0; r < rows; ++r) all_count_[r + 1] += all_count_[r];
  // Fused links (fluid cell off the periodic boundary planes) first, grouped by row;
  // then the boundary-plane links, which run after the ghost fill / fold.
  for (long r = 0; r < rows; ++r) row_count_[r + 1] += row_count_[r];
  n_fused_ = row_count_[rows];
  post_count_[0] = n_fused_;
  for (long r = 0; r < rows; ++r) post_count_[r + 1] += post_count_[r];
  const long total = post_count_[rows];
  tmp_cell_.resize(total); tmp_xyz_.resize(3 * total); tmp_dir_.resize(total); tmp_pid_.resize(total);
  canon_.resize(total);  // canonical (cell order) position -> array index
  LBDEM_HOST_FOR
  for (long r = 0; r < rows; ++r) {
    const int y = int(r % ny), z = int(r / ny);
    long kf = row_count_[r], kp = post_count_[r], kc = all_count_[r];
    const bool plane_row = post_row(r, y, z);
    const long base = long(nx) * r;
    for (int x = 0; x < nx; ++x) {
      const unsigned m = mask_[base + x];
      if (!m) continue;
      long& k = (plane_row || x == 0 || x == nx - 1) ? kp : kf;
      for (int q = 1; q < Q; ++q) {
        if (!(m & (1u << q))) continue;
        const int X = x + cx[q] < 0 ? nx - 1 : (x + cx[q] >= nx ? 0 : x + cx[q]);
        const int Y = (y + cy[q] + ny) % ny, Z = (z + cz[q] + nz) % nz;
        tmp_cell_[k] = s.idx(x, y, z);
        tmp_xyz_[3 * k] = x; tmp_xyz_[3 * k + 1] = y; tmp_xyz_[3 * k + 2] = z;
        tmp_dir_[k] = q;
        tmp_pid_[k] = own[X + long(nx) * (Y + long(ny) * Z)];
        canon_[kc++] = k;
        ++k;
      }
    }
  }
  link_cell_.swap(tmp_cell_); link_xyz_.swap(tmp_xyz_); link_dir_.swap(tmp_dir_); link_pid_.swap(tmp_pid_);
  link_start_.assign(n + 1, 0);
  for (long k = 0; k < total; ++k) ++link_start_[link_pid_[k] + 1];
  for (std::size_t i = 0; i < n; ++i) link_start_[i + 1] += link_start_[i];
  std::vector<long> next(link_start_.begin(), link_start_.end() - 1);
  link_perm_.resize(total);
  for (long kc = 0; kc < total; ++kc) {  // canonical order: independent of the pass split
    const long k = canon_[kc];
    link_perm_[next[link_pid_[k]]++] = k;
  }
  link_out_.resize(6 * std::size_t(total));
}

template <class T>
void ParticleCoupling<T>::reduce(bool with_impulse) {
  const std::size_t n = p_.size();
  step_f_.assign(3 * n, 0.0);
  step_t_.assign(3 * n, 0.0);
  step_s_.assign(n, {});
  // Links are read in canonical (cell) order, split into a fixed number of chunks
  // (not the thread count): each chunk sums force, torque and stresslet per particle
  // in cell order, then the chunks are added in chunk order. Sequential reads of the
  // link outputs, and the same bits at any thread count.
  constexpr int kChunks = 16;
  constexpr int W = 15;  // F (3), T (3), S (9)
  const long total = long(canon_.size());
  chunk_acc_.assign(std::size_t(kChunks) * n * W, 0.0);
  LBDEM_HOST_FOR
  for (int c = 0; c < kChunks; ++c) {
    double* A = chunk_acc_.data() + std::size_t(c) * n * W;
    const long k0 = total * c / kChunks, k1 = total * (c + 1) / kChunks;
    for (long kc = k0; kc < k1; ++kc) {
      const long k = canon_[kc];
      const double* o = &link_out_[6 * k];
      double* a = A + std::size_t(W) * link_pid_[k];
      a[0] += o[0]; a[1] += o[1]; a[2] += o[2];
      a[3] += o[4] * o[2] - o[5] * o[1];
      a[4] += o[5] * o[0] - o[3] * o[2];
      a[5] += o[3] * o[1] - o[4] * o[0];
      for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v) a[6 + 3 * u + v] += o[3 + u] * o[v];
    }
  }
  LBDEM_HOST_FOR
  for (long i = 0; i < long(n); ++i) {
    double acc[W] = {};
    for (int c = 0; c < kChunks; ++c) {
      const double* a = chunk_acc_.data() + (std::size_t(c) * n + i) * W;
      for (int w = 0; w < W; ++w) acc[w] += a[w];
    }
    for (int d = 0; d < 3; ++d) {
      step_f_[3 * i + d] = acc[d] + (with_impulse ? impulse_f_[3 * i + d] : 0.0);
      step_t_[3 * i + d] = acc[3 + d] + (with_impulse ? impulse_t_[3 * i + d] : 0.0);
    }
    for (int k = 0; k < 9; ++k) step_s_[i][k] = acc[6 + k];
  }
  // Average over the last two steps (damps the oscillation that map changes cause).
  if (!have_prev_) { prev_f_ = step_f_; prev_t_ = step_t_; prev_s_ = step_s_; have_prev_ = true; }
  for (std::size_t i = 0; i < n; ++i) {
    p_.fx[i] = 0.5 * (step_f_[3 * i] + prev_f_[3 * i]);
    p_.fy[i] = 0.5 * (step_f_[3 * i + 1] + prev_f_[3 * i + 1]);
    p_.fz[i] = 0.5 * (step_f_[3 * i + 2] + prev_f_[3 * i + 2]);
    p_.tx[i] = 0.5 * (step_t_[3 * i] + prev_t_[3 * i]);
    p_.ty[i] = 0.5 * (step_t_[3 * i + 1] + prev_t_[3 * i + 1]);
    p_.tz[i] = 0.5 * (step_t_[3 * i + 2] + prev_t_[3 * i + 2]);
    for (int k = 0; k < 9; ++k) p_.stresslet[i][k] = 0.5 * (step_s_[i][k] + prev_s_[i][k]);
  }
  prev_f_ = step_f_; prev_t_ = step_t_; prev_s_ = step_s_;
}

template <class T>
void ParticleCoupling<T>::step() {
  const bool even = fl_.time() % 2 == 0;
  bool remapped = false;
  if (even) {
    if (!mapped_ || since_map_ >= remap_every_ || (remap_distance_ > 0 && moved_ > remap_distance_)) {
      remap();
      remapped = true;
      since_map_ = 0;
      moved_ = 0;
      need_links_ = false;
    } else if (need_links_) {  // restored between maps: the links of the restored owner map
      build_covered();
      build_links();
      need_links_ = false;
    }
  }
  LinkView lv{long(link_dir_.size()), link_cell_.data(), link_xyz_.data(), link_dir_.data(), link_pid_.data()};
  RigidView rv{p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
               p_.wx.data(), p_.wy.data(), p_.wz.data()};
  const FusedLinks fused{covered_.data(), row_count_.data(), lv, rv, !fl_.params().walls, galilean_,
                         link_out_.data(), exec::kChunkSkip && chunk_skip_ && !full_.empty() ? full_.data() : nullptr};
  fl_.set_fused_links(&fused);
  const Layout lay = fl_.step();
  fl_.set_fused_links(nullptr);
  // Links on the periodic boundary planes: after the ghost fill / fold.
  particle_bounce_back(fl_.populations(), fl_.shape(), !fl_.params().walls, lay, lv, rv,
                       link_out_.data(), galilean_, n_fused_, lv.n);
  reduce(remapped);
  // Bound on how far any particle surface moved this step (for the remap schedule).
  double m = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double v = std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    const double w = std::sqrt(p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
    m = std::max(m, v + w * std::max(p_.r1[i], p_.r2[i]));
  }
  moved_ += m;
  ++since_map_;
  if (dem_) {
    dem_->advance(1.0);
    return;
  }
  const Shape& s = fl_.shape();
  integrate_rigid_bodies(p_, 1.0, {double(s.nx), double(s.ny), double(s.nz)},
                         {true, !fl_.params().walls, true});
}

template <class T>
typename ParticleCoupling<T>::State ParticleCoupling<T>::state() const {
  State s;
  s.owner = owner_;
  s.prev_f = prev_f_;
  s.prev_t = prev_t_;
  for (const auto& a : prev_s_) s.prev_s.insert(s.prev_s.end(), a.begin(), a.end());
  s.have_prev = have_prev_;
  s.mapped = mapped_;
  s.since_map = since_map_;
  s.moved = moved_;
  return s;
}

template <class T>
void ParticleCoupling<T>::restore(const State& s) {
  if (s.owner.size() != owner_.size())
    throw std::runtime_error("checkpoint: the owner map does not match this grid");
  owner_ = s.owner;
  prev_f_ = s.prev_f;
  prev_t_ = s.prev_t;
  prev_s_.assign(s.prev_s.size() / 9, {});
  for (std::size_t i = 0; i < prev_s_.size(); ++i)
    for (int k = 0; k < 9; ++k) prev_s_[i][k] = s.prev_s[9 * i + k];
  have_prev_ = s.have_prev;
  mapped_ = s.mapped;
  since_map_ = s.since_map;
  moved_ = s.moved;
  // The next step either remaps (owner_ becomes the previous map, as it was) or
  // rebuilds the links of owner_ first.
  need_links_ = mapped_;
}

template class ParticleCoupling<double>;
template class ParticleCoupling<float>;

}  // namespace lbdem
