#include "halo.hpp"

namespace lbdem {

namespace {
// Copies plane `from` -> plane `to` along `axis` for the 2-D range [a0,a1) x [b0,b1)
// of the other two axes (in x, y, z order). With outward != 0 only populations
// whose velocity component along axis equals `outward` are copied.
template <class T>
void copy_plane(T* __restrict f, const Shape& s, int axis, int from, int to, int a0, int a1,
                int b0, int b1, int outward) {
  const long cells = s.cells, base = s.base;
  const long stride[3] = {1, s.sx, s.sxy};
  const int ia = axis == 0 ? 1 : 0, ib = axis == 2 ? 1 : 2;
  const long sa = stride[ia], sb = stride[ib], sn = stride[axis];
  const long d_from = base + sn * from, d_to = base + sn * to;
  const int na = a1 - a0;
#if !defined(LBDEM_OFFLOAD)
  if (axis != 0) {
    // Host, y and z planes: x (the a axis) is contiguous, so each (slot, row) is
    // one run of na elements and a slot not copied is not touched (measured 0.40 ->
    // 0.23 ms for the z fill of the paper grid in double; the device keeps one
    // thread per cell below).
    LBDEM_FOR2
    for (int q = 0; q < d3q15::Q; ++q)
      for (int b = b0; b < b1; ++b) {
        const int c = axis == 1 ? d3q15::cy[q] : d3q15::cz[q];
        if (outward != 0 && c != outward) continue;
        T* dst = f + q * cells + d_to + sb * b + a0;
        const T* src = f + q * cells + d_from + sb * b + a0;
        for (int a = 0; a < na; ++a) dst[a] = src[a];
      }
    return;
  }
#endif
  LBDEM_FOR2
  for (int b = b0; b < b1; ++b)
    for (int a = a0; a < a0 + na; ++a) {
      const long m = sa * a + sb * b;
      LBDEM_UNROLL
      for (int q = 0; q < d3q15::Q; ++q) {
        const int c = axis == 0 ? d3q15::cx[q] : (axis == 1 ? d3q15::cy[q] : d3q15::cz[q]);
        if (outward == 0 || c == outward) f[q * cells + d_to + m] = f[q * cells + d_from + m];
      }
    }
}
}  // namespace

// Order x, y, z: each later axis copies over the ghosts of the earlier ones, so
// edges and corners receive their periodic image too. Without periodic y the
// y ghost rows belong to the walls (walls.hpp) and are left alone.
template <class T>
void fill_periodic_ghosts(T* f, const Shape& s, Periodicity per, bool skip_x, bool skip_z) {
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  if (per.x && !skip_x) {
    copy_plane(f, s, 0, nx - 1, -1, 0, ny, 0, nz, 0);
    copy_plane(f, s, 0, 0, nx, 0, ny, 0, nz, 0);
  }
  const int xa = per.x ? -1 : 0, xb = per.x ? nx + 1 : nx;
  if (per.y) {
    copy_plane(f, s, 1, ny - 1, -1, xa, xb, 0, nz, 0);
    copy_plane(f, s, 1, 0, ny, xa, xb, 0, nz, 0);
  }
  const int ya = per.y ? -1 : 0, yb = per.y ? ny + 1 : ny;
  if (per.z && !(skip_z && !per.y)) {
    copy_plane(f, s, 2, nz - 1, -1, xa, xb, ya, yb, 0);
    copy_plane(f, s, 2, 0, nz, xa, xb, ya, yb, 0);
  }
}

// Fold runs y first (full x, z ranges incl. ghosts), then z (full x),
// then x, so a population written into a corner ghost reaches its interior image.
template <class T>
void fold_periodic_ghosts(T* f, const Shape& s, Periodicity per, bool x_rows_done) {
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  const int xa = per.x ? -1 : 0, xb = per.x ? nx + 1 : nx;
  const int za = per.z ? -1 : 0, zb = per.z ? nz + 1 : nz;
  if (per.y) {
    copy_plane(f, s, 1, -1, ny - 1, xa, xb, za, zb, -1);
    copy_plane(f, s, 1, ny, 0, xa, xb, za, zb, +1);
  }
  if (per.z) {
    copy_plane(f, s, 2, -1, nz - 1, xa, xb, 0, ny, -1);
    copy_plane(f, s, 2, nz, 0, xa, xb, 0, ny, +1);
  }
  if (per.x && !x_rows_done) {
    copy_plane(f, s, 0, -1, nx - 1, 0, ny, 0, nz, -1);
    copy_plane(f, s, 0, nx, 0, 0, ny, 0, nz, +1);
  } else if (per.x) {
    for (int side = 0; side < 2; ++side) {
      const int from = side ? nx : -1, to = side ? 0 : nx - 1, out = side ? 1 : -1;
      if (per.z) {
        copy_plane(f, s, 0, from, to, 0, ny, 0, 1, out);
        copy_plane(f, s, 0, from, to, 0, ny, nz - 1, nz, out);
      }
      if (per.y) {
        copy_plane(f, s, 0, from, to, 0, 1, 0, nz, out);
        copy_plane(f, s, 0, from, to, ny - 1, ny, 0, nz, out);
      }
    }
  }
}

template void fill_periodic_ghosts<double>(double*, const Shape&, Periodicity, bool, bool);
template void fill_periodic_ghosts<float>(float*, const Shape&, Periodicity, bool, bool);
template void fold_periodic_ghosts<double>(double*, const Shape&, Periodicity, bool);
template void fold_periodic_ghosts<float>(float*, const Shape&, Periodicity, bool);

}  // namespace lbdem
