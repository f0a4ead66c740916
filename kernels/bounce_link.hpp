// One half-way bounce-back link with a moving boundary (Ladd 1994) and its
// Galilean-invariant momentum exchange (Wen et al. 2014): the reference form of
// one link. The wall rule (walls.cpp, wall_links: one vectorised loop per wall row
// and direction) and the particle entries (particle_bb.cpp: sums per slot, checked
// against this by the BoundaryEntry tests) are the same formulas rearranged for
// their loops. i points from the fluid cell into the boundary, j = opp(i):
//   f_j(new) = f*_i - 6 w_i rho0 (c_i . u_b),  rho0 = 1;
//   F = (c_i - u_b) f*_i - (c_j - u_b) f_j(new)   (force of the fluid on the boundary),
// evaluated on the stored populations f~ = f - w: this drops the constant
// 2 w_i c_i of the rest state, i.e. the force of the reference pressure
// p0 = rho0 c_s^2 = 1/3, which sums to zero over any closed surface but not over
// the surface of a body whose solid cells touch another body's (no fluid cell in
// between): there the gauge keeps the missing faces from producing a spurious
// p0 force. Forces are therefore relative to p0 (a wall's normal force is
// (p - p0) A). `out` and `in` are the array positions of f*_i and f_j for the
// current streaming layout (walls.hpp lists them).
#pragma once

#include "d3q15.hpp"

namespace lbdem {

LBDEM_DECLARE_TARGET_BEGIN
// galilean = false gives the classic exchange F = c_i (f*_i + f_j(new)), which is
// exactly the momentum the fluid loses; the Galilean-invariant form differs by
// -u_b (f*_i - f_j(new)) = -6 w_i rho0 (c_i . u_b) u_b, a mass-flux term.
template <class T>
inline void bounce_link(T* f, long out, long in, int i, double ux, double uy, double uz,
                        double& Fx, double& Fy, double& Fz, bool galilean = true) {
  using namespace d3q15;
  const int j = opposite(i);
  const double fout = double(f[out]);
  const double cu = cx[i] * ux + cy[i] * uy + cz[i] * uz;
  const T fin = T(fout - 6.0 * w[i] * cu);
  f[in] = fin;
  const double a = fout, b = double(fin);
  if (!galilean) ux = uy = uz = 0;
  Fx = (cx[i] - ux) * a - (cx[j] - ux) * b;
  Fy = (cy[i] - uy) * a - (cy[j] - uy) * b;
  Fz = (cz[i] - uz) * a - (cz[j] - uz) * b;
}

// Array positions of f*_i (out) and f_j (in) for a link (cell n, direction i).
enum class Layout { AAEven, AAOdd, Pull };
inline void link_positions(Layout layout, long cells, long n, int i, long oi, long& out, long& in) {
  const int j = d3q15::opposite(i);
  switch (layout) {
    case Layout::AAEven: out = long(j) * cells + n; in = long(i) * cells + n + oi; break;
    case Layout::AAOdd: out = long(i) * cells + n + oi; in = long(j) * cells + n; break;
    default: out = long(i) * cells + n; in = long(j) * cells + n + oi; break;
  }
}
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
