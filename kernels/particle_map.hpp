// Cell -> owning particle, as a cell-centric gather: each cell tests only the
// particles binned to its coarse bin (bins of `bin` cells per side, candidate
// lists in CSR form, built by the caller with periodic images in x and z) and
// writes only itself. A cell centre inside several particles (overlap) goes to
// the lowest particle index, so the map does not depend on the thread count.
#pragma once

#include "exec.hpp"

namespace lbdem {

struct SpheroidView {      // lattice units; R = rotation body -> lab, row-major 3x3 per particle
  const double *x, *y, *z;
  const double* R;
  const double *inv_r1sq, *inv_r2sq;
  const double* rmax_sq;   // squared largest semi-axis (cheap rejection)
  int n;
};

struct BinView {
  int bin, nbx, nby, nbz;  // bin edge (cells) and bin counts
  const int* start;        // nbx*nby*nbz + 1 offsets into `list`
  const int* list;         // particle indices, ascending within a bin
};

// x and z are periodic; y is periodic when periodic_y (else walls bound it).
void map_particles_to_cells(int* owner, int nx, int ny, int nz, bool periodic_y, SpheroidView p,
                            BinView bins);

LBDEM_DECLARE_TARGET_BEGIN
// Minimum image of a displacement along a periodic axis of length L.
inline double min_image(double d, double L) {
  const double h = 0.5 * L;
  return d > h ? d - L : (d < -h ? d + L : d);
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
