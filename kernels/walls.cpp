#include "walls.hpp"

namespace lbdem {

namespace {
LBDEM_DECLARE_TARGET_BEGIN
// The links of direction i (into the wall) of one wall row, x in [0, nx): the array
// positions of x are those of x = 0 plus x (out0, in0), and with a uniform wall
// velocity c_i . u_w is one number, so the loop over x vectorises (covered cells,
// with Cov, keep their slot and add no force). The force sums come back in F.
template <class T, bool Cov>
inline void wall_links(T* __restrict f, long out0, long in0, int nx, int i, double ux, double uy, double uz,
                       const CoverFlag* __restrict cov, double F[3]) {
  using namespace d3q15;
  const int j = opposite(i);
  const double w6cu = 6.0 * w[i] * (cx[i] * ux + cy[i] * uy + cz[i] * uz);
  const double ax = cx[i] - ux, ay = cy[i] - uy, az = cz[i] - uz;  // (c_i - u_w)
  const double bx = cx[j] - ux, by = cy[j] - uy, bz = cz[j] - uz;  // (c_j - u_w)
  double fx = 0, fy = 0, fz = 0;
  LBDEM_SIMD_SUM3(fx, fy, fz)
  for (int x = 0; x < nx; ++x) {
    const double a = double(f[out0 + x]);
    const T fin = T(a - w6cu);
    const double b = double(fin);
    if constexpr (Cov) {
      const bool keep = cov[x] != 0;
      const T old = f[in0 + x];
      f[in0 + x] = keep ? old : fin;
      const double m = keep ? 0.0 : 1.0;
      fx += m * (ax * a - bx * b);
      fy += m * (ay * a - by * b);
      fz += m * (az * a - bz * b);
    } else {
      f[in0 + x] = fin;
      fx += ax * a - bx * b;
      fy += ay * a - by * b;
      fz += az * a - bz * b;
    }
  }
  F[0] = fx; F[1] = fy; F[2] = fz;
}
LBDEM_DECLARE_TARGET_END
}  // namespace

LBDEM_DECLARE_TARGET_BEGIN
template <class T>
LBDEM_ONE_COPY void wall_row(T* f, const Shape& s, Layout layout, WallSide side, const double uw[3], int z,
                             const CoverFlag* covered, double* force_row) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx;
  const int y = side == WallSide::Bottom ? 0 : s.ny - 1;
  const int cy_in = side == WallSide::Bottom ? +1 : -1;  // c_j of populations leaving the wall
  const double ux = uw[0], uy = uw[1], uz = uw[2];
  // per direction, the row's links; the row's force is summed direction by direction
  double fxs = 0, fys = 0, fzs = 0;
  const CoverFlag* cov = covered ? covered + long(s.nxv) * (y + long(s.ny) * z) : nullptr;
  const long n0 = base + sx * y + sxy * z;
  LBDEM_UNROLL
  for (int j = 0; j < Q; ++j) {
    if (cy[j] != cy_in) continue;
    const int i = opposite(j);
    long out0, in0;
    link_positions(layout, cells, n0, i, cx[i] + sx * cy[i] + sxy * cz[i], out0, in0);
    double F[3];
    if (cov) wall_links<T, true>(f, out0, in0, nx, i, ux, uy, uz, cov, F);
    else wall_links<T, false>(f, out0, in0, nx, i, ux, uy, uz, nullptr, F);
    fxs += F[0]; fys += F[1]; fzs += F[2];
  }
  if (force_row) {
    force_row[0] = fxs;
    force_row[1] = fys;
    force_row[2] = fzs;
  }
}
template void wall_row<double>(double*, const Shape&, Layout, WallSide, const double*, int, const CoverFlag*, double*);
template void wall_row<float>(float*, const Shape&, Layout, WallSide, const double*, int, const CoverFlag*, double*);
LBDEM_DECLARE_TARGET_END

template <class T>
void wall_bounce_back(T* __restrict f, const Shape& s, Layout layout, WallSide side,
                      const double uw_in[3], double* __restrict force_rows, const CoverFlag* __restrict covered) {
  using namespace d3q15;
  const Shape sh = s;
  const int nz = s.nz;
  const double uw[3] = {uw_in[0], uw_in[1], uw_in[2]};
  const exec::Raw<const CoverFlag> covered_k{covered};  // a kernel address (particle coupling)
  const exec::Raw<double> rows_k{force_rows};
  LBDEM_FOR
  for (int z = 0; z < nz; ++z) {
#if !defined(LBDEM_OFFLOAD)
    // the next row's link lines (ten short streams, too short for the hardware
    // prefetcher to pick up in time)
    if (z + 1 < nz) {
      const int y = side == WallSide::Bottom ? 0 : sh.ny - 1;
      const int cy_in = side == WallSide::Bottom ? +1 : -1;
      const long n1 = sh.base + sh.sx * y + sh.sxy * (z + 1);
      LBDEM_UNROLL
      for (int j = 0; j < Q; ++j) {
        if (cy[j] != cy_in) continue;
        const int i = opposite(j);
        long out0, in0;
        link_positions(layout, sh.cells, n1, i, cx[i] + sh.sx * cy[i] + sh.sxy * cz[i], out0, in0);
        for (int x = 0; x < sh.nx; x += int(64 / sizeof(T))) {
          __builtin_prefetch(f + out0 + x, 0, 3);
          __builtin_prefetch(f + in0 + x, 1, 3);
        }
      }
    }
#endif
    wall_row(f, sh, layout, side, uw, z, covered_k.p, rows_k.p ? rows_k.p + 3 * z : nullptr);
  }
}

template void wall_bounce_back<double>(double*, const Shape&, Layout, WallSide, const double*, double*, const CoverFlag*);
template void wall_bounce_back<float>(float*, const Shape&, Layout, WallSide, const double*, double*, const CoverFlag*);

}  // namespace lbdem
