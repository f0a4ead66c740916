// Periodic ghost layers. fill: copy interior boundary planes into the opposite
// ghost planes (before a step that reads ghosts). fold: move what a step wrote
// into ghost cells back to the periodic partner (after the AA odd step, which
// writes across the boundary). Also the future MPI seam.
#pragma once

#include <initializer_list>

#include "shape.hpp"

namespace lbdem {

struct Periodicity {
  bool x, y, z;
};

// skip_x: the x ghosts were already filled (inside the even AA kernel, per row);
// skip_z with walls in y: so were the z ghost planes (stream_collide_aa_even's fill_z).
template <class T>
void fill_periodic_ghosts(T* f, const Shape& s, Periodicity per, bool skip_x = false, bool skip_z = false);

LBDEM_DECLARE_TARGET_BEGIN
// x-periodic ghosts of one row (all slots): x = -1 <- nx-1 and x = nx <- 0.
template <class T>
inline void fill_row_x_ghosts(T* f, const Shape& s, int y, int z) {
  const long row = s.base + s.sx * y + s.sxy * z;
  for (int q = 0; q < d3q15::Q; ++q) {
    T* r = f + q * s.cells + row;
    r[-1] = r[s.nx - 1];
    r[s.nx] = r[0];
  }
}
// Host AA steps by whole lines (x periodic, nx < nxv: x = nx - 1 and x = nx in a
// row's last line): rows with 0 < y < ny - 1 and 0 < z < nz - 1 keep no x = -1
// ghost. The even step leaves it alone (a scalar store there lands in the previous
// row's last line, long out of L1, and stalled the sweep: perf-reports/
// 2026-12-24-session25-row-ghosts.md), and the odd step reads x = -1 as its periodic image
// x = nx - 1. Rows on the y and z boundaries keep the ghost: the y and z ghost
// copies and folds read it.
inline bool x_inner_row(const Shape& s, int y, int z) {
  return s.nx < s.nxv && y > 0 && y < s.ny - 1 && z > 0 && z < s.nz - 1;
}
// The x = -1 ghost of one row for the slots that stream in -x (the only ones the
// odd step reads there).
template <class T>
inline void fill_row_x_minus_ghost(T* f, const Shape& s, int y, int z) {
  const long row = s.base + s.sx * y + s.sxy * z;
  for (int q = 0; q < d3q15::Q; ++q)
    if (d3q15::cx[q] < 0) f[q * s.cells + row - 1] = f[q * s.cells + row + s.nx - 1];
}
// A row's x ghosts after its even sweep: all of them (fill_row_x_ghosts), or, where
// the sweep stored x = nx itself (split, local_row's ghosts), x = -1 on the
// boundary rows only.
template <class T>
inline void fill_row_x_ghosts_after(T* f, const Shape& s, int y, int z, bool split) {
  if (!split) fill_row_x_ghosts(f, s, y, z);
  else if (!x_inner_row(s, y, z)) fill_row_x_minus_ghost(f, s, y, z);
}
// The x = -1 ghosts of every row (fill_row_x_minus_ghost; host): before an odd
// step that reads them after a plain even step that left the inner rows' alone.
template <class T>
inline void fill_x_minus_ghosts(T* f, const Shape& s) {
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y) fill_row_x_minus_ghost(f, s, y, z);
}
// z-periodic ghost copy of one row of the plane z = 0 (into z = nz) or z = nz - 1
// (into z = -1; both for nz = 1), all slots, x from -1 to nx.
template <class T>
inline void fill_row_z_ghost(T* f, const Shape& s, int y, int z) {
  const long row = s.base + s.sx * y + s.sxy * z - 1;
  for (int to : {s.nz, -1}) {
    if ((to == s.nz && z != 0) || (to == -1 && z != s.nz - 1)) continue;
    const long d = s.sxy * (to - z);
    for (int q = 0; q < d3q15::Q; ++q) {
      T* r = f + q * s.cells + row;
      for (int x = 0; x < s.nx + 2; ++x) r[d + x] = r[x];
    }
  }
}
LBDEM_DECLARE_TARGET_END
// x_rows_done: the odd kernel folded x already in every row it wrote into with a
// y inside [0, ny) (stream_collide_aa_odd's fold_x); x is then folded only where
// the y and z folds bring values in: the planes z = 0 and nz - 1 and, with
// periodic y, the rows y = 0 and ny - 1 (elsewhere ghost and image already agree).
template <class T>
void fold_periodic_ghosts(T* f, const Shape& s, Periodicity per, bool x_rows_done = false);

}  // namespace lbdem
