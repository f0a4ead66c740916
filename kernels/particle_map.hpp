// Cell -> owning particle. A cell centre inside several particles (overlap) goes
// to the lowest particle index, so the map does not depend on the thread count.
// Two kernels give the same map:
//  - map_particles_rows (production): each (y, z) row takes the particles of its
//    column list (bins of `bin` cells in y and z, particles ascending; with a bin
//    of one row, ParticleMapper's exact per-row lists), solves the row's quadratic
//    for the x interval inside each spheroid, and fills it; the two cells at either
//    end of an interval get the exact per-cell test, cells more than a cell inside
//    the interval are inside by a margin far above rounding and are filled untested;
//  - map_particles_to_cells (reference): each cell tests the particles binned to
//    its 3D bin with the exact per-cell test.
#pragma once

#include <vector>

#include "exec.hpp"

namespace lbdem {

struct SpheroidView {      // lattice units; R = rotation body -> lab, row-major 3x3 per particle
  const double *x, *y, *z;
  const double* R;
  const double *inv_r1sq, *inv_r2sq;
  const double* rmax_sq;   // squared largest semi-axis (cheap rejection)
  // Along a row y, z (cell centre at d = (t, dy, dz) from the centre), Q(t) = a t^2
  // + 2 h t + g with h = hy dy + hz dz, g = gyy dy^2 + 2 gyz dy dz + gzz dz^2:
  // per particle (a, 1 / a, hy, hz, gyy, gyz, gzz), kRowCoeffs doubles
  const double* row;
  int n;
};

inline constexpr int kRowCoeffs = 7;

struct BinView {
  int bin, nbx, nby, nbz;  // bin edge (cells) and bin counts
  const int* start;        // nbx*nby*nbz + 1 offsets into `list`
  const int* list;         // particle indices, ascending within a bin
};

struct ColumnView {
  int bin, nby, nbz;       // bin edge (cells) in y and z, bin counts
  const int* start;        // nby*nbz + 1 offsets into `list`, column (by, bz) at by + nby*bz
  const int* list;         // particle indices, ascending within a column
};

// x and z are periodic; y is periodic when periodic_y (else walls bound it).
void map_particles_rows(int* owner, int nx, int ny, int nz, bool periodic_y, SpheroidView p,
                        ColumnView columns);
void map_particles_to_cells(int* owner, int nx, int ny, int nz, bool periodic_y, SpheroidView p,
                            BinView bins);
#if !defined(LBDEM_OFFLOAD)
// Host: map_particles_rows on a map that holds the previous one, updated in place:
// each row is mapped into a buffer and only its cells that changed are stored, and
// listed (interior index, ascending) in changed[y + ny z].
void map_particles_rows_update(int* owner, int nx, int ny, int nz, bool periodic_y, SpheroidView p,
                               ColumnView columns, std::vector<long>* changed);
#endif

LBDEM_DECLARE_TARGET_BEGIN
// Minimum image of a displacement along a periodic axis of length L.
inline double min_image(double d, double L) {
  const double h = 0.5 * L;
  return d > h ? d - L : (d < -h ? d + L : d);
}
// The exact test of a cell centre at displacement d (minimum image) from the
// centre of particle i: inside the bounding sphere and inside the spheroid. One
// compiled copy for both kernels, so both give the same answer to the bit.
LBDEM_ONE_COPY bool cell_inside(const SpheroidView& p, int i, double dx, double dy, double dz);
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
