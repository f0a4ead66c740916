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
template <class T, bool Forced>
LBDEM_INLINE void collide_bgk(T (&f)[d3q15::Q], const Bgk<T>& p) {
  using namespace d3q15;
  constexpr int P = (Q - 1) / 2;  // pairs (2k+1, 2k+2)
  T sum[P], dif[P];
  T drho = f[0];
  LBDEM_UNROLL
  for (int k = 0; k < P; ++k) {
    sum[k] = f[2 * k + 1] + f[2 * k + 2];
    dif[k] = f[2 * k + 1] - f[2 * k + 2];
    drho += sum[k];
  }
  T jx = T(0), jy = T(0), jz = T(0);
  LBDEM_UNROLL
  for (int k = 0; k < P; ++k) {
    const int q = 2 * k + 1;
    if (cx[q] != 0) jx += T(cx[q]) * dif[k];
    if (cy[q] != 0) jy += T(cy[q]) * dif[k];
    if (cz[q] != 0) jz += T(cz[q]) * dif[k];
  }
  if constexpr (Forced) {
    jx += T(0.5) * p.fx;
    jy += T(0.5) * p.fy;
    jz += T(0.5) * p.fz;
  }
  const T rho = T(1) + drho;
  const T inv = T(1) / rho;
  const T ux = jx * inv, uy = jy * inv, uz = jz * inv;
  const T usq = ux * ux + uy * uy + uz * uz;
  const T om = p.omega;
  const T base = drho - T(1.5) * rho * usq;  // w-free even part common to all q
  f[0] += om * (T(w[0]) * base - f[0]);
  LBDEM_UNROLL
  for (int k = 0; k < P; ++k) {
    const int q = 2 * k + 1;
    const T cu = (cx[q] ? T(cx[q]) * ux : T(0)) + (cy[q] ? T(cy[q]) * uy : T(0)) +
                 (cz[q] ? T(cz[q]) * uz : T(0));
    const T even = T(w[q]) * (base + T(4.5) * rho * cu * cu);
    const T odd = T(w[q]) * T(3) * rho * cu;
    f[q] += om * (even + odd - f[q]);
    f[q + 1] += om * (even - odd - f[q + 1]);
    if constexpr (Forced) {
      // Guo et al. (2002): S_q = (1 - omega/2) w_q [3 (c - u) + 9 (c.u) c] . F;
      // S_opp has the same even part (-3 u.F) and the opposite odd part.
      const T cF = (cx[q] ? T(cx[q]) * p.fx : T(0)) + (cy[q] ? T(cy[q]) * p.fy : T(0)) +
                   (cz[q] ? T(cz[q]) * p.fz : T(0));
      const T uF = ux * p.fx + uy * p.fy + uz * p.fz;
      const T g = (T(1) - T(0.5) * om) * T(w[q]);
      const T se = g * (T(9) * cu * cF - T(3) * uF);
      const T so = g * T(3) * cF;
      f[q] += se + so;
      f[q + 1] += se - so;
    }
  }
  if constexpr (Forced) {
    const T uF = ux * p.fx + uy * p.fy + uz * p.fz;
    f[0] += (T(1) - T(0.5) * om) * T(w[0]) * (T(-3) * uF);
  }
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
