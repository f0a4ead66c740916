// Same-pattern memory ceilings for D3Q15 SoA lattices (performance.md): move 15
// arrays with the lattice kernels' access pattern and no arithmetic.
//
// The in-place patterns move the value read from array q into array
// ceiling_target(q) = (q + 1) mod 15, a cycle with no fixed point, so that every
// store changes memory. With the pairing q -> opp(q) of the AA step, the rest
// population's f[0] = f[0] is a store of the value just loaded, and GCC 12 removes
// it with its load: those ceilings moved 14 of the 15 arrays while their MLUPS
// counted 15, and read 7-10 % high (perf-reports/2026-12-25-session34-ceiling-14-arrays.md).
// Same bytes per cell either way: each array is read once and written once per cell.
//   in place:            read and write each of the 15 arrays once per cell (2 Q S bytes)
//   in place, prefetch:  the same with each line prefetched for writing 8 lines ahead,
//                        as the host bulk kernels do (so that it counts in the ceiling too)
//   copy:                read 15, write 15 with ordinary stores (3 Q S incl. write-allocate)
//   copy, non-temporal:  read 15, write 15 with streaming stores (2 Q S)
#pragma once

#include <immintrin.h>

#include "kernels/shape.hpp"

namespace lbdem::bench {

enum class CeilingPattern { InPlace, InPlacePrefetch, Copy, CopyNT, AAPattern, PullPattern };

// The array that the in-place ceilings store array q's value into, and (Inverse)
// the cycle run backwards, which puts every value back: a forward pass followed by
// an inverse one leaves the array as it was, so the benchmark's ceilings can run on
// the kernel's own populations (bench_fluid.cpp, BlockCeiling).
constexpr int ceiling_target(int q) { return q + 1 < d3q15::Q ? q + 1 : 0; }
constexpr int ceiling_source(int q) { return q > 0 ? q - 1 : d3q15::Q - 1; }
template <bool Inverse>
constexpr int ceiling_move(int q) { return Inverse ? ceiling_source(q) : ceiling_target(q); }

namespace detail {
// One pass of the AA pattern: array q read and written at x (even) or at x + c_q (odd).
template <class T, bool Odd, bool Inverse>
void aa_pass(T* __restrict f, const Shape& s) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
#pragma omp simd
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        T v[d3q15::Q];
#pragma GCC unroll 16
        for (int q = 0; q < d3q15::Q; ++q) v[q] = f[q * cells + n + (Odd ? s.off(q) : 0)];
#pragma GCC unroll 16
        for (int q = 0; q < d3q15::Q; ++q) {
          const int t = ceiling_move<Inverse>(q);
          f[t * cells + n + (Odd ? s.off(t) : 0)] = v[q];
        }
      }
    }
}
}  // namespace detail

// The AA kernel's own access pattern (rows of the padded grid), no arithmetic: the
// even pass reads and writes every array at the cell, the odd pass reads and
// writes array q at x + c_q (as the AA odd step, which reads slot opp(q) at
// x - c_q and writes slot q at x + c_q); values go to ceiling_target(q). Inverse:
// the two passes undone (odd, then even, each with ceiling_source).
template <class T, bool Inverse = false>
void ceiling_aa_pattern(T* __restrict f, const Shape& s) {
  if constexpr (!Inverse) {
    detail::aa_pass<T, false, false>(f, s);
    detail::aa_pass<T, true, false>(f, s);
  } else {
    detail::aa_pass<T, true, true>(f, s);
    detail::aa_pass<T, false, true>(f, s);
  }
}

// The pull kernel's pattern: shifted reads from src, aligned ordinary stores to dst.
template <class T>
void ceiling_pull_pattern(const T* __restrict src, T* __restrict dst, const Shape& s) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
#pragma omp simd
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
#pragma GCC unroll 16
        for (int q = 0; q < d3q15::Q; ++q) dst[q * cells + n] = src[q * cells + n - s.off(q)];
      }
    }
}

template <class T, bool Inverse = false>
void ceiling_in_place(T* __restrict f, long cells, long n) {
#pragma omp parallel for schedule(static)
  for (long b = 0; b < n; b += 512) {
    const long e = b + 512 < n ? b + 512 : n;
#pragma omp simd
    for (long i = b; i < e; ++i) {
      T v[d3q15::Q];
#pragma GCC unroll 16
      for (int q = 0; q < d3q15::Q; ++q) v[q] = f[q * cells + i];
#pragma GCC unroll 16
      for (int q = 0; q < d3q15::Q; ++q) f[ceiling_move<Inverse>(q) * cells + i] = v[q];
    }
  }
}

template <class T, bool Inverse = false>
void ceiling_in_place_prefetch(T* __restrict f, long cells, long n) {
  constexpr int lanes = 64 / sizeof(T), ahead = 8 * lanes;
#pragma omp parallel for schedule(static)
  for (long b = 0; b < n; b += 512) {
    for (long l = b; l < b + 512 && l < n; l += lanes) {
#pragma GCC unroll 16
      for (int q = 0; q < d3q15::Q; ++q) __builtin_prefetch(f + q * cells + l + ahead, 1, 3);
      const long e = l + lanes < n ? l + lanes : n;
#pragma omp simd
      for (long i = l; i < e; ++i) {
        T v[d3q15::Q];
#pragma GCC unroll 16
        for (int q = 0; q < d3q15::Q; ++q) v[q] = f[q * cells + i];
#pragma GCC unroll 16
        for (int q = 0; q < d3q15::Q; ++q) f[ceiling_move<Inverse>(q) * cells + i] = v[q];
      }
    }
  }
}

template <class T>
void ceiling_copy(const T* __restrict src, T* __restrict dst, long cells, long n) {
#pragma omp parallel for schedule(static)
  for (long b = 0; b < n; b += 512) {
    const long e = b + 512 < n ? b + 512 : n;
#pragma omp simd
    for (long i = b; i < e; ++i) {
#pragma GCC unroll 16
      for (int q = 0; q < d3q15::Q; ++q) dst[q * cells + i] = src[q * cells + i];
    }
  }
}

#if defined(__AVX512F__)
#define LBDEM_HAVE_NT_CEILING 1
// Streaming stores need intrinsics (GCC ignores the OpenMP nontemporal clause);
// used only here, in the benchmark's ceiling. Requires 64-byte aligned arrays
// and n a multiple of 512.
inline void stream_store(double* p, __m512d v) { _mm512_stream_pd(p, v); }
inline void stream_store(float* p, __m512 v) { _mm512_stream_ps(p, v); }
inline __m512d load_vec(const double* p) { return _mm512_load_pd(p); }
inline __m512 load_vec(const float* p) { return _mm512_load_ps(p); }

template <class T>
void ceiling_copy_nt(const T* __restrict src, T* __restrict dst, long cells, long n) {
  constexpr int lanes = 64 / sizeof(T);
#pragma omp parallel for schedule(static)
  for (long b = 0; b < n; b += 512) {
    for (long i = b; i < b + 512; i += lanes) {
#pragma GCC unroll 16
      for (int q = 0; q < d3q15::Q; ++q)
        stream_store(dst + q * cells + i, load_vec(src + q * cells + i));
    }
  }
  _mm_sfence();
}
#endif

}  // namespace lbdem::bench
