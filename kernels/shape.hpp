// Padded grid geometry shared by all kernels: one ghost layer on each side,
// rows padded so that interior row starts are 64-byte aligned, and a padded
// per-population stride so the 15 arrays do not alias in the caches and TLB.
// Cell (x, y, z) with x in [-1, nx] etc. (ghosts at -1 and n) lives at
// base + x + sx*y + sxy*z; population q of that cell at q*cells + index.
#pragma once

#include "d3q15.hpp"

namespace lbdem {

struct Shape {
  int nx, ny, nz;  // interior cells
  long sx;         // row stride
  long sxy;        // plane stride
  long base;       // index of interior cell (0,0,0)
  long cells;      // per-population stride

  long idx(int x, int y, int z) const { return base + x + sx * y + sxy * z; }
  long off(int q) const { return d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q]; }
  long interior() const { return long(nx) * ny * nz; }
  long size() const { return cells * d3q15::Q; }
};

// align: elements per 64 bytes (8 for double, 16 for float). pad: extra
// elements added to the per-population stride (0 lets the caller pick).
inline Shape make_shape(int nx, int ny, int nz, int align, long pad = -1) {
  Shape s{};
  s.nx = nx; s.ny = ny; s.nz = nz;
  const long lead = align;  // x = -1 sits at lead - 1, x = 0 at lead (aligned)
  s.sx = ((lead + nx + 1 + align - 1) / align) * align;
  s.sxy = s.sx * (ny + 2);
  s.base = lead + s.sx + s.sxy;
  const long total = s.sxy * (nz + 2);
  // Default pad: 5 cache lines, so stride mod 4 KiB differs for every population.
  if (pad < 0) pad = 5L * align;
  s.cells = ((total + 511) / 512) * 512 + pad;
  return s;
}

}  // namespace lbdem
