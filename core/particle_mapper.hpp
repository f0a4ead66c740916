// Particles -> owner map: per-particle geometry for the mapping kernels (rotation,
// inverse squared semi-axes), rebuilt from the current positions on every call, and
// the candidate lists (the row lists kept while every body stays within their
// skin), then the row-interval kernel (kernels/particle_map.hpp); map_reference
// gives the same map with the per-cell gather over 3D bins.
#pragma once

#include <vector>

#include "core/device_array.hpp"
#include "core/particles.hpp"
#include "kernels/particle_map.hpp"

namespace lbdem {

class ParticleMapper {
 public:
  ParticleMapper(int nx, int ny, int nz, bool periodic_y, int bin = 4);
  // owner: nx*ny*nz entries on the host, interior index x + nx*(y + ny*z) ->
  // particle or -1 (offload builds: computed on the device, then copied here).
  void map(const Particles& p, int* owner);
#if !defined(LBDEM_OFFLOAD)
  // Host: owner holds the previous map and becomes the new one; only the cells
  // that change are stored, and listed per row in changed[y + ny z] (ny*nz rows).
  void map_update(const Particles& p, int* owner, std::vector<long>* changed);
#endif
  void map_reference(const Particles& p, int* owner);
  // Candidate lists of the row kernel: per row, the particles whose row quadratic
  // can have a cell inside (true, the default), or per column of bin x bin rows,
  // every particle whose bounding sphere reaches it (false). The same map either way.
  void set_row_lists(bool on) { row_lists_ = on; have_lists_ = false; }
  // Skin of the row lists, cells (rebuild_rows): made for bodies grown by it, they are
  // kept until a body point has moved that far (0: made afresh at every map). The
  // same map for any skin.
  void set_skin(double cells) { skin_ = cells < 0 ? 0 : cells; have_lists_ = false; }
  long list_builds() const { return list_builds_; }

 private:
  void update_geometry(const Particles& p);
  ColumnView prepare(const Particles& p);  // geometry and candidate lists of the row kernel
  SpheroidView view(const Particles& p);  // kernel addresses (uploads the geometry)
  void rebuild_bins(const Particles& p);     // 3D bins (reference kernel)
  void rebuild_columns(const Particles& p);  // (y, z) columns (row kernel)
  void rebuild_rows(const Particles& p);     // per-row lists (row kernel, bin 1)
  // Bins along one axis that particle i's bounding sphere (plus one cell) reaches.
  void axis_bins(const Particles& p, std::size_t i, int d, std::vector<int>& out) const;

  int nx_, ny_, nz_, bin_, nbx_, nby_, nbz_;
  bool periodic_y_;
  bool row_lists_ = true;
  double skin_ = 0.5;
  bool have_lists_ = false;
  long list_builds_ = 0;
  std::vector<double> made_;  // per particle: x, y, z, qw, qx, qy, qz when the row lists were made
  bool lists_valid(const Particles& p) const;
  std::vector<long> cap_start_;      // per particle: its segment of pair_row_ (rows of its box)
  std::vector<int> pair_row_, pair_n_;  // the rows each particle passes, and how many
  std::vector<long> block_start_;       // rebuild_rows scratch: particle blocks
  std::vector<int> block_count_;        // and their counts per row
  std::vector<double> R_, inv1_, inv2_, rmax2_, row_;
  std::vector<int> bin_start_, bin_list_, col_start_, col_list_;
  std::vector<int> tmp_[3];
  // kernel-side copies (offload builds; the host vectors themselves otherwise)
  DeviceArray<double> k_x_, k_y_, k_z_, k_R_, k_inv1_, k_inv2_, k_rmax2_, k_row_;
  DeviceArray<int> k_start_, k_list_, k_owner_;
};

}  // namespace lbdem
