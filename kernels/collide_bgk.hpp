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
template <class T, bool Forced>
inline void collide_bgk(T (&f)[d3q15::Q], const Bgk<T>& p) {
  using namespace d3q15;
  T drho = T(0), jx = T(0), jy = T(0), jz = T(0);
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    drho += f[q];
    jx += T(cx[q]) * f[q];
    jy += T(cy[q]) * f[q];
    jz += T(cz[q]) * f[q];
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
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    const T feq = equilibrium_shifted<T>(q, drho, rho, ux, uy, uz, usq);
    f[q] += p.omega * (feq - f[q]);
    if constexpr (Forced) {
      // Guo et al. (2002): S_q = (1 - omega/2) w_q [3 (c - u) + 9 (c.u) c] . F
      const T cu = T(cx[q]) * ux + T(cy[q]) * uy + T(cz[q]) * uz;
      const T sx = T(3) * (T(cx[q]) - ux) + T(9) * cu * T(cx[q]);
      const T sy = T(3) * (T(cy[q]) - uy) + T(9) * cu * T(cy[q]);
      const T sz = T(3) * (T(cz[q]) - uz) + T(9) * cu * T(cz[q]);
      f[q] += (T(1) - T(0.5) * p.omega) * T(w[q]) * (sx * p.fx + sy * p.fy + sz * p.fz);
    }
  }
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
