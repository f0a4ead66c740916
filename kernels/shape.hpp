// Padded grid geometry shared by all kernels: one ghost layer on each side,
// rows padded so that interior row starts are 64-byte aligned, and a padded
// per-population stride so the 15 arrays do not alias in the caches and TLB.
// Cell (x, y, z) with x in [-1, nx] etc. (ghosts at -1 and n) lives at
// base + x + sx*y + sxy*z; population q of that cell at q*cells + index.
#pragma once

#include "d3q15.hpp"

namespace lbdem {

// A covered-cell flag (the particle coupling's per-cell mask, rows of Shape::nxv,
// read by the fused sweeps and the wall links): one byte per cell, so that the
// fused sweeps read a quarter of what int flags cost them.
using CoverFlag = unsigned char;

struct Shape {
  int nx, ny, nz;  // interior cells
  int nxv;         // x extent of the bulk kernels: nx rounded up to whole vectors
  long sx;         // row stride
  long sxy;        // plane stride
  long base;       // index of interior cell (0,0,0)
  long cells;      // per-population stride

  long idx(int x, int y, int z) const { return base + x + sx * y + sxy * z; }
  long off(int q) const { return d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q]; }
  long interior() const { return long(nx) * ny * nz; }
  // The sweeps' last cell x = nxv - 1 (padding) is the next row's x = -1 (RowLayout::Tight).
  bool tail_alias() const { return sx == nxv; }
  long size() const { return cells * d3q15::Q; }
};

// Smallest circular distance (bytes, mod 4 KiB) between the 15 address streams
// of a sweep: stream q starts at q*cells + shift_q elements. Loads and stores of
// streams closer than a few cache lines mod 4 KiB falsely depend on each other
// (4K aliasing) and share L1 sets.
inline long min_stream_distance(const Shape& s, int elem_bytes, bool shifted) {
  long a[d3q15::Q];
  for (int q = 0; q < d3q15::Q; ++q) {
    const long e = q * s.cells + (shifted ? s.off(q) : 0);
    a[q] = ((e * elem_bytes) % 4096 + 4096) % 4096;
  }
  long best = 4096;
  for (int i = 0; i < d3q15::Q; ++i)
    for (int j = i + 1; j < d3q15::Q; ++j) {
      long d = a[i] > a[j] ? a[i] - a[j] : a[j] - a[i];
      d = d < 4096 - d ? d : 4096 - d;
      best = d < best ? d : best;
    }
  return best;
}

// Row layouts. Cell x = -1 of a row sits at the previous row's x = sx - 1.
//   OwnLead (lbdem before 2026-12-19): each row has a lead line of its own,
//     sx = roundup(lead + nxv + 2); a row uses x in [-1, nxv].
//   SharedLead (2026-12-19 .. 2026-12-20): rows share their lead line,
//     sx = roundup(nxv + 2): x = -1 is the previous row's x = sx - 1 > nxv, which
//     that row does not use.
//   Tight (now): sx = roundup(nx + 2), the fewest lines that hold x in [-1, nx].
//     Where nxv >= nx + 2 (nx = 300: 304 cells, 38 lines in double instead of 39,
//     19 in float instead of 20) sx = nxv, and the bulk sweeps' last cell
//     x = nxv - 1 (padding) is the next row's x = -1, and x = nxv the next row's
//     x = 0 (Shape::tail_alias). The kernels keep that safe: the padding cell's
//     results only ever land where the ghost's own would (a location is read and
//     written by one cell, whichever row it is counted in), the odd step does not
//     store the padding cell's +x result into x = nxv, and the even step fills a
//     row's x = -1 only after the previous row's sweep (kernels/stream_collide.cpp).
enum class RowLayout { OwnLead, SharedLead, Tight };

// align: elements per 64 bytes (8 for double, 16 for float). pad: extra
// elements added to the per-population stride; -1 picks the pad (a multiple of
// 64 bytes) that spreads the AA even (unshifted) and odd (shifted by c_q)
// streams furthest apart mod 4 KiB.
inline Shape make_shape(int nx, int ny, int nz, int align, long pad = -1, RowLayout rows = RowLayout::Tight) {
  Shape s{};
  s.nx = nx; s.ny = ny; s.nz = nz;
  const long lead = align;  // x = -1 sits at lead - 1, x = 0 at lead (aligned)
  // The bulk kernels sweep x in [0, nxv) so that no row ends in a scalar
  // remainder loop. Cells nx..nxv-1 are the ghost x = nx and row padding: the
  // AA odd step may write from them only into slots that the periodic fold then
  // overwrites, or into padding.
  auto roundup = [&](long n) { return ((n + align - 1) / align) * align; };
  s.nxv = int(roundup(nx));
  s.sx = rows == RowLayout::OwnLead ? roundup(lead + s.nxv + 2)
         : rows == RowLayout::SharedLead ? roundup(s.nxv + 2)
                                         : roundup(long(nx) + 2);
  s.sxy = s.sx * (ny + 2);
  s.base = lead + s.sx + s.sxy;
  // + 2 lead (shared lead lines): the last row's x = nxv lies up to lead - 2 cells
  // past sxy * (nz + 2) (lead cells with sx = nxv), and the AA odd step loads the
  // whole line after x = nxv - 1
  const long total =
      ((s.sxy * (nz + 2) + (rows != RowLayout::OwnLead ? 2 * lead : 0) + 511) / 512) * 512;
  if (pad >= 0) {
    s.cells = total + pad;
    return s;
  }
  const int elem = 64 / align;
  long best_pad = 0, best_score = -1;
  for (long k = 0; k < 64; ++k) {
    s.cells = total + k * align;
    const long a = min_stream_distance(s, elem, false), b = min_stream_distance(s, elem, true);
    const long score = a < b ? a : b;
    if (score > best_score) { best_score = score; best_pad = k * align; }
  }
  s.cells = total + best_pad;
  return s;
}

}  // namespace lbdem
