// Session 34: the release even and odd steps against plain loops with the same memory
// footprint (the same padded grid, rows of nxv cells): per row one simd loop (rows),
// per row line by line (lines, + the x = nx ghost stores: lines+ghost), per plane one
// loop (planes); against the 15-array in-place ceiling, on one array, 6 sweep pairs a
// variant, the first 2 dropped, 4 rounds. Unit collision (tau = 1), wrong physics at
// the ghosts (timing only).
// float: real even step vs per-row simple kernel vs contiguous, against the 15-array in-place ceiling, blocks on one array
#include "kernels/stream_collide.hpp"
#include "bench/ceiling.hpp"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <sys/mman.h>
#include <vector>
using namespace lbdem;
using clk = std::chrono::steady_clock;
constexpr int Q = 15;
template <class T>
__attribute__((noinline)) void rows_even(T* __restrict f, const Shape& s, const Bgk<T>& par) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long row = base + sx * y + sxy * z;
#pragma omp simd simdlen(64 / sizeof(T))
      for (int x = 0; x < nx; ++x) {
        T v[Q];
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) v[q] = f[q * cells + row + x];
        collide_bgk<T, false, true>(v, par);
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + row + x] = v[q];
      }
    }
}
template <class T>
__attribute__((noinline)) void planes_even(T* __restrict f, const Shape& s, const Bgk<T>& par) {
  const long cells = s.cells, sxy = s.sxy, base = s.base, len = s.sx * s.ny;
#pragma omp parallel for schedule(static)
  for (int z = 0; z < s.nz; ++z) {
    const long row = base + sxy * z;
#pragma omp simd simdlen(64 / sizeof(T))
    for (long x = 0; x < len; ++x) {
      T v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + row + x];
      collide_bgk<T, false, true>(v, par);
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + row + x] = v[q];
    }
  }
}
template <class T, bool Ghosts>
__attribute__((noinline)) void lines_even(T* __restrict f, const Shape& s, const Bgk<T>& par) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;
  constexpr int NL = 64 / sizeof(T);
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long row = base + sx * y + sxy * z;
      T first[Q] = {};
      for (int xb = 0; xb < nx; xb += NL) {
#pragma omp simd simdlen(NL)
        for (int x = xb; x < xb + NL; ++x) {
          T v[Q];
#pragma GCC unroll 16
          for (int q = 0; q < Q; ++q) v[q] = f[q * cells + row + x];
          collide_bgk<T, false, true>(v, par);
#pragma GCC unroll 16
          for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + row + x] = v[q];
        }
        if (Ghosts && xb == 0) {
#pragma GCC unroll 16
          for (int q = 0; q < Q; ++q) if (d3q15::cx[q] > 0) first[q] = f[q * cells + row];
        }
      }
      if (Ghosts) {
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) if (d3q15::cx[q] > 0) f[q * cells + row + s.nx] = first[q];
      }
    }
}
template <class T> void run() {
  Shape s = make_shape(300, 100, 100, 64 / sizeof(T));
  size_t bytes = ((s.size() * sizeof(T) + (1 << 21) - 1) >> 21) << 21;
  T* f = static_cast<T*>(aligned_alloc(1 << 21, bytes));
  madvise(f, bytes, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < s.size(); ++i) f[i] = T((1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13)));
  Bgk<T> p{T(1), 0, 0, 0};
  const long n = (s.interior() / 512) * 512;
  const double ci = s.interior();
  std::vector<std::pair<std::string, std::function<void()>>> V = {
      {"ceiling", [&] { bench::ceiling_in_place<T, false>(f, s.cells, n); bench::ceiling_in_place<T, true>(f, s.cells, n); }},
      {"real even x2", [&] { stream_collide_aa_even<T, false>(f, s, p); stream_collide_aa_even<T, false>(f, s, p); }},
      {"rows even x2", [&] { rows_even<T>(f, s, p); rows_even<T>(f, s, p); }},
      {"lines even x2", [&] { lines_even<T, false>(f, s, p); lines_even<T, false>(f, s, p); }},
      {"lines+ghost x2", [&] { lines_even<T, true>(f, s, p); lines_even<T, true>(f, s, p); }},
      {"planes even x2", [&] { planes_even<T>(f, s, p); planes_even<T>(f, s, p); }},
      {"real odd x2", [&] { stream_collide_aa_odd<T, false>(f, s, p); stream_collide_aa_odd<T, false>(f, s, p); }},
  };
  std::vector<std::vector<double>> R(V.size());
  for (int r = 0; r < 4; ++r)
    for (size_t k = 0; k < V.size(); ++k)
      for (int i = 0; i < 8; ++i) {
        auto t0 = clk::now(); V[k].second();
        double us = std::chrono::duration<double, std::micro>(clk::now() - t0).count();
        if (i >= 2) R[k].push_back(2 * ci / us);
      }
  for (auto& v : R) std::sort(v.begin(), v.end());
  double c = R[0][R[0].size() / 2];
  for (size_t k = 0; k < V.size(); ++k) std::printf("%s %-16s %7.0f MLUPS  %.3f of ceiling\n", sizeof(T) == 8 ? "double" : "float ", V[k].first.c_str(), R[k][R[k].size() / 2], R[k][R[k].size() / 2] / c);
}
int main() { run<float>(); run<double>(); }
