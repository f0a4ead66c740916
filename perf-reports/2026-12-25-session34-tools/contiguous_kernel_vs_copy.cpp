// Session 34: the unit AA even collision over one contiguous range of cells (no rows,
// no ghosts, no software prefetch) against a 15-array in-place copy (each value times
// 1.0000001, so that no store is dropped). Args: cells per array, pad.
#include "kernels/collide_bgk.hpp"
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <omp.h>
#include <sys/mman.h>
using namespace lbdem;
constexpr int Q = 15;
template <int MODE>  // 0 kernel, 1 copy
__attribute__((noinline)) void sweep(double* __restrict f, long cells, long n, const Bgk<double>& par) {
#pragma omp parallel for schedule(static)
  for (long xb = 0; xb < n; xb += 8) {
#pragma omp simd simdlen(8)
    for (long x = xb; x < xb + 8; ++x) {
      double v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + x];
      if (MODE == 0) collide_bgk<double, false, true>(v, par);
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + x] = MODE == 0 ? v[q] : v[q] * 1.0000001;
    }
  }
}
int main(int argc, char** argv) {
  const long n = atol(argv[1]);
  const long pad = atol(argv[2]);
  const long cells = n + 64 + pad;
  double* f = static_cast<double*>(aligned_alloc(1 << 21, ((15 * cells * 8 + (1 << 21) - 1) >> 21) << 21));
  madvise(f, 15 * cells * 8, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < 15 * cells; ++i) f[i] = (1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13));
  Bgk<double> p{1.0, 0, 0, 0};
  const long reps = 20;
  for (int r = 0; r < 4; ++r) {
    auto T = [&](auto fn) { auto t0 = std::chrono::steady_clock::now(); for (long i = 0; i < reps; ++i) fn();
      return n * reps / std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count(); };
    double a = T([&] { sweep<0>(f, cells, n, p); });
    double c = T([&] { sweep<1>(f, cells, n, p); });
    std::printf("MLUPS: kernel %.0f copy %.0f ratio %.3f\n", a, c, a / c);
  }
}
