// Macroscopic moments from the natural (pre-collision) populations f_q(x):
// density, velocity (with the Guo half-force shift) and the BGK viscous stress
//   sigma_ab = -(1 - omega/2) * Pi^neq_ab,  Pi^neq = sum_q f_q c_qa c_qb - rho cs^2 I - rho u u.
// gather = false: f_q(x) is slot q of x (AA after an odd step).
// gather = true:  f_q(x) is slot q of x - c_q (pull scheme, ghosts filled).
#pragma once

#include "collide_bgk.hpp"
#include "shape.hpp"

namespace lbdem {

struct MomentsView {   // interior-sized SoA outputs (nx*ny*nz each), index x + nx*(y + ny*z)
  double* rho;
  double* u[3];
  double* sigma[6];    // xx, yy, zz, xy, xz, yz; may be null to skip the stress
};

template <class T>
void compute_moments(const T* f, const Shape& s, bool gather, const Bgk<T>& p, MomentsView out);

// Per-row health scan: density range and the first cell (x) in each (y, z) row
// whose density is not finite or outside [lo, hi] (-1 if none).
struct RowHealthView {
  double* rho_min;   // ny*nz
  double* rho_max;
  int* first_bad;
};
template <class T>
void scan_density(const T* f, const Shape& s, bool gather, double lo, double hi, RowHealthView out);

}  // namespace lbdem
