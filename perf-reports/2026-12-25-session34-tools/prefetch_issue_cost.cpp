// Session 34: what the 15 prefetch instructions per line cost the unit even collision
// in L1, L2 and memory (one thread): no prefetch, prefetchw 8 lines ahead, prefetcht0.
// Args: cells per array, pad.
#include "kernels/collide_bgk.hpp"
#include <chrono>
#include <cstdio>
#include <cstdlib>
using namespace lbdem;
constexpr int Q = 15;
template <bool PF, int PD, int RW = 1>
__attribute__((noinline)) void sweep(double* __restrict f, long cells, long n, const Bgk<double>& par) {
  for (long xb = 0; xb < n; xb += 8) {
    if (PF) {
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) __builtin_prefetch(&f[q * cells + xb + PD * 8], RW, 3);
    }
#pragma omp simd simdlen(8)
    for (long x = xb; x < xb + 8; ++x) {
      double v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + x];
      collide_bgk<double, false, true>(v, par);
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + x] = v[q];
    }
  }
}
template <bool PF>
__attribute__((noinline)) void copy(double* __restrict f, long cells, long n) {
  for (long xb = 0; xb < n; xb += 8) {
    if (PF) {
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) __builtin_prefetch(&f[q * cells + xb + 64], 1, 3);
    }
#pragma omp simd simdlen(8)
    for (long x = xb; x < xb + 8; ++x) {
      double v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + x];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + x] = v[q] * 1.0000001;
    }
  }
}
int main(int argc, char** argv) {
  const long n = atol(argv[1]);        // cells per array swept
  const long pad = atol(argv[2]);      // extra elements per array
  const long cells = n + 64 + pad;
  double* f = static_cast<double*>(aligned_alloc(4096, ((15 * cells * 8 + 4095) / 4096) * 4096));
  for (long i = 0; i < 15 * cells; ++i) f[i] = (1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13));
  Bgk<double> p{1.0, 0, 0, 0};
  const long reps = 400000000 / n;
  std::printf("n %ld (%.0f KB)\n", n, 15 * cells * 8 / 1024.0);
  for (int r = 0; r < 2; ++r) {
    auto T = [&](auto fn) { auto t0 = std::chrono::steady_clock::now(); for (long i = 0; i < reps; ++i) fn();
      return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / reps / (n / 8) * 3.69; };
    double a = T([&] { sweep<false, 8>(f, cells, n, p); });
    double b = T([&] { sweep<true, 8>(f, cells, n, p); });
    double b2 = T([&] { sweep<true, 8, 0>(f, cells, n, p); });
    double c = T([&] { copy<false>(f, cells, n); });
    double d = T([&] { copy<true>(f, cells, n); });
    std::printf("cycles/line: kernel %.1f, kernel+pf8 %.1f, kernel+prefetcht0 %.1f, copy %.1f, copy+pf %.1f\n", a, b, b2, c, d);
  }
}
