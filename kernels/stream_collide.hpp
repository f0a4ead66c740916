// Fused stream + BGK collide over all interior cells (bulk fast path).
// Boundaries are handled outside, on ghost layers (halo.hpp, walls.hpp).
//
// AA pattern (Bailey et al. 2009), one array, in place:
//   even step: read f_q(x) from slot q,              write f*_q(x) to slot opp(q) of x;
//   odd step:  read f_q(x) from slot opp(q) of x-c_q, write f*_q(x) to slot q of x+c_q.
//   After an odd step the array holds f(x) in natural order again.
// Pull, two arrays: read f_q(x) = src[q](x - c_q) (post-collision), write dst[q](x).
#pragma once

#include "collide_bgk.hpp"
#include "halo.hpp"
#include "particle_bb.hpp"
#include "shape.hpp"

namespace lbdem {

enum class Scheme { AA, Pull };

// Even step; on hosts (exec::kRowFusion) it also fills the x-periodic ghosts of
// each row right after the row (fill_periodic_ghosts then skips x).
// fill_z (walls in y, periodic z): hosts also copy the rows of the planes z = 0
// and nz - 1 into the opposite ghost plane right after each row; returns whether
// it did (then fill_periodic_ghosts(..., skip_z = true)).
template <class T, bool Forced>
bool stream_collide_aa_even(T* f, const Shape& s, const Bgk<T>& p, bool fill_z = false);
// Odd step. On hosts it loads and stores whole aligned 64-byte lines and shifts
// by one cell in registers; the plain-loop form with shifted (split-line)
// accesses is the device build's (and the host's for an array that is not
// 64-byte aligned) and stays callable as a reference (same values to rounding).
// fold_x (x-periodic grids): the host form also folds the x ghosts of the rows it
// writes into, right after each row; it returns whether it did, and then
// fold_periodic_ghosts(..., x_rows_done = true) completes the fold.
template <class T, bool Forced>
bool stream_collide_aa_odd(T* f, const Shape& s, const Bgk<T>& p, bool fold_x = false);
template <class T, bool Forced>
void stream_collide_aa_odd_loops(T* f, const Shape& s, const Bgk<T>& p);
// Even and odd step in one sweep (host; walls in y, periodic x and z): the even
// step with its x ghosts, z ghost planes and wall rule (force of each wall row z
// into rows_bottom / rows_top [3 z ..]), then the odd step with the x fold of
// its rows (stream_collide_aa_odd's fold_x); the caller completes the odd step
// with fold_periodic_ghosts(..., x_rows_done = true) and the odd wall rule. The
// same bits as the two steps. Returns false (nothing done) on a device build or
// an array that is not 64-byte aligned.
struct PairWalls {
  const double* u_bottom;
  const double* u_top;
  double* rows_bottom;  // 3 per z row
  double* rows_top;
};
template <class T, bool Forced>
bool stream_collide_aa_pair(T* f, const Shape& s, const Bgk<T>& p, const PairWalls& w);
template <class T, bool Forced>
void stream_collide_pull(const T* src, T* dst, const Shape& s, const Bgk<T>& p);
// AA steps with particles: covered cells are left unchanged and each row's particle
// links (particle_bb.hpp, FusedLinks) are applied right after the row.
template <class T, bool Forced>
bool stream_collide_aa_even_fused(T* f, const Shape& s, const Bgk<T>& p, const FusedLinks& links,
                                  bool fill_z = false);
template <class T, bool Forced>
bool stream_collide_aa_odd_fused(T* f, const Shape& s, const Bgk<T>& p, const FusedLinks& links,
                                 bool fold_x = false);
// Collision without streaming, slots kept (tests of the collision alone).
template <class T, bool Forced>
void collide_in_place(T* f, const Shape& s, const Bgk<T>& p);

// Bytes moved per cell update by each scheme (for GB/s counters).
constexpr double bytes_per_cell(Scheme sch, int real_size) {
  return (sch == Scheme::AA ? 2.0 : 3.0) * d3q15::Q * real_size;
}

}  // namespace lbdem
