// Particles -> owner map: per-particle geometry for the mapping kernel (rotation,
// inverse squared semi-axes) and the bin candidate lists, rebuilt from the current
// positions on every call, then the cell-centric gather (kernels/particle_map.hpp).
#pragma once

#include <vector>

#include "core/particles.hpp"
#include "kernels/particle_map.hpp"

namespace lbdem {

class ParticleMapper {
 public:
  ParticleMapper(int nx, int ny, int nz, bool periodic_y, int bin = 4);
  // owner: nx*ny*nz entries, interior index x + nx*(y + ny*z) -> particle or -1.
  void map(const Particles& p, int* owner);

 private:
  void update_geometry(const Particles& p);
  void rebuild_bins(const Particles& p);

  int nx_, ny_, nz_, bin_, nbx_, nby_, nbz_;
  bool periodic_y_;
  std::vector<double> R_, inv1_, inv2_, rmax2_;
  std::vector<int> bin_start_, bin_list_;
};

}  // namespace lbdem
