#include "core/particle_mapper.hpp"

#include <algorithm>
#include <cmath>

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

SpheroidView ParticleMapper::view(const Particles& p) {
  return {k_x_.upload(p.x), k_y_.upload(p.y), k_z_.upload(p.z), k_R_.upload(R_), k_inv1_.upload(inv1_),
          k_inv2_.upload(inv2_), k_rmax2_.upload(rmax2_), k_row_.upload(row_), int(p.size())};
}

void ParticleMapper::map(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_columns(p);
  const ColumnView cv{bin_, nby_, nbz_, k_start_.upload(col_start_), k_list_.upload(col_list_)};
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  map_particles_rows(k_owner_.kernel_ptr(owner, n), nx_, ny_, nz_, periodic_y_, view(p), cv);
  k_owner_.download(owner, n);
}

void ParticleMapper::map_reference(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_bins(p);
  const BinView bv{bin_, nbx_, nby_, nbz_, k_start_.upload(bin_start_), k_list_.upload(bin_list_)};
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  map_particles_to_cells(k_owner_.kernel_ptr(owner, n), nx_, ny_, nz_, periodic_y_, view(p), bv);
  k_owner_.download(owner, n);
}

}  // namespace lbdem
