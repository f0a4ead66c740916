// Moving walls at the y boundaries: Ladd's half-way bounce-back with the wall
// velocity, and the Galilean-invariant momentum exchange (Wen et al. 2014),
//   f_j(x, t+1) = f*_i(x, t) - 6 w_i rho0 (c_i . u_w),   j = opp(i), c_i into the wall,
//   F_link = (c_i - u_w) f*_i - (c_j - u_w) f_j(new)       (force of the fluid on the wall).
// rho0 = 1 (the reference density, as in Ladd 1994): the wall term then adds no
// mass for tangential walls and needs no density at the wall cell.
//
// Where a population sits depends on the streaming scheme and the phase:
//   AAEven (after the even AA step):  f*_i(x) in slot opp(i) of x; f_j(x) is read from slot opp(j) of x - c_j
//   AAOdd  (after the odd AA step):   f*_i(x) in slot i of x + c_i; f_j(x) is read from slot j of x
//   Pull   (before a pull step):      f*_i(x) in slot i of x;       f_j(x) is read from slot j of x - c_j
#pragma once

#include "bounce_link.hpp"
#include "shape.hpp"

namespace lbdem {

enum class WallSide { Bottom, Top };

// Applies the wall rule on the whole wall plane. If force_rows is not null, it
// receives the momentum-exchange force summed along x for each z row
// (force_rows[3*z + d]), so the caller can add rows in a fixed order. Cells
// flagged in `covered` (rows of Shape::nxv, index nxv*(y + ny*z) + x; may be null)
// lie inside a particle: they get no wall rule and add no wall force.
template <class T>
void wall_bounce_back(T* f, const Shape& s, Layout layout, WallSide side, const double uw[3],
                      double* force_rows, const CoverFlag* covered = nullptr);

// One z row of wall_bounce_back (one compiled copy: the wall passes and the
// two-step sweep give the same bits); force_row (3 values, may be null) receives
// the row's force.
LBDEM_DECLARE_TARGET_BEGIN
template <class T>
LBDEM_ONE_COPY void wall_row(T* f, const Shape& s, Layout layout, WallSide side, const double uw[3], int z,
                             const CoverFlag* covered, double* force_row);
LBDEM_DECLARE_TARGET_END

}  // namespace lbdem
