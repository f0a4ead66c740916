// Cells whose owner changed at a map (cover / uncover), as one kernel over the
// changed cells so that it runs where the populations live (host or device):
//  - a cell newly covered by particle `now` hands its fluid momentum j = sum_q f_q c_q
//    (and r x j) to that particle;
//  - a cell uncovered by particle `before` is refilled with the equilibrium at the
//    particle's surface velocity u_b and the mean density of its neighbours that are
//    fluid in both maps (plus their mean non-equilibrium part with `extrapolate`);
//    the particle pays rho u_b (and r x rho u_b).
// The neighbours a refill reads are fluid before and after the map, so no other
// changed cell writes them: the cells are independent. Each cell's momentum goes to
// out[6 k ..] (j, r x j, signed as the particle receives it; zeros for a cell that
// changed between two particles or at the first map); the caller adds them in cell
// order (deterministic).
#pragma once

#include "particle_bb.hpp"
#include "particle_map.hpp"

namespace lbdem {

struct ChangedCell {
  int x, y, z;               // interior cell
  int now, before;           // owner after / before the map (-1: fluid)
  unsigned short fluid_nb;   // bit q: neighbour x + c_q is fluid in both maps
};

LBDEM_DECLARE_TARGET_BEGIN
// The particle whose momentum a changed cell moves: the one that newly covers it
// (not at the first map), the one that uncovered it, or none (-1).
inline int change_particle(const ChangedCell& m, bool first) {
  return (m.before < 0 && !first) ? m.now : (m.now < 0 ? m.before : -1);
}
LBDEM_DECLARE_TARGET_END

// f in the natural layout (AA even); cells and out: kernel addresses.
template <class T>
void cover_uncover(T* f, const Shape& s, bool periodic_y, bool first, bool extrapolate,
                   const ChangedCell* cells, long n, RigidView p, double* out);

}  // namespace lbdem
