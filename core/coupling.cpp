#include "core/coupling.hpp"

#include <cmath>
#include <algorithm>
#include <stdexcept>

namespace lbdem {

using namespace d3q15;

template <class T>
ParticleCoupling<T>::ParticleCoupling(Fluid<T>& fluid, Particles& particles, int bin, bool galilean)
    : fl_(fluid), p_(particles), bin_(bin), galilean_(galilean) {
  if (fl_.params().scheme != Scheme::AA)
    throw std::invalid_argument("particles need the AA streaming scheme (lattice.scheme = \"aa\")");
  const Shape& s = fl_.shape();
  nbx_ = (s.nx + bin - 1) / bin;
  nby_ = (s.ny + bin - 1) / bin;
  nbz_ = (s.nz + bin - 1) / bin;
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
void ParticleCoupling<T>::update_geometry() {
  const std::size_t n = p_.size();
  R_.resize(9 * n);
  inv1_.resize(n);
  inv2_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d R = p_.orientation(i).toRotationMatrix();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) R_[9 * i + 3 * a + b] = R(a, b);
    inv1_[i] = 1.0 / (p_.r1[i] * p_.r1[i]);
    inv2_[i] = 1.0 / (p_.r2[i] * p_.r2[i]);
  }
}

// Candidate lists: every bin that a particle's bounding sphere (plus one cell)
// reaches, with periodic images in x and z; particles ascend within a bin.
template <class T>
void ParticleCoupling<T>::rebuild_bins() {
  const Shape& s = fl_.shape();
  const int nb = nbx_ * nby_ * nbz_;
  std::vector<std::vector<int>> lists(nb);
  const int dims[3] = {s.nx, s.ny, s.nz};
  const bool per_y = !fl_.params().walls;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double c[3] = {p_.x[i], p_.y[i], p_.z[i]};
    const double Rb = p_.bounding_radius(i) + 1.0;
    std::vector<int> bins[3];
    for (int d = 0; d < 3; ++d) {
      const int lo = int(std::floor(c[d] - Rb)), hi = int(std::floor(c[d] + Rb));
      for (int cell = lo; cell <= hi; ++cell) {
        int w = cell;
        if (d != 1 || per_y) w = ((cell % dims[d]) + dims[d]) % dims[d];
        else if (cell < 0 || cell >= dims[1]) continue;
        const int b = w / bin_;
        if (bins[d].empty() || bins[d].back() != b) bins[d].push_back(b);
      }
      std::sort(bins[d].begin(), bins[d].end());
      bins[d].erase(std::unique(bins[d].begin(), bins[d].end()), bins[d].end());
    }
    for (int bz : bins[2])
      for (int by : bins[1])
        for (int bx : bins[0]) lists[bx + nbx_ * (by + nby_ * bz)].push_back(int(i));
  }
  bin_start_.assign(nb + 1, 0);
  for (int b = 0; b < nb; ++b) bin_start_[b + 1] = bin_start_[b] + int(lists[b].size());
  bin_list_.resize(bin_start_[nb]);
  for (int b = 0; b < nb; ++b)
    std::copy(lists[b].begin(), lists[b].end(), bin_list_.begin() + bin_start_[b]);
}

template <class T>
void ParticleCoupling<T>::remap() {
  const Shape& s = fl_.shape();
  update_geometry();
  rebuild_bins();
  owner_prev_.swap(owner_);
  SpheroidView sv{p_.x.data(), p_.y.data(), p_.z.data(), R_.data(), inv1_.data(), inv2_.data(),
                  int(p_.size())};
  BinView bv{bin_, nbx_, nby_, nbz_, bin_start_.data(), bin_list_.data()};
  map_particles_to_cells(owner_.data(), s.nx, s.ny, s.nz, !fl_.params().walls, sv, bv);

  // Cover / uncover, in cell order (deterministic). Natural layout: slot q of the cell.
  const std::size_t n = p_.size();
  impulse_f_.assign(3 * n, 0.0);
  impulse_t_.assign(3 * n, 0.0);
  fl_.download();
  T* f = fl_.populations();
  const long cells = s.cells;
  const bool per_y = !fl_.params().walls;
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y)
      for (int x = 0; x < s.nx; ++x) {
        const long m = x + long(s.nx) * (y + long(s.ny) * z);
        const int now = owner_[m], before = owner_prev_[m];
        if (now == before) continue;
        const long c = s.idx(x, y, z);
        if (before < 0) {  // newly covered: its momentum goes to the particle
          Eigen::Vector3d j(0, 0, 0);
          for (int q = 0; q < Q; ++q) j += double(f[q * cells + c]) * Eigen::Vector3d(cx[q], cy[q], cz[q]);
          const Eigen::Vector3d r = lever(now, x + 0.5, y + 0.5, z + 0.5);
          const Eigen::Vector3d t = r.cross(j);
          for (int d = 0; d < 3; ++d) { impulse_f_[3 * now + d] += j[d]; impulse_t_[3 * now + d] += t[d]; }
        }
        if (now < 0) {  // uncovered: refill at the surface velocity of the particle it left
          double rho = 0;
          int count = 0;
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
          }
          rho = count ? rho / count : 1.0;
          const Eigen::Vector3d r = lever(before, x + 0.5, y + 0.5, z + 0.5);
          const Eigen::Vector3d u = surface_velocity(before, r);
          for (int q = 0; q < Q; ++q)
            f[q * cells + c] = T(equilibrium_shifted<double>(q, rho - 1, rho, u.x(), u.y(), u.z(), u.squaredNorm()));
          const Eigen::Vector3d j = rho * u, t = r.cross(j);
          for (int d = 0; d < 3; ++d) { impulse_f_[3 * before + d] -= j[d]; impulse_t_[3 * before + d] -= t[d]; }
        }
      }
  fl_.upload();
  build_links();
}

// Links grouped by particle: for particle i, every fluid cell in its bounding box
// with a neighbour owned by i, in box order. Each particle's list is independent.
template <class T>
void ParticleCoupling<T>::build_links() {
  const Shape& s = fl_.shape();
  const std::size_t n = p_.size();
  std::vector<std::vector<long>> cell(n);
  std::vector<std::vector<int>> xyz(n), dir(n);
  const bool per_y = !fl_.params().walls;
  LBDEM_HOST_FOR
  for (long i = 0; i < long(n); ++i) {
    const double Rb = p_.bounding_radius(i) + 1.0;
    const int x0 = int(std::floor(p_.x[i] - Rb)), x1 = int(std::floor(p_.x[i] + Rb));
    int y0 = int(std::floor(p_.y[i] - Rb)), y1 = int(std::floor(p_.y[i] + Rb));
    if (!per_y) { y0 = std::max(0, y0); y1 = std::min(s.ny - 1, y1); }
    const int z0 = int(std::floor(p_.z[i] - Rb)), z1 = int(std::floor(p_.z[i] + Rb));
    for (int zz = z0; zz <= z1; ++zz)
      for (int yy = y0; yy <= y1; ++yy)
        for (int xx = x0; xx <= x1; ++xx) {
          const int x = ((xx % s.nx) + s.nx) % s.nx, z = ((zz % s.nz) + s.nz) % s.nz,
                    y = ((yy % s.ny) + s.ny) % s.ny;
          if (owner_[x + long(s.nx) * (y + long(s.ny) * z)] >= 0) continue;
          for (int q = 1; q < Q; ++q) {
            int Y = y + cy[q];
            if (per_y) Y = (Y + s.ny) % s.ny;
            if (Y < 0 || Y >= s.ny) continue;
            const int X = ((x + cx[q]) % s.nx + s.nx) % s.nx, Z = ((z + cz[q]) % s.nz + s.nz) % s.nz;
            if (owner_[X + long(s.nx) * (Y + long(s.ny) * Z)] != int(i)) continue;
            cell[i].push_back(s.idx(x, y, z));
            xyz[i].insert(xyz[i].end(), {x, y, z});
            dir[i].push_back(q);
          }
        }
  }
  link_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) link_start_[i + 1] = link_start_[i] + long(cell[i].size());
  const long total = link_start_[n];
  link_cell_.resize(total); link_xyz_.resize(3 * total); link_dir_.resize(total); link_pid_.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    const long o = link_start_[i];
    std::copy(cell[i].begin(), cell[i].end(), link_cell_.begin() + o);
    std::copy(xyz[i].begin(), xyz[i].end(), link_xyz_.begin() + 3 * o);
    std::copy(dir[i].begin(), dir[i].end(), link_dir_.begin() + o);
    std::fill(link_pid_.begin() + o, link_pid_.begin() + o + long(cell[i].size()), int(i));
  }
  link_out_.assign(6 * std::size_t(total), 0.0);
}

template <class T>
void ParticleCoupling<T>::reduce(bool with_impulse) {
  const std::size_t n = p_.size();
  step_f_.assign(3 * n, 0.0);
  step_t_.assign(3 * n, 0.0);
  step_s_.assign(n, {});
  LBDEM_HOST_FOR
  for (long i = 0; i < long(n); ++i) {
    double F[3] = {0, 0, 0}, Tq[3] = {0, 0, 0}, S[9] = {};
    for (long k = link_start_[i]; k < link_start_[i + 1]; ++k) {
      const double* o = &link_out_[6 * k];
      for (int d = 0; d < 3; ++d) F[d] += o[d];
      Tq[0] += o[4] * o[2] - o[5] * o[1];
      Tq[1] += o[5] * o[0] - o[3] * o[2];
      Tq[2] += o[3] * o[1] - o[4] * o[0];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) S[3 * a + b] += o[3 + a] * o[b];
    }
    for (int d = 0; d < 3; ++d) {
      step_f_[3 * i + d] = F[d] + (with_impulse ? impulse_f_[3 * i + d] : 0.0);
      step_t_[3 * i + d] = Tq[d] + (with_impulse ? impulse_t_[3 * i + d] : 0.0);
    }
    for (int k = 0; k < 9; ++k) step_s_[i][k] = S[k];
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
  if (even) remap();
  const Layout lay = fl_.step();
  LinkView lv{long(link_dir_.size()), link_cell_.data(), link_xyz_.data(), link_dir_.data(), link_pid_.data()};
  RigidView rv{p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
               p_.wx.data(), p_.wy.data(), p_.wz.data()};
  particle_bounce_back(fl_.populations(), fl_.shape(), !fl_.params().walls, lay, lv, rv,
                       link_out_.data(), galilean_);
  reduce(even);
  const Shape& s = fl_.shape();
  integrate_rigid_bodies(p_, 1.0, {double(s.nx), double(s.ny), double(s.nz)},
                         {true, !fl_.params().walls, true});
}

template class ParticleCoupling<double>;
template class ParticleCoupling<float>;

}  // namespace lbdem
