#include "walls.hpp"

namespace lbdem {

template <class T>
void wall_bounce_back(T* __restrict f, const Shape& s, Layout layout, WallSide side,
                      const double uw_in[3], double* __restrict force_rows) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, nz = s.nz;
  const int y = side == WallSide::Bottom ? 0 : s.ny - 1;
  const int cy_in = side == WallSide::Bottom ? +1 : -1;  // c_j of populations leaving the wall
  const bool swap = layout == Layout::AAEven;
  const bool out_shift = layout == Layout::AAOdd;
  const bool in_shift = layout != Layout::AAOdd;
  const double ux = uw_in[0], uy = uw_in[1], uz = uw_in[2];
  const bool want_force = force_rows != nullptr;
  LBDEM_FOR
  for (int z = 0; z < nz; ++z) {
    double fxs = 0, fys = 0, fzs = 0;
    for (int x = 0; x < nx; ++x) {
      const long n = base + x + sx * y + sxy * z;
      LBDEM_UNROLL
      for (int j = 0; j < Q; ++j) {
        if (cy[j] != cy_in) continue;
        const int i = opposite(j);
        const long oi = cx[i] + sx * cy[i] + sxy * cz[i];
        const long oj = -oi;
        const long out = (swap ? j : i) * cells + n + (out_shift ? oi : 0);
        const long in = (swap ? i : j) * cells + n + (in_shift ? -oj : 0);
        const double fout = double(f[out]);
        const double cu = cx[i] * ux + cy[i] * uy + cz[i] * uz;
        const double fin = fout - 6.0 * w[i] * cu;
        f[in] = T(fin);
        if (want_force) {
          const double a = fout + w[i], b = double(T(fin)) + w[j];  // unshifted
          fxs += (cx[i] - ux) * a - (cx[j] - ux) * b;
          fys += (cy[i] - uy) * a - (cy[j] - uy) * b;
          fzs += (cz[i] - uz) * a - (cz[j] - uz) * b;
        }
      }
    }
    if (want_force) {
      force_rows[3 * z + 0] = fxs;
      force_rows[3 * z + 1] = fys;
      force_rows[3 * z + 2] = fzs;
    }
  }
}

template void wall_bounce_back<double>(double*, const Shape&, Layout, WallSide, const double*, double*);
template void wall_bounce_back<float>(float*, const Shape&, Layout, WallSide, const double*, double*);

}  // namespace lbdem
