#include "stream_collide.hpp"

#include "walls.hpp"

#if !defined(LBDEM_OFFLOAD)
#include "lanes.hpp"
#include <omp.h>
#include <thread>
#endif

#include <bit>
#include <cstdint>
#include <type_traits>

namespace lbdem {

using d3q15::opposite;
using d3q15::Q;

namespace {
// Host bulk steps: each line of the 15 streams is prefetched
// (for writing) this many lines ahead; measured 1.08-1.14x on the paper grid at
// 2 threads against no prefetch (distances 2, 4, 8, 16 tried; perf-reports).
#if !defined(LBDEM_OFFLOAD)
constexpr int kPrefetchLines = 8;
#endif
// Branch-free select on the bit patterns (vectorises as a blend; a ternary on the
// store target becomes a conditional store, which stops the vectoriser).
template <class T>
using Bits = std::conditional_t<sizeof(T) == 8, std::uint64_t, std::uint32_t>;
template <class T>
inline Bits<T> cover_mask(int covered) { return Bits<T>(0) - Bits<T>(covered != 0); }  // all ones if covered
template <class T>
inline T blend(T fresh, T old, Bits<T> keep_old) {
  const Bits<T> a = std::bit_cast<Bits<T>>(fresh), b = std::bit_cast<Bits<T>>(old);
  return std::bit_cast<T>((a & ~keep_old) | (b & keep_old));
}
// Boundary entries of row (y, z) applied after the row (host); see particle_bb.hpp.
template <class T>
inline void row_links(T* f, const Shape& s, const FusedLinks& L, Layout layout, int y, int z) {
  const long r = y + long(s.ny) * z, rows = long(s.ny) * s.nz;
  const long* end = L.row_end ? L.row_end : L.row_start + 1;  // end[r]: row r's end
  const bool next = L.fetch_next && r + 1 < rows;
  if (L.row_start[r] < end[r])
    for (int pass = 0; pass < L.entry_passes; ++pass)
      apply_row_entries(f, s, L.periodic_y ? s.ny : 1e300, layout, L.cells, L.rigid, L.galilean, L.stresslet, y, z,
                        L.row_start[r], end[r], L.acc, L.acc_s, next ? end[r + 1] : 0, false,
                        next ? L.row_start[r + 1] : -1);
}
#if !defined(LBDEM_OFFLOAD)
// FusedLinks::handoff. Before row r's sweep: the thread's last ny + 1 rows wait for
// the next thread's first ones.
inline void handoff_wait(const FusedLinks* L, const Shape& s, int y, int z) {
  if (!L || !L->handoff) return;
  const int t = omp_get_thread_num();
  if (y + long(s.ny) * z != L->handoff_rows[2 * t + 1]) return;
  // spin; yield now and then (more threads than cores: the neighbour may be waiting for a core)
  for (long spins = 1; __atomic_load_n(&L->handoff[t + 1], __ATOMIC_ACQUIRE) < L->epoch; ++spins) {
    __builtin_ia32_pause();
    if (spins % 4096 == 0) std::this_thread::yield();
  }
}
// After row r's sweep and entries: the thread's first ny + 1 rows are done.
inline void handoff_release(const FusedLinks* L, const Shape& s, int y, int z) {
  if (!L || !L->handoff) return;
  const int t = omp_get_thread_num();
  if (y + long(s.ny) * z == L->handoff_rows[2 * t]) __atomic_store_n(&L->handoff[t], L->epoch, __ATOMIC_RELEASE);
}
#endif
template <class T>
void all_row_links(T* f, const Shape& s, const FusedLinks& L, Layout layout) {
  particle_bounce_back(f, s, L.periodic_y, layout, L.cells, L.rigid, L.acc, L.acc_s, L.row_start, L.galilean,
                       L.stresslet, L.fetch_next, L.row_end);
}

LBDEM_DECLARE_TARGET_BEGIN
// One cell of the AA even step (Swap: stored to the opposite slots) or of the
// in-place collision. Blend: covered cells (keep all ones) write back what they
// loaded: each store target still holds the value loaded from it, so it is read
// again (an L1 hit) and blended (unconditional full-vector stores; masked stores
// are slow here, and a copy of the loaded values would spill registers).
template <class T, bool Forced, bool Swap, bool Blend, bool Unit>
LBDEM_INLINE void local_cell(T* __restrict f, long n, long cells, const Bgk<T>& par, Bits<T> keep) {
  T v[Q];
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) v[q] = f[q * cells + n];
  collide_bgk<T, Forced, Unit>(v, par);
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    T& t = f[(Swap ? opposite(q) : q) * cells + n];
    if constexpr (Blend) t = blend(v[q], t, keep);
    else t = v[q];
  }
}
// One cell of the AA odd step (plain loops): reads slot opp(q) at x - c_q, writes
// slot q at x + c_q; Blend as in local_cell (slot q at x + c_q was read as v[opp q]).
template <class T, bool Forced, bool Blend, bool Unit>
LBDEM_INLINE void odd_cell(T* __restrict f, long n, long cells, long sx, long sxy, const Bgk<T>& par,
                           Bits<T> keep) {
  T v[Q];
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
    v[q] = f[opposite(q) * cells + n - o];
  }
  collide_bgk<T, Forced, Unit>(v, par);
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
    T& t = f[q * cells + n + o];
    if constexpr (Blend) t = blend(v[q], t, keep);
    else t = v[q];
  }
}
LBDEM_DECLARE_TARGET_END

#if !defined(LBDEM_OFFLOAD)
// One row of collide_local without particles (host): whole lines, each line of
// the 15 streams prefetched for writing kPrefetchLines lines ahead (Prefetch).
// Ghosts: the row's x = nx ghosts (slots streaming in +x) are stored with the row,
// from x = 0's new values kept after the first line: a store into the row's last
// line, still in L1 (halo.hpp, x_inner_row, for x = -1). The plain even step runs
// these rows without the prefetch: without the ghost stores into the previous
// row's last line, the sweep by whole lines ran 8-16 % faster without it in double
// and the same in float (perf-reports/2026-12-24-session25-row-ghosts.md); the
// pair's even rows, between odd rows, keep it. Both flags are template arguments:
// as run-time flags the loop kept both paths, and GCC spilled stream pointers and
// vectors (31 stack accesses per line); compile-time, 9 are left (+2-4 % on the even
// step in steady state, perf-reports/2026-12-25-session35-even-step-spills.md).
template <class T, bool Forced, bool Swap, bool Unit, bool Ghosts, bool Prefetch>
LBDEM_INLINE void local_row(T* __restrict f, const Shape& s, const Bgk<T>& par, int y, int z) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv;
  constexpr int NL = 64 / sizeof(T);
  const long row = base + sx * y + sxy * z;
  T first[Q] = {};
  for (int xb = 0; xb < nx; xb += NL) {
    if constexpr (Prefetch) {
      const long n = row + xb + kPrefetchLines * NL;
      LBDEM_UNROLL
      for (int q = 0; q < Q; ++q) __builtin_prefetch(&f[q * cells + n], 1, 3);
    }
    LBDEM_LINE_SIMD(NL)
    for (int x = xb; x < xb + NL; ++x)
      local_cell<T, Forced, Swap, false, Unit>(f, row + x, cells, par, Bits<T>(0));
    if (Ghosts && xb == 0) {  // x = 0's new values, for the x = nx ghost after the row
      LBDEM_UNROLL
      for (int q = 0; q < Q; ++q)
        if (d3q15::cx[q] > 0) first[q] = f[q * cells + row];
    }
  }
  if constexpr (Ghosts) {
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q)
      if (d3q15::cx[q] > 0) f[q * cells + row + s.nx] = first[q];
  }
}
// Covered cells among the line of cells [x, x + N) of a row (host, whole lines).
template <int N>
inline int covered_in_line(const CoverFlag* c) {
  int k = 0;
  for (int i = 0; i < N; ++i) k += c[i] != 0;
  return k;
}
#endif

// fill_z (host, Swap, walls in y): rows of the planes z = 0 and nz - 1 are also
// copied into the opposite z ghost plane right after the row (x ghosts included),
// which is the z part of fill_periodic_ghosts for rows inside the walls.
template <class T, bool Forced, bool Swap, bool WithLinks, bool Unit>
void collide_local(T* __restrict f, const Shape& s, const Bgk<T>& p, const FusedLinks* links = nullptr,
                   bool fill_z = false) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
#if !defined(LBDEM_OFFLOAD)
  const CoverFlag* __restrict covered = WithLinks ? links->covered : nullptr;
#else
  const exec::Raw<const CoverFlag> cov_k{WithLinks ? links->covered : nullptr};  // a kernel address
  (void)fill_z;  // no per-row work in the device loop (callers get false back)
#endif
  const Bgk<T> par = p;
#if !defined(LBDEM_OFFLOAD)
  // Shape::tail_alias: a row's x = -1 is the previous row's swept cell nxv - 1, so
  // a row's x ghosts are filled after the previous row's sweep: within a thread
  // they come in that order; a thread whose first row follows another thread's
  // row (y > 0) fills that row's ghosts after every thread's sweep.
  const bool defer_first = Swap && s.tail_alias();
  // whole-line odd step follows (aligned array): the x = nx ghosts go with the row's
  // sweep, x = -1 only on the y and z boundary rows (halo.hpp, x_inner_row)
  const bool split = !WithLinks && Swap && s.nx < s.nxv && reinterpret_cast<std::uintptr_t>(f) % 64 == 0;
  auto row_ghosts = [&](int y, int z) {
    fill_row_x_ghosts_after(f, s, y, z, split);
    if (fill_z && (z == 0 || z == nz - 1)) fill_row_z_ghost(f, s, y, z);
  };
#pragma omp parallel
  {
  long deferred = -1;
  bool first = true;
#pragma omp for collapse(2) schedule(static)
#else
  LBDEM_ROWS_LOOP
#endif
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
#if !defined(LBDEM_OFFLOAD)
      const bool defer = first && defer_first && y > 0;
      first = false;
      if (defer) deferred = y + long(ny) * z;
      if constexpr (WithLinks) handoff_wait(links, s, y, z);
      // Whole lines: prefetch ahead; with links, a line whose cells are all covered
      // is skipped (nothing in it changes), a line with none runs without the blend.
      constexpr int NL = 64 / sizeof(T);
      const CoverFlag* crow = WithLinks ? covered + long(nx) * (y + long(ny) * z) : nullptr;
      if constexpr (!WithLinks) {
        if (split) local_row<T, Forced, Swap, Unit, true, false>(f, s, par, y, z);
        else local_row<T, Forced, Swap, Unit, false, true>(f, s, par, y, z);
      } else {
        for (int xb = 0; xb < nx; xb += NL) {
          {
            const long n = base + xb + sx * y + sxy * z + kPrefetchLines * NL;
            LBDEM_UNROLL
            for (int q = 0; q < Q; ++q) __builtin_prefetch(&f[q * cells + n], 1, 3);
          }
          const int ncov = links->skip_solid ? covered_in_line<NL>(crow + xb) : -1;
          if (ncov == NL) continue;
          if (ncov == 0) {
            LBDEM_LINE_SIMD(NL)
            for (int x = xb; x < xb + NL; ++x)
              local_cell<T, Forced, Swap, false, Unit>(f, base + x + sx * y + sxy * z, cells, par, Bits<T>(0));
          } else {
            Bits<T> keep[NL];  // masks of T's width, so the line is one vector of T
            for (int k = 0; k < NL; ++k) keep[k] = cover_mask<T>(crow[xb + k]);
            LBDEM_LINE_SIMD(NL)
            for (int x = xb; x < xb + NL; ++x)
              local_cell<T, Forced, Swap, true, Unit>(f, base + x + sx * y + sxy * z, cells, par, keep[x - xb]);
          }
        }
      }
#else
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        if constexpr (WithLinks)
          local_cell<T, Forced, Swap, true, Unit>(f, n, cells, par, cover_mask<T>(cov_k.p[x + long(nx) * (y + long(ny) * z)]));
        else
          local_cell<T, Forced, Swap, false, Unit>(f, n, cells, par, Bits<T>(0));
      }
#endif
      LBDEM_AFTER_ROW(if constexpr (WithLinks) {
                        row_links(f, s, *links, Layout::AAEven, y, z);
                        handoff_release(links, s, y, z);
                      }
                      if constexpr (Swap) {
                        if (!defer) row_ghosts(y, z);
                      })
    }
#if !defined(LBDEM_OFFLOAD)
  if (deferred >= 0) row_ghosts(int(deferred % ny), int(deferred / ny));  // after the loop's barrier
  }  // omp parallel
#endif
  if constexpr (WithLinks && !exec::kRowFusion) all_row_links(f, s, *links, Layout::AAEven);
}

template <class T, bool Forced, bool WithLinks, bool Unit>
void aa_odd(T* __restrict f, const Shape& s, const Bgk<T>& p, const FusedLinks* links = nullptr) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
#if !defined(LBDEM_OFFLOAD)
  const CoverFlag* __restrict covered = WithLinks ? links->covered : nullptr;
#else
  const exec::Raw<const CoverFlag> cov_k{WithLinks ? links->covered : nullptr};  // a kernel address
#endif
  const Bgk<T> par = p;
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
#if !defined(LBDEM_OFFLOAD)
      if constexpr (WithLinks) handoff_wait(links, s, y, z);
      if constexpr (WithLinks) {  // lines as in collide_local: all-covered skipped, blend only where needed
        constexpr int NL = 64 / sizeof(T);
        const CoverFlag* crow = covered + long(nx) * (y + long(ny) * z);
        for (int xb = 0; xb < nx; xb += NL) {
          const int ncov = links->skip_solid ? covered_in_line<NL>(crow + xb) : -1;  // -1: blend all
          if (ncov == NL) continue;
          if (ncov == 0) {
            LBDEM_LINE_SIMD(NL)
            for (int x = xb; x < xb + NL; ++x)
              odd_cell<T, Forced, false, Unit>(f, base + x + sx * y + sxy * z, cells, sx, sxy, par, Bits<T>(0));
          } else {
            Bits<T> keep[NL];
            for (int k = 0; k < NL; ++k) keep[k] = cover_mask<T>(crow[xb + k]);
            LBDEM_LINE_SIMD(NL)
            for (int x = xb; x < xb + NL; ++x)
              odd_cell<T, Forced, true, Unit>(f, base + x + sx * y + sxy * z, cells, sx, sxy, par, keep[x - xb]);
          }
        }
      } else {
        LBDEM_ROWS_LOOP_INNER
        for (int x = 0; x < nx; ++x) odd_cell<T, Forced, false, Unit>(f, base + x + sx * y + sxy * z, cells, sx, sxy, par, Bits<T>(0));
      }
#else
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        if constexpr (WithLinks)
          odd_cell<T, Forced, true, Unit>(f, n, cells, sx, sxy, par, cover_mask<T>(cov_k.p[x + long(nx) * (y + long(ny) * z)]));
        else
          odd_cell<T, Forced, false, Unit>(f, n, cells, sx, sxy, par, Bits<T>(0));
      }
#endif
      LBDEM_AFTER_ROW(if constexpr (WithLinks) {
                        row_links(f, s, *links, Layout::AAOdd, y, z);
                        handoff_release(links, s, y, z);
                      })
    }
  if constexpr (WithLinks && !exec::kRowFusion) all_row_links(f, s, *links, Layout::AAOdd);
}
#if !defined(LBDEM_OFFLOAD)
// AA odd step with aligned lines (host). Slot q of cell n + c_q holds what cell n
// reads as v[opp q] and later writes as v[q]: one stream per slot, shifted by
// c_qx in x. Instead of split-line loads and stores, each stream's aligned lines
// are loaded (twice, the second time from L1) and the one-cell shift is done in
// registers (C: the previous line's results, whose edge lane goes into the next
// store). Same arithmetic as aa_odd (to the rounding of multiply-add contraction).
//
// With particle links (the host fused odd step): covered cells keep the slots they
// would write (their collision result is replaced by what was loaded from those
// slots, lane by lane, before the shift: slot q of cell n + c_q is read as v[opp q]
// and written as v[q], so input and output share lanes), lines whose cells are all
// covered pass their loads through without the collision (skip_solid), and each
// row's boundary entries run after the row (particle_bb.hpp). Every other line runs
// the one copy of the collision and selects, so that a line gives the same bits
// with or without covered cells.
//
// fold_x: each row also folds the x-periodic ghosts its streams wrote into
// (slot q of row (y + c_qy, z + c_qz) for c_qx != 0, rows y + c_qy in [0, ny)):
// x = -1 -> nx - 1 for c_qx = -1, x = nx -> 0 for c_qx = +1, right after the row,
// while the lines are in cache. Each such (row, slot) pair has one source row, and
// neither location is read or written by any other cell of the step (the ghost
// cell x = nx writes garbage into x = nx - 1 first, in this same row), so this is
// the global fold's x part for those rows; fold_periodic_ghosts(x_rows_done)
// does the rest (the rows whose values arrive through the y and z folds).
// One row of aa_odd_lines (below), without its boundary entries.
template <class T, bool Forced, bool WithLinks, bool Unit>
LBDEM_INLINE void odd_row_lines(T* __restrict f, const Shape& s, const Bgk<Lanes<T>>& pv,
                                [[maybe_unused]] const CoverFlag* __restrict covered, [[maybe_unused]] bool skip,
                                int y, int z, bool fold_x) {
  using namespace d3q15;
  using L = Lanes<T>;
  using V = typename L::Vec;
  typedef Bits<T> M __attribute__((vector_size(64)));
  constexpr int N = L::N;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int K = s.nxv / N, ny = s.ny;  // nxv: whole lines (shape.hpp)
  T* P[Q];  // slot q's stream in row (y + c_qy, z + c_qz), at x = 0
  V C[Q] = {};  // previous line's results (their edge lane goes into the next store)
  // x_inner_row: rows whose x = -1 ghost the plain even step leaves alone; their
  // x = -1 is read as its periodic image x = nx - 1, and (folding rows) the first
  // cell's -x result goes straight to x = nx - 1 in the row's last store. With links
  // the even step fills every x ghost and the entries read x = -1 after this step,
  // so the fused step keeps the ghosts (and its speed: 2.5 % slower at alpha 0.4 with
  // the reads of x = nx - 1).
  bool inner[Q], direct[Q];  // direct: inner and folding
  T first[Q] = {};
  // late: a +x stream's line 0 is stored after the row, with x = 0 folded in (the
  // value of x = nx, known only then), instead of stored first and folded into
  // afterwards by a scalar store to a line long out of L1 (no links: entries
  // would write into it meanwhile)
  bool late[Q];
  V line0[Q] = {};
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    P[q] = f + q * cells + base + sx * (y + cy[q]) + sxy * (z + cz[q]);
    if (cx[q] == 1) C[q][N - 1] = P[q][0];  // x = 0 of slot q: kept
    inner[q] = !WithLinks && cx[q] == -1 && x_inner_row(s, y + cy[q], z + cz[q]);
    direct[q] = fold_x && inner[q];
    late[q] = !WithLinks && fold_x && cx[q] == 1 && s.nx < s.nxv && y + cy[q] >= 0 && y + cy[q] < ny;
  }
  // the next row's x = nx - 1 reads (k = 0 below), which would otherwise start that
  // row with a miss (its last line is far ahead of the stream)
  if (const int yn = y + 1 < ny ? y + 1 : 0, zn = y + 1 < ny ? z : z + 1; !WithLinks && zn < s.nz) {
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q)
      if (cx[q] == -1) __builtin_prefetch(f + q * cells + base + sx * (yn + cy[q]) + sxy * (zn + cz[q]) + s.nx - 1, 0, 3);
  }
  // one line k. Without links line 0 is peeled (LineK::First, then LineK::Rest), so
  // that the main loop has no per-stream flags (one core: +10 % in double); the fused
  // step keeps one loop that tests k == 0 (LineK::Any): peeled, the coupled step was
  // 2-3 % slower with spheres (perf-reports/2026-12-24-session26-odd-peel.md)
  enum class LineK { First, Rest, Any };
  auto line = [&]<LineK Which>(int k) __attribute__((always_inline)) {
    const bool is_first = Which == LineK::First || (Which == LineK::Any && k == 0);
    L v[Q];
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q) __builtin_prefetch(P[q] + long(N) * (k + kPrefetchLines), 1, 3);
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q) {
      T* ptr = P[q] + long(N) * k;
      if (cx[q] == 0) v[opposite(q)] = L(L::load(ptr));
      // the two lines are not yet written (line k-1 of a c_x = -1 stream is stored after)
      else if (cx[q] == 1) v[opposite(q)] = L(L::template window<1>(L::load(ptr), L::load(ptr + N)));
      else if (is_first && inner[q]) v[opposite(q)] = L(L::template window<N - 1>(L(double(P[q][s.nx - 1])).v, L::load(ptr)));
      else v[opposite(q)] = L(L::template window<N - 1>(L::load(ptr - N), L::load(ptr)));
    }
    if constexpr (WithLinks) {
      const CoverFlag* c = covered + long(s.nxv) * (y + long(ny) * z) + long(N) * k;
      int ncov = 0;
      for (int j = 0; j < N; ++j) ncov += c[j] != 0;
      L in[Q];
      LBDEM_UNROLL
      for (int q = 0; q < Q; ++q) in[q] = v[opposite(q)];
      if (skip && ncov == N) {  // all covered: every slot keeps what was loaded from it
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) v[q] = in[q];
      } else {
        M keep;
        for (int j = 0; j < N; ++j) keep[j] = c[j] != 0 ? Bits<T>(~Bits<T>(0)) : Bits<T>(0);
        collide_bgk<L, Forced, Unit>(v, pv);
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) v[q] = L(keep != 0 ? in[q].v : v[q].v);
      }
    } else {
      collide_bgk<L, Forced, Unit>(v, pv);
    }
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q) {
      T* ptr = P[q] + long(N) * k;
      if (cx[q] == 0) {
        L::store(ptr, v[q].v);
      } else if (cx[q] == 1) {  // cells x+1 .. x+N: line k gets C's last lane and N-1 new ones
        if (is_first && late[q]) line0[q] = L::template window<N - 1>(C[q], v[q].v);
        else L::store(ptr, L::template window<N - 1>(C[q], v[q].v));
        C[q] = v[q].v;
      } else {  // cells x-1 .. x+N-2: line k-1 gets C's N-1 and the first new one
        if (!is_first) L::store(ptr - N, L::template window<1>(C[q], v[q].v));
        else if (direct[q]) first[q] = v[q].v[0];
        else ptr[-1] = v[q].v[0];
        C[q] = v[q].v;
      }
    }
  };
  if constexpr (WithLinks) {
    for (int k = 0; k < K; ++k) line.template operator()<LineK::Any>(k);
  } else {
    line.template operator()<LineK::First>(0);
    for (int k = 1; k < K; ++k) line.template operator()<LineK::Rest>(k);
  }
  // The last cell's +x results go to x = nxv only where that cell is interior
  // (nxv = nx: x = nxv is the ghost the fold reads); otherwise they are the
  // padding cell's, and x = nxv may be the next row's x = 0 (Shape::tail_alias).
  LBDEM_UNROLL
  for (int q = 0; q < Q; ++q) {
    T* ptr = P[q] + long(N) * K;
    if (cx[q] == 1) {
      if (s.nxv == s.nx) ptr[0] = C[q][N - 1];
      if (late[q]) {  // x = 0 gets x = nx: the result of cell nx - 1, in the last line's C
        line0[q][0] = C[q][s.nx - 1 - (s.nxv - N)];
        L::store(P[q], line0[q]);
      }
    } else if (cx[q] == -1) {
      // cells nxv - N + 1 .. nxv - 1, one cell down; the last cell nxv - 1 is not
      // touched: cell nxv writes it (no cell here), and where it is the next
      // row's x = -1 (Shape::tail_alias), that row's cell 0 does, maybe meanwhile
      V last = L::template window<1>(C[q], C[q]);
      if (direct[q]) last[s.nx - 1 - (s.nxv - N)] = first[q];  // the fold of x = -1, in the store
      L::store_but_last(ptr - N, last);
    }
  }
  if (fold_x) {
    LBDEM_UNROLL
    for (int q = 0; q < Q; ++q) {
      const int yq = y + cy[q];
      if (cx[q] == 0 || yq < 0 || yq >= ny) continue;
      if (cx[q] == -1) {
        if (!direct[q]) P[q][s.nx - 1] = P[q][-1];
      } else if (!late[q]) {
        P[q][0] = P[q][s.nx];
      }
    }
  }
}
template <class T, bool Forced, bool WithLinks, bool Unit>
void aa_odd_lines(T* __restrict f, const Shape& s, const Bgk<T>& p, const FusedLinks* links = nullptr,
                  bool fold_x = false) {
  using L = Lanes<T>;
  const int ny = s.ny, nz = s.nz;
  const Bgk<L> pv{L(double(p.omega)), L(double(p.fx)), L(double(p.fy)), L(double(p.fz))};
  const CoverFlag* __restrict covered = WithLinks ? links->covered : nullptr;
  const bool skip = WithLinks && links->skip_solid;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      if constexpr (WithLinks) handoff_wait(links, s, y, z);
      odd_row_lines<T, Forced, WithLinks, Unit>(f, s, pv, covered, skip, y, z, fold_x);
      if constexpr (WithLinks) {
        row_links(f, s, *links, Layout::AAOdd, y, z);
        handoff_release(links, s, y, z);
      }
    }
}

// Two AA steps in one sweep (host, walls in y, periodic x and z). Each thread owns
// a slab of z planes [z0, z1). Every (slot, position) of the odd step belongs to
// one cell, the odd step of row (y, z) reads and writes only slots of the rows
// (y + {-1, 0, 1}, z + {-1, 0, 1}), and the even step of a row (with its x ghosts,
// its z ghost copy and its wall rule) touches that row and the ghost rows that
// only this row's odd step reads. So a thread first runs the even step of its
// slab's first and last plane, all threads meet at one barrier, and then each
// thread runs the odd step of its rows in order, each row (y, z) once the even
// step of the rows up to (y + 1, z + 1) is done: the even step runs one plane
// and one row ahead, and the grid crosses memory once per two steps (the odd
// step's lines come from one plane back, beyond L2: on the 2-vCPU test VM the
// pair is core-bound, perf-reports/2026-12-23-session23-step-pair.md). The top wall rule of row z waits for the
// even step of row ny - 1 of the planes z - 1 .. z + 1, because the top ghost
// row's x = -1 is the padding cell of row ny - 1 (Shape::tail_alias), which the
// bulk sweep of that row writes. The odd step's wall rule and the periodic fold
// run after the sweep, as after any odd step. Same bits as two steps.
template <class T, bool Forced, bool Unit>
void aa_pair(T* __restrict f, const Shape& s, const Bgk<T>& p, const PairWalls& w) {
  using L = Lanes<T>;
  const Bgk<T> par = p;
  const Bgk<L> pv{L(double(p.omega)), L(double(p.fx)), L(double(p.fy)), L(double(p.fz))};
  const int ny = s.ny, nz = s.nz;
#pragma omp parallel
  {
    const int nt = omp_get_num_threads(), id = omp_get_thread_num();
    const int z0 = int(long(nz) * id / nt), z1 = int(long(nz) * (id + 1) / nt);
    const bool split = s.nx < s.nxv;  // as collide_local (the array is aligned here)
    auto even_row = [&](int y, int z) {
      if (split) local_row<T, Forced, true, Unit, true, true>(f, s, par, y, z);
      else local_row<T, Forced, true, Unit, false, true>(f, s, par, y, z);
      fill_row_x_ghosts_after(f, s, y, z, split);
      if (z == 0 || z == nz - 1) fill_row_z_ghost(f, s, y, z);
      if (y == 0) wall_row(f, s, Layout::AAEven, WallSide::Bottom, w.u_bottom, z, nullptr, w.rows_bottom + 3 * z);
    };
    // planes whose row ny - 1 has its even step: the slab's first and last (before
    // the barrier), the other slabs' (only their first and last are read), and
    // the pipelined planes below top_ez
    int top_ez = z0 + 1;
    auto even_done = [&](int zz) { return zz <= z0 || zz >= z1 - 1 || zz < top_ez; };
    int top = z0;  // next top wall row
    auto tops = [&] {
      while (top < z1 && even_done(top - 1) && even_done(top) && even_done(top + 1)) {
        wall_row(f, s, Layout::AAEven, WallSide::Top, w.u_top, top, nullptr, w.rows_top + 3 * top);
        ++top;
      }
    };
    if (z0 < z1) {
      for (int y = 0; y < ny; ++y) even_row(y, z0);
      if (z1 - 1 > z0)
        for (int y = 0; y < ny; ++y) even_row(y, z1 - 1);
    }
#pragma omp barrier
    if (z0 < z1) {
      tops();
      int ey = 0, ez = z0 + 1;  // the next pipelined even row
      auto even_upto = [&](int yy, int zz) {  // pipelined even rows up to (yy, zz)
        while (ez < z1 - 1 && (ez < zz || (ez == zz && ey <= yy))) {
          even_row(ey, ez);
          if (++ey == ny) {
            ey = 0;
            top_ez = ++ez;
            tops();
          }
        }
      };
      for (int z = z0; z < z1; ++z)
        for (int y = 0; y < ny; ++y) {
          even_upto(y + 1 < ny ? y + 1 : ny - 1, z + 1);
          odd_row_lines<T, Forced, false, Unit>(f, s, pv, nullptr, false, y, z, true);
        }
    }
  }
}
#endif
}  // namespace

// The public kernels choose the collision's form once per sweep: Unit where omega
// is exactly 1 (collide_bgk.hpp).
#define LBDEM_UNIT_DISPATCH(p, call) \
  do {                                \
    if ((p).omega == T(1)) {          \
      constexpr bool Unit = true;     \
      call;                           \
    } else {                          \
      constexpr bool Unit = false;    \
      call;                           \
    }                                 \
  } while (0)

template <class T, bool Forced>
bool stream_collide_aa_even(T* f, const Shape& s, const Bgk<T>& p, bool fill_z) {
  LBDEM_UNIT_DISPATCH(p, (collide_local<T, Forced, true, false, Unit>(f, s, p, nullptr, fill_z && exec::kRowFusion)));
  return fill_z && exec::kRowFusion;
}

template <class T, bool Forced>
void collide_in_place(T* f, const Shape& s, const Bgk<T>& p) {
  LBDEM_UNIT_DISPATCH(p, (collide_local<T, Forced, false, false, Unit>(f, s, p)));
}

template <class T, bool Forced>
bool stream_collide_aa_odd(T* f, const Shape& s, const Bgk<T>& p, bool fold_x) {
#if defined(LBDEM_OFFLOAD)
  (void)fold_x;
  LBDEM_UNIT_DISPATCH(p, (aa_odd<T, Forced, false, Unit>(f, s, p)));
  return false;
#else
  // whole aligned lines need a 64-byte aligned array (AlignedBuffer gives 2 MiB)
  if (reinterpret_cast<std::uintptr_t>(f) % 64 == 0) {
    LBDEM_UNIT_DISPATCH(p, (aa_odd_lines<T, Forced, false, Unit>(f, s, p, nullptr, fold_x)));
    return fold_x;
  }
  LBDEM_UNIT_DISPATCH(p, (aa_odd<T, Forced, false, Unit>(f, s, p)));
  return false;
#endif
}

#if !defined(LBDEM_OFFLOAD)
template <class T, bool Forced>
bool stream_collide_aa_pair(T* f, const Shape& s, const Bgk<T>& p, const PairWalls& w) {
  if (reinterpret_cast<std::uintptr_t>(f) % 64 != 0) return false;  // whole aligned lines
  LBDEM_UNIT_DISPATCH(p, (aa_pair<T, Forced, Unit>(f, s, p, w)));
  return true;
}
#else
template <class T, bool Forced>
bool stream_collide_aa_pair(T*, const Shape&, const Bgk<T>&, const PairWalls&) {
  return false;
}
#endif

template <class T, bool Forced>
void stream_collide_aa_odd_loops(T* f, const Shape& s, const Bgk<T>& p) {
  LBDEM_UNIT_DISPATCH(p, (aa_odd<T, Forced, false, Unit>(f, s, p)));
}

template <class T, bool Forced>
bool stream_collide_aa_even_fused(T* f, const Shape& s, const Bgk<T>& p, const FusedLinks& links, bool fill_z) {
  LBDEM_UNIT_DISPATCH(p, (collide_local<T, Forced, true, true, Unit>(f, s, p, &links, fill_z && exec::kRowFusion)));
  return fill_z && exec::kRowFusion;
}

template <class T, bool Forced>
bool stream_collide_aa_odd_fused(T* f, const Shape& s, const Bgk<T>& p, const FusedLinks& links, bool fold_x) {
#if defined(LBDEM_OFFLOAD)
  (void)fold_x;
  LBDEM_UNIT_DISPATCH(p, (aa_odd<T, Forced, true, Unit>(f, s, p, &links)));
  return false;
#else
  if (links.lines && reinterpret_cast<std::uintptr_t>(f) % 64 == 0) {
    LBDEM_UNIT_DISPATCH(p, (aa_odd_lines<T, Forced, true, Unit>(f, s, p, &links, fold_x)));
    return fold_x;
  }
  LBDEM_UNIT_DISPATCH(p, (aa_odd<T, Forced, true, Unit>(f, s, p, &links)));
  return false;
#endif
}

namespace {
template <class T, bool Forced, bool Unit>
void pull(const T* __restrict src, T* __restrict dst, const Shape& s, const Bgk<T>& p) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
  const Bgk<T> par = p;
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        T v[Q];
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
          v[q] = src[q * cells + n - o];
        }
        collide_bgk<T, Forced, Unit>(v, par);
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) dst[q * cells + n] = v[q];
      }
    }
}
}  // namespace

template <class T, bool Forced>
void stream_collide_pull(const T* __restrict src, T* __restrict dst, const Shape& s,
                         const Bgk<T>& p) {
  LBDEM_UNIT_DISPATCH(p, (pull<T, Forced, Unit>(src, dst, s, p)));
}
#undef LBDEM_UNIT_DISPATCH

#define LBDEM_INSTANTIATE(T, F)                                                        \
  template bool stream_collide_aa_even<T, F>(T*, const Shape&, const Bgk<T>&, bool);   \
  template bool stream_collide_aa_odd<T, F>(T*, const Shape&, const Bgk<T>&, bool);    \
  template void stream_collide_aa_odd_loops<T, F>(T*, const Shape&, const Bgk<T>&);    \
  template bool stream_collide_aa_pair<T, F>(T*, const Shape&, const Bgk<T>&, const PairWalls&); \
  template void stream_collide_pull<T, F>(const T*, T*, const Shape&, const Bgk<T>&);  \
  template void collide_in_place<T, F>(T*, const Shape&, const Bgk<T>&);                 \
  template bool stream_collide_aa_even_fused<T, F>(T*, const Shape&, const Bgk<T>&, const FusedLinks&, bool); \
  template bool stream_collide_aa_odd_fused<T, F>(T*, const Shape&, const Bgk<T>&, const FusedLinks&, bool);
LBDEM_INSTANTIATE(double, false)
LBDEM_INSTANTIATE(double, true)
LBDEM_INSTANTIATE(float, false)
LBDEM_INSTANTIATE(float, true)
#undef LBDEM_INSTANTIATE

}  // namespace lbdem
