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
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d R = p.orientation(i).toRotationMatrix();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) R_[9 * i + 3 * a + b] = R(a, b);
    inv1_[i] = 1.0 / (p.r1[i] * p.r1[i]);
    inv2_[i] = 1.0 / (p.r2[i] * p.r2[i]);
    rmax2_[i] = p.bounding_radius(i) * p.bounding_radius(i);
  }
}

// Candidate lists: every bin that a particle's bounding sphere (plus one cell)
// reaches, with periodic images in x and z; particles ascend within a bin.
void ParticleMapper::rebuild_bins(const Particles& p) {
  const int nb = nbx_ * nby_ * nbz_;
  std::vector<std::vector<int>> lists(nb);
  const int dims[3] = {nx_, ny_, nz_};
  const bool per_y = periodic_y_;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double c[3] = {p.x[i], p.y[i], p.z[i]};
    const double Rb = p.bounding_radius(i) + 1.0;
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
void ParticleMapper::map(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_bins(p);
  const SpheroidView sv{p.x.data(), p.y.data(), p.z.data(), R_.data(), inv1_.data(), inv2_.data(),
                        rmax2_.data(), int(p.size())};
  const BinView bv{bin_, nbx_, nby_, nbz_, bin_start_.data(), bin_list_.data()};
  map_particles_to_cells(owner, nx_, ny_, nz_, periodic_y_, sv, bv);
}

}  // namespace lbdem
