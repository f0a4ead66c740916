// BGK collision of one cell on shifted populations, with optional Guo forcing.
// Written once; every streaming variant calls it on its gathered values.
#pragma once

#include "d3q15.hpp"

namespace lbdem {

template <class T>
struct Bgk {
  T omega;       // 1 / tau
  T fx, fy, fz;  // uniform body force density (lattice units), used when Forced
};

LBDEM_DECLARE_TARGET_BEGIN
// BGK in pair form: for each pair (q, opp q) the equilibrium splits into an even
// part w (drho + rho (4.5 (c.u)^2 - 1.5 u^2)) and an odd part 3 w rho c.u, so each
// pair needs one c.u. Same arithmetic as f += omega (feq - f) up to rounding.
// Written in the momentum j = rho u (rho u^2 = j^2 / rho, rho (c.u)^2 = (c.j)^2 /
// rho, rho c.u = c.j), with drho and j summed as trees: 1/rho enters once per pair
// at the end, so the division runs beside the rest and the chain from the loads to
// the stores is about half as long (in-cache 1.1-1.2x per line; perf-reports).
// The D3Q15 pairs are written out (checked against d3q15.hpp by the static_asserts).
static_assert(d3q15::cx[1] == 1 && d3q15::cy[3] == 1 && d3q15::cz[5] == 1);
static_assert(d3q15::cx[7] == 1 && d3q15::cy[7] == 1 && d3q15::cz[7] == 1);
static_assert(d3q15::cx[9] == 1 && d3q15::cy[9] == 1 && d3q15::cz[9] == -1);
static_assert(d3q15::cx[11] == 1 && d3q15::cy[11] == -1 && d3q15::cz[11] == 1);
static_assert(d3q15::cx[13] == -1 && d3q15::cy[13] == 1 && d3q15::cz[13] == 1);
// Unit: omega = 1 (tau = 1, the paper's and the default scenes' value), where the
// update f + omega (feq - f) is feq itself: the same result in exact arithmetic
// without the 15 subtractions and multiply-adds (the kernels choose it when omega
// is exactly 1; tests/test_kernels.cpp compares the two forms).
template <class T, bool Forced, bool Unit = false>
LBDEM_INLINE void collide_bgk(T (&f)[d3q15::Q], const Bgk<T>& p) {
  using namespace d3q15;
  constexpr int P = (Q - 1) / 2;  // pairs (2k+1, 2k+2)
  T sum[P], dif[P];
  LBDEM_UNROLL
  for (int k = 0; k < P; ++k) {
    sum[k] = f[2 * k + 1] + f[2 * k + 2];
    dif[k] = f[2 * k + 1] - f[2 * k + 2];
  }
  // drho as a tree (short dependency chain)
  const T drho = ((f[0] + sum[0]) + (sum[1] + sum[2])) + ((sum[3] + sum[4]) + (sum[5] + sum[6]));
  // j as a tree over the D3Q15 pairs: 0..2 axis (x, y, z), 3..6 diagonals
  // (1,1,1), (1,1,-1), (1,-1,1), (-1,1,1) (the static_asserts above)
  const T d34 = dif[3] + dif[4];
  T jx = (dif[0] + d34) + (dif[5] - dif[6]);
  T jy = (dif[1] + d34) + (dif[6] - dif[5]);
  T jz = (dif[2] + (dif[3] - dif[4])) + (dif[5] + dif[6]);
  if constexpr (Forced) {
    jx += T(0.5) * p.fx;
    jy += T(0.5) * p.fy;
    jz += T(0.5) * p.fz;
  }
  const T rho = T(1) + drho;
  const T inv = T(1) / rho;
  // rho u^2 = j^2 / rho and rho (c.u)^2 = (c.j)^2 / rho: 1/rho enters once per
  // pair at the end, so the division runs beside the rest.
  const T jsq = jx * jx + jy * jy + jz * jz;
  const T om = p.omega;
  const T jxy = jx + jy;
  const T cj_k[P] = {jx, jy, jz, jxy + jz, jxy - jz, (jx - jy) + jz, (jy + jz) - jx};
  if constexpr (Unit) f[0] = T(w[0]) * (drho - T(1.5) * jsq * inv);
  else f[0] += om * (T(w[0]) * (drho - T(1.5) * jsq * inv) - f[0]);
  T uF = T(0);  // u . F (Guo forcing)
  if constexpr (Forced) uF = (jx * p.fx + jy * p.fy + jz * p.fz) * inv;
  LBDEM_UNROLL
  for (int k = 0; k < P; ++k) {
    const int q = 2 * k + 1;
    const T cj = cj_k[k];
    const T a = T(4.5) * cj * cj - T(1.5) * jsq;
    const T even = T(w[q]) * (drho + inv * a);
    const T odd = T(w[q] * 3) * cj;
    if constexpr (Unit) {
      f[q] = even + odd;
      f[q + 1] = even - odd;
    } else {
      f[q] += om * (even + odd - f[q]);
      f[q + 1] += om * (even - odd - f[q + 1]);
    }
    if constexpr (Forced) {
      // Guo et al. (2002): S_q = (1 - omega/2) w_q [3 (c - u) + 9 (c.u) c] . F;
      // S_opp has the same even part (-3 u.F) and the opposite odd part.
      const T cu = cj * inv;
      const T cF = (cx[q] ? T(cx[q]) * p.fx : T(0)) + (cy[q] ? T(cy[q]) * p.fy : T(0)) +
                   (cz[q] ? T(cz[q]) * p.fz : T(0));
      const T g = (T(1) - T(0.5) * om) * T(w[q]);
      const T se = g * (T(9) * cu * cF - T(3) * uF);
      const T so = g * T(3) * cF;
      f[q] += se + so;
      f[q + 1] += se - so;
    }
  }
  if constexpr (Forced) {
    f[0] += (T(1) - T(0.5) * om) * T(w[0]) * (T(-3) * uF);
  }
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
