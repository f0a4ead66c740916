// D3Q15 lattice constants and the BGK equilibrium, written once for every kernel.
// Populations are stored shifted by their rest weight (f~ = f - w_i) so that
// float storage keeps its digits for the small deviations that carry the flow.
#pragma once

#include "exec.hpp"

namespace lbdem::d3q15 {

LBDEM_DECLARE_TARGET_BEGIN
inline constexpr int Q = 15;
// 0: rest; 1..6 axis pairs; 7..14 diagonal pairs. opposite(i) = i +/- 1.
inline constexpr int cx[Q] = {0, 1, -1, 0, 0, 0, 0, 1, -1, 1, -1, 1, -1, -1, 1};
inline constexpr int cy[Q] = {0, 0, 0, 1, -1, 0, 0, 1, -1, 1, -1, -1, 1, 1, -1};
inline constexpr int cz[Q] = {0, 0, 0, 0, 0, 1, -1, 1, -1, -1, 1, 1, -1, 1, -1};
inline constexpr double w[Q] = {2.0 / 9,  1.0 / 9,  1.0 / 9,  1.0 / 9,  1.0 / 9,
                                1.0 / 9,  1.0 / 9,  1.0 / 72, 1.0 / 72, 1.0 / 72,
                                1.0 / 72, 1.0 / 72, 1.0 / 72, 1.0 / 72, 1.0 / 72};
inline constexpr double cs2 = 1.0 / 3.0;

constexpr int opposite(int i) { return i == 0 ? 0 : ((i & 1) ? i + 1 : i - 1); }

// Shifted equilibrium f~eq_i = w_i drho + w_i rho [3 c.u + 4.5 (c.u)^2 - 1.5 u^2],
// drho = rho - 1 = sum of shifted populations (passed separately to keep its digits).
template <class T>
inline T equilibrium_shifted(int i, T drho, T rho, T ux, T uy, T uz, T usq) {
  const T cu = T(cx[i]) * ux + T(cy[i]) * uy + T(cz[i]) * uz;
  const T wi = T(w[i]);
  return wi * drho + wi * rho * (T(3) * cu + T(4.5) * cu * cu - T(1.5) * usq);
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem::d3q15
