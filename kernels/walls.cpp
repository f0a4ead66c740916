#include "walls.hpp"

namespace lbdem {

template <class T>
void wall_bounce_back(T* __restrict f, const Shape& s, Layout layout, WallSide side,
                      const double uw_in[3], double* __restrict force_rows, const int* __restrict covered) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, nz = s.nz;
  const int y = side == WallSide::Bottom ? 0 : s.ny - 1;
  const int cy_in = side == WallSide::Bottom ? +1 : -1;  // c_j of populations leaving the wall
  const double ux = uw_in[0], uy = uw_in[1], uz = uw_in[2];
  const bool want_force = force_rows != nullptr;
  const exec::Raw<const int> covered_k{covered};  // a kernel address (particle coupling)
  LBDEM_FOR
  for (int z = 0; z < nz; ++z) {
    double fxs = 0, fys = 0, fzs = 0;
    const int* cov = covered_k.p ? covered_k.p + long(s.nxv) * (y + long(s.ny) * z) : nullptr;
    for (int x = 0; x < nx; ++x) {
      if (cov && cov[x]) continue;
      const long n = base + x + sx * y + sxy * z;
      LBDEM_UNROLL
      for (int j = 0; j < Q; ++j) {
        if (cy[j] != cy_in) continue;
        const int i = opposite(j);
        long out, in;
        link_positions(layout, cells, n, i, cx[i] + sx * cy[i] + sxy * cz[i], out, in);
        double Fx, Fy, Fz;
        bounce_link(f, out, in, i, ux, uy, uz, Fx, Fy, Fz);
        fxs += Fx; fys += Fy; fzs += Fz;
      }
    }
    if (want_force) {
      force_rows[3 * z + 0] = fxs;
      force_rows[3 * z + 1] = fys;
      force_rows[3 * z + 2] = fzs;
    }
  }
}

template void wall_bounce_back<double>(double*, const Shape&, Layout, WallSide, const double*, double*, const int*);
template void wall_bounce_back<float>(float*, const Shape&, Layout, WallSide, const double*, double*, const int*);

}  // namespace lbdem
