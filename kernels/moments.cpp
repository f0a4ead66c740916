#include "moments.hpp"

namespace lbdem {

template <class T>
void compute_moments(const T* __restrict f, const Shape& s, bool gather, const Bgk<T>& p,
                     MomentsView out) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  const double hfx = 0.5 * double(p.fx), hfy = 0.5 * double(p.fy), hfz = 0.5 * double(p.fz);
  const double visc = -(1.0 - 0.5 * double(p.omega));
  double* __restrict rho_o = out.rho;
  double* __restrict ux_o = out.u[0];
  double* __restrict uy_o = out.u[1];
  double* __restrict uz_o = out.u[2];
  double* sg[6];
  for (int k = 0; k < 6; ++k) sg[k] = out.sigma[k];
  const bool stress = sg[0] != nullptr;
  double *s0 = sg[0], *s1 = sg[1], *s2 = sg[2], *s3 = sg[3], *s4 = sg[4], *s5 = sg[5];
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        const long m = x + long(nx) * (y + long(ny) * z);
        double r = 1, jx = 0, jy = 0, jz = 0, pxx = 0, pyy = 0, pzz = 0, pxy = 0, pxz = 0, pyz = 0;
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = gather ? (cx[q] + sx * cy[q] + sxy * cz[q]) : 0;
          const double v = double(f[q * cells + n - o]);
          r += v;
          jx += cx[q] * v; jy += cy[q] * v; jz += cz[q] * v;
          pxx += cx[q] * cx[q] * v; pyy += cy[q] * cy[q] * v; pzz += cz[q] * cz[q] * v;
          pxy += cx[q] * cy[q] * v; pxz += cx[q] * cz[q] * v; pyz += cy[q] * cz[q] * v;
        }
        const double ux = (jx + hfx) / r, uy = (jy + hfy) / r, uz = (jz + hfz) / r;
        rho_o[m] = r; ux_o[m] = ux; uy_o[m] = uy; uz_o[m] = uz;
        if (stress) {
          const double iso = (r - 1.0) * cs2;  // shifted populations: sum w c c = cs2 I removed
          s0[m] = visc * (pxx - iso - r * ux * ux);
          s1[m] = visc * (pyy - iso - r * uy * uy);
          s2[m] = visc * (pzz - iso - r * uz * uz);
          s3[m] = visc * (pxy - r * ux * uy);
          s4[m] = visc * (pxz - r * ux * uz);
          s5[m] = visc * (pyz - r * uy * uz);
        }
      }
    }
}

template <class T>
void scan_density(const T* __restrict f, const Shape& s, bool gather, double lo, double hi,
                  RowHealthView out) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  double* __restrict rmin = out.rho_min;
  double* __restrict rmax = out.rho_max;
  int* __restrict bad = out.first_bad;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      double mn = 1e300, mx = -1e300;
      int first = -1;
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        double r = 1;
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = gather ? (cx[q] + sx * cy[q] + sxy * cz[q]) : 0;
          r += double(f[q * cells + n - o]);
        }
        // NaN fails both comparisons, so !(lo <= r && r <= hi) catches it.
        if (first < 0 && !(r >= lo && r <= hi)) first = x;
        mn = r < mn ? r : mn;
        mx = r > mx ? r : mx;
      }
      const long row = y + long(ny) * z;
      rmin[row] = mn; rmax[row] = mx; bad[row] = first;
    }
}

template void compute_moments<double>(const double*, const Shape&, bool, const Bgk<double>&, MomentsView);
template void compute_moments<float>(const float*, const Shape&, bool, const Bgk<float>&, MomentsView);
template void scan_density<double>(const double*, const Shape&, bool, double, double, RowHealthView);
template void scan_density<float>(const float*, const Shape&, bool, double, double, RowHealthView);

}  // namespace lbdem
