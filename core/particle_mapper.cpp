#include "core/particle_mapper.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/exec.hpp"

namespace lbdem {

ParticleMapper::ParticleMapper(int nx, int ny, int nz, bool periodic_y, int bin)
    : nx_(nx), ny_(ny), nz_(nz), bin_(bin), nbx_((nx + bin - 1) / bin), nby_((ny + bin - 1) / bin),
      nbz_((nz + bin - 1) / bin), periodic_y_(periodic_y) {}

void ParticleMapper::update_geometry(const Particles& p) {
  const std::size_t n = p.size();
  R_.resize(9 * n);
  inv1_.resize(n);
  inv2_.resize(n);
  rmax2_.resize(n);
  row_.resize(kRowCoeffs * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d R = p.orientation(i).toRotationMatrix();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) R_[9 * i + 3 * a + b] = R(a, b);
    inv1_[i] = 1.0 / (p.r1[i] * p.r1[i]);
    inv2_[i] = 1.0 / (p.r2[i] * p.r2[i]);
    rmax2_[i] = p.bounding_radius(i) * p.bounding_radius(i);
    // Q(d) = sum_m D_m (R^T d)_m^2 along a row d = (t, dy, dz): coefficients of
    // t^2, t dy, t dz, dy^2, dy dz, dz^2 (kernels/particle_map.hpp)
    const double D[3] = {inv1_[i], inv1_[i], inv2_[i]};
    double a = 0, hy = 0, hz = 0, gyy = 0, gyz = 0, gzz = 0;
    for (int m = 0; m < 3; ++m) {
      const double ux = R(0, m), uy = R(1, m), uz = R(2, m);
      a += D[m] * ux * ux;
      hy += D[m] * ux * uy;
      hz += D[m] * ux * uz;
      gyy += D[m] * uy * uy;
      gyz += D[m] * uy * uz;
      gzz += D[m] * uz * uz;
    }
    const double c[kRowCoeffs] = {a, 1.0 / a, hy, hz, gyy, gyz, gzz};
    std::copy_n(c, kRowCoeffs, row_.data() + kRowCoeffs * i);
  }
}

void ParticleMapper::axis_bins(const Particles& p, std::size_t i, int d, std::vector<int>& out) const {
  const int dims[3] = {nx_, ny_, nz_};
  const double c[3] = {p.x[i], p.y[i], p.z[i]};
  const double Rb = p.bounding_radius(i) + 1.0;
  out.clear();
  const int lo = int(std::floor(c[d] - Rb)), hi = int(std::floor(c[d] + Rb));
  for (int cell = lo; cell <= hi; ++cell) {
    int w = cell;
    if (d != 1 || periodic_y_) w = ((cell % dims[d]) + dims[d]) % dims[d];
    else if (cell < 0 || cell >= dims[1]) continue;
    const int b = w / bin_;
    if (out.empty() || out.back() != b) out.push_back(b);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

namespace {
// CSR lists of particles per bin, particles ascending within a bin (counting sort:
// one pass counts, one fills in particle order). for_bins(i, emit) calls emit(b)
// for every bin b of particle i.
template <class ForBins>
void bin_lists(std::size_t n, int nb, ForBins&& for_bins, std::vector<int>& start, std::vector<int>& list) {
  start.assign(nb + 1, 0);
  for (std::size_t i = 0; i < n; ++i) for_bins(i, [&](int b) { ++start[b + 1]; });
  for (int b = 0; b < nb; ++b) start[b + 1] += start[b];
  list.resize(start[nb]);
  std::vector<int> next(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) for_bins(i, [&](int b) { list[next[b]++] = int(i); });
}
}  // namespace

// Candidate lists: every bin that a particle's bounding sphere (plus one cell)
// reaches, with periodic images in x and z.
void ParticleMapper::rebuild_bins(const Particles& p) {
  bin_lists(p.size(), nbx_ * nby_ * nbz_, [&](std::size_t i, auto&& emit) {
    for (int d = 0; d < 3; ++d) axis_bins(p, i, d, tmp_[d]);
    for (int bz : tmp_[2])
      for (int by : tmp_[1])
        for (int bx : tmp_[0]) emit(bx + nbx_ * (by + nby_ * bz));
  }, bin_start_, bin_list_);
}

// The same per (y, z) column of bins (all x), for the row kernel.
void ParticleMapper::rebuild_columns(const Particles& p) {
  bin_lists(p.size(), nby_ * nbz_, [&](std::size_t i, auto&& emit) {
    axis_bins(p, i, 1, tmp_[1]);
    axis_bins(p, i, 2, tmp_[2]);
    for (int bz : tmp_[2])
      for (int by : tmp_[1]) emit(by + nby_ * bz);
  }, col_start_, col_list_);
}

// Per row, in ascending order, the particles that the row kernel would not reject
// (its bounding-circle test, then its discriminant test), each test loosened by a
// margin far above rounding, so that the lists hold every particle the kernel
// accepts and the map does not change (test Mapping.RowIntervalsEqualPerCellGather);
// at phi = 0.4 about 15 particles per row instead of ~47 in the bounding-sphere
// columns (perf-reports/2026-12-17-session13-packed-benchmarks.md). A particle's
// rows are those of its exact bounding box in y and z (half-width
// sqrt(r1^2 - (r1^2 - r2^2) n_k^2) along axis k, n the symmetry axis).
// The lists are made for each body grown by the skin s (a Verlet skin): the box
// half-widths and the bounding circle by s, the row quadratic's level from 1 to
// (1 + s / r_min)^2, since E + B(s) lies inside (1 + s / r_min) E for a convex
// body E that holds the ball B(r_min) (E + B(s) in E + (s / r_min) E). They stay
// valid while no point of any body has moved more than s since they were made
// (lists_valid).
void ParticleMapper::rebuild_rows(const Particles& p) {
  const long n = long(p.size());
  const int ny = ny_, nz = nz_;
  const double Ly = periodic_y_ ? ny : 1e300, Lz = nz;
  auto range = [](double c, double w, int dim, bool periodic, int& lo, int& hi) {
    // cells k with centre k + 0.5 within w (plus a margin) of c
    lo = int(std::floor(c - w - 0.5 - 1e-6));
    hi = int(std::ceil(c + w - 0.5 + 1e-6));
    if (periodic) {
      if (hi - lo + 1 >= dim) { lo = 0; hi = dim - 1; }
    } else {
      lo = std::max(lo, 0);
      hi = std::min(hi, dim - 1);
    }
  };
  cap_start_.assign(n + 1, 0);
  pair_n_.assign(n, 0);
  // particle i's rows: y in [y0, y1], z in [z0, z1] (unwrapped)
  const double sk = skin_;
  auto box = [&](long i, int& y0, int& y1, int& z0, int& z1) {
    const double* R = R_.data() + 9 * i;
    const double d2 = p.r1[i] * p.r1[i] - p.r2[i] * p.r2[i];
    const double wy = std::sqrt(std::max(0.0, p.r1[i] * p.r1[i] - d2 * R[5] * R[5]));
    const double wz = std::sqrt(std::max(0.0, p.r1[i] * p.r1[i] - d2 * R[8] * R[8]));
    range(p.y[i], wy + sk, ny, periodic_y_, y0, y1);
    range(p.z[i], wz + sk, nz, true, z0, z1);
  };
  for (long i = 0; i < n; ++i) {
    int y0, y1, z0, z1;
    box(i, y0, y1, z0, z1);
    cap_start_[i + 1] = cap_start_[i] + std::max(0, y1 - y0 + 1) * long(std::max(0, z1 - z0 + 1));
  }
  pair_row_.resize(std::size_t(cap_start_[n]));
  LBDEM_HOST_FOR
  for (long i = 0; i < n; ++i) {
    int y0, y1, z0, z1;
    box(i, y0, y1, z0, z1);
    const double* qc = row_.data() + kRowCoeffs * i;
    const double a = qc[0];
    const double rb = std::sqrt(rmax2_[i]) + sk, rb2 = rb * rb;
    const double level = (1.0 + sk / std::min(p.r1[i], p.r2[i])) * (1.0 + sk / std::min(p.r1[i], p.r2[i]));
    int* out = pair_row_.data() + cap_start_[i];
    int k = 0;
    for (int zz = z0; zz <= z1; ++zz) {
      const int z = zz < 0 ? zz + nz : (zz >= nz ? zz - nz : zz);
      const double dz = min_image(z + 0.5 - p.z[i], Lz);
      for (int yy = y0; yy <= y1; ++yy) {
        const int y = yy < 0 ? yy + ny : (yy >= ny ? yy - ny : yy);
        const double dy = min_image(y + 0.5 - p.y[i], Ly);
        // the kernel's tests (kernels/particle_map.cpp), loosened
        if (dy * dy + dz * dz >= rb2 * (1 + 1e-9) + 1e-9) continue;
        const double h = qc[2] * dy + qc[3] * dz, g1 = (qc[4] * dy + 2.0 * qc[5] * dz) * dy + qc[6] * dz * dz - level;
        if (h * h - a * g1 < -2e-9 * a - 1e-12) continue;
        out[k++] = y + ny * z;
      }
    }
    pair_n_[i] = k;
  }
  // rows' lists in particle order: a counting sort over blocks of consecutive
  // particles (one per thread; counts per block and row, then each block fills
  // its particles' places), the same lists as one serial pass
  const long rows = long(ny) * nz;
  const int nb = std::max(1, exec::max_threads());
  std::vector<long>& bstart = block_start_;  // particles [bstart[b], bstart[b + 1]), by rows passed
  bstart.assign(std::size_t(nb) + 1, n);
  bstart[0] = 0;
  for (int b = 1, i = 0; b < nb; ++b) {
    const long want = cap_start_[n] * b / nb;
    while (i < n && cap_start_[i] < want) ++i;
    bstart[std::size_t(b)] = i;
  }
  std::vector<int>& cnt = block_count_;  // per block and row, then that block's next place
  cnt.assign(std::size_t(nb) * rows, 0);
  LBDEM_HOST_FOR
  for (int b = 0; b < nb; ++b) {
    int* c = cnt.data() + std::size_t(b) * rows;
    for (long i = bstart[std::size_t(b)]; i < bstart[std::size_t(b) + 1]; ++i)
      for (int k = 0; k < pair_n_[i]; ++k) ++c[pair_row_[std::size_t(cap_start_[i] + k)]];
  }
  col_start_.assign(std::size_t(rows) + 1, 0);
  for (long r = 0; r < rows; ++r) {
    int at = col_start_[r];
    for (int b = 0; b < nb; ++b) {
      int& c = cnt[std::size_t(b) * rows + r];
      const int m = c;
      c = at;
      at += m;
    }
    col_start_[r + 1] = at;
  }
  col_list_.resize(std::size_t(col_start_[rows]));
  LBDEM_HOST_FOR
  for (int b = 0; b < nb; ++b) {
    int* next = cnt.data() + std::size_t(b) * rows;
    for (long i = bstart[std::size_t(b)]; i < bstart[std::size_t(b) + 1]; ++i)
      for (int k = 0; k < pair_n_[i]; ++k) col_list_[next[pair_row_[std::size_t(cap_start_[i] + k)]]++] = int(i);
  }
}

SpheroidView ParticleMapper::view(const Particles& p) {
  return {k_x_.upload(p.x), k_y_.upload(p.y), k_z_.upload(p.z), k_R_.upload(R_), k_inv1_.upload(inv1_),
          k_inv2_.upload(inv2_), k_rmax2_.upload(rmax2_), k_row_.upload(row_), int(p.size())};
}

// Whether the row lists still hold (rebuild_rows): every point of every body within
// the skin of where it was when they were made. A body point b moves by
// |dX + (R - R0) b| <= |dX| + ||R - R0|| r_max, and ||R - R0|| = 2 sin(theta / 2)
// = 2 sqrt(1 - <q, q0>^2) for the rotation theta between the unit quaternions.
bool ParticleMapper::lists_valid(const Particles& p) const {
  const std::size_t n = p.size();
  if (!have_lists_ || made_.size() != 7 * n) return false;
  const double Lx = nx_, Ly = periodic_y_ ? ny_ : 1e300, Lz = nz_;
  for (std::size_t i = 0; i < n; ++i) {
    const double* m = made_.data() + 7 * i;
    const double dx = min_image(p.x[i] - m[0], Lx), dy = min_image(p.y[i] - m[1], Ly), dz = min_image(p.z[i] - m[2], Lz);
    const double dot = p.qw[i] * m[3] + p.qx[i] * m[4] + p.qy[i] * m[5] + p.qz[i] * m[6];
    const double moved = std::sqrt(dx * dx + dy * dy + dz * dz) +
                         2.0 * std::sqrt(std::max(0.0, 1.0 - dot * dot)) * p.bounding_radius(i);
    if (!(moved < skin_ - 1e-9)) return false;  // (also NaN)
  }
  return true;
}

ColumnView ParticleMapper::prepare(const Particles& p) {
  update_geometry(p);
  if (row_lists_) {
    if (!lists_valid(p)) {
      rebuild_rows(p);
      const std::size_t n = p.size();
      made_.resize(7 * n);
      for (std::size_t i = 0; i < n; ++i) {
        const double m[7] = {p.x[i], p.y[i], p.z[i], p.qw[i], p.qx[i], p.qy[i], p.qz[i]};
        std::copy_n(m, 7, made_.data() + 7 * i);
      }
      have_lists_ = true;
      ++list_builds_;
    }
  } else {
    rebuild_columns(p);
  }
  return {row_lists_ ? 1 : bin_, row_lists_ ? ny_ : nby_, row_lists_ ? nz_ : nbz_, k_start_.upload(col_start_),
          k_list_.upload(col_list_)};
}

void ParticleMapper::map(const Particles& p, int* owner) {
  const ColumnView cv = prepare(p);
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  map_particles_rows(k_owner_.kernel_ptr(owner, n), nx_, ny_, nz_, periodic_y_, view(p), cv);
  k_owner_.download(owner, n);
}

#if !defined(LBDEM_OFFLOAD)
void ParticleMapper::map_update(const Particles& p, int* owner, std::vector<long>* changed) {
  const ColumnView cv = prepare(p);
  map_particles_rows_update(owner, nx_, ny_, nz_, periodic_y_, view(p), cv, changed);
}
#endif

void ParticleMapper::map_reference(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_bins(p);
  const BinView bv{bin_, nbx_, nby_, nbz_, k_start_.upload(bin_start_), k_list_.upload(bin_list_)};
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  map_particles_to_cells(k_owner_.kernel_ptr(owner, n), nx_, ny_, nz_, periodic_y_, view(p), bv);
  k_owner_.download(owner, n);
}

}  // namespace lbdem
