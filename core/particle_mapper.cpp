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

// Candidate lists: every bin that a particle's bounding sphere (plus one cell)
// reaches, with periodic images in x and z; particles ascend within a bin
// (counting sort: one pass counts, one fills in particle order).
void ParticleMapper::rebuild_bins(const Particles& p) {
  const int nb = nbx_ * nby_ * nbz_;
  bin_start_.assign(nb + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> next;
    if (pass == 1) {
      for (int b = 0; b < nb; ++b) bin_start_[b + 1] += bin_start_[b];
      bin_list_.resize(bin_start_[nb]);
      next.assign(bin_start_.begin(), bin_start_.end() - 1);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (int d = 0; d < 3; ++d) axis_bins(p, i, d, tmp_[d]);
      for (int bz : tmp_[2])
        for (int by : tmp_[1])
          for (int bx : tmp_[0]) {
            const int b = bx + nbx_ * (by + nby_ * bz);
            if (pass == 0) ++bin_start_[b + 1];
            else bin_list_[next[b]++] = int(i);
          }
    }
  }
}

void ParticleMapper::rebuild_columns(const Particles& p) {
  const int nc = nby_ * nbz_;
  col_start_.assign(nc + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> next;
    if (pass == 1) {
      for (int b = 0; b < nc; ++b) col_start_[b + 1] += col_start_[b];
      col_list_.resize(col_start_[nc]);
      next.assign(col_start_.begin(), col_start_.end() - 1);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      axis_bins(p, i, 1, tmp_[1]);
      axis_bins(p, i, 2, tmp_[2]);
      for (int bz : tmp_[2])
        for (int by : tmp_[1]) {
          const int b = by + nby_ * bz;
          if (pass == 0) ++col_start_[b + 1];
          else col_list_[next[b]++] = int(i);
        }
    }
  }
}

SpheroidView ParticleMapper::view(const Particles& p) const {
  return {p.x.data(), p.y.data(), p.z.data(), R_.data(), inv1_.data(), inv2_.data(), rmax2_.data(), int(p.size())};
}

void ParticleMapper::map(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_columns(p);
  const ColumnView cv{bin_, nby_, nbz_, col_start_.data(), col_list_.data()};
  map_particles_rows(owner, nx_, ny_, nz_, periodic_y_, view(p), cv);
}

void ParticleMapper::map_reference(const Particles& p, int* owner) {
  update_geometry(p);
  rebuild_bins(p);
  const BinView bv{bin_, nbx_, nby_, nbz_, bin_start_.data(), bin_list_.data()};
  map_particles_to_cells(owner, nx_, ny_, nz_, periodic_y_, view(p), bv);
}

}  // namespace lbdem
