// Session 34: the AA odd step's access pattern split into its parts, over one contiguous
// range (paper-grid strides 304 and 304 x 102), plain shifted loops, against a 15-array
// in-place copy: even; odd (x shift + row offsets), with and without prefetch; x shift
// only; row offsets only; the odd pattern without the collision. Args: cells, pad.
#include "kernels/collide_bgk.hpp"
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <omp.h>
#include <sys/mman.h>
using namespace lbdem;
constexpr int Q = 15;
long SX = 304, SXY = 304 * 102;
template <int MODE, bool PF>  // 0 kernel even, 1 copy even, 2 kernel odd (x shift + row offsets), 3 odd x only, 4 odd rows only, 5 copy odd
__attribute__((noinline)) void sweep(double* __restrict f, long cells, long n0, long n, const Bgk<double>& par) {
  const long sx = SX, sxy = SXY;
#pragma omp parallel for schedule(static)
  for (long xb = n0; xb < n; xb += 8) {
    if (PF) {
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) __builtin_prefetch(&f[q * cells + xb + 64 + (MODE >= 2 ? d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q] : 0)], 1, 3);
    }
#pragma omp simd simdlen(8)
    for (long x = xb; x < xb + 8; ++x) {
      double v[Q];
      auto off = [&](int q) -> long {
        if (MODE == 0 || MODE == 1) return 0;
        if (MODE == 3) return d3q15::cx[q];
        if (MODE == 4) return sx * d3q15::cy[q] + sxy * d3q15::cz[q];
        return d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
      };
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = MODE <= 1 ? f[q * cells + x] : f[d3q15::opposite(q) * cells + x - off(q)];
      if (MODE != 1 && MODE != 5) collide_bgk<double, false, true>(v, par);
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) {
        double r = (MODE == 1 || MODE == 5) ? v[q] * 1.0000001 : v[q];
        if (MODE <= 1) f[d3q15::opposite(q) * cells + x] = r;
        else f[q * cells + x + off(q)] = r;
      }
    }
  }
}
int main(int argc, char** argv) {
  const long n = atol(argv[1]);
  const long pad = atol(argv[2]);
  const long lead = 2 * SXY;
  const long cells = n + 2 * lead + pad;
  double* f = static_cast<double*>(aligned_alloc(1 << 21, ((15 * cells * 8 + (1 << 21) - 1) >> 21) << 21));
  madvise(f, 15 * cells * 8, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < 15 * cells; ++i) f[i] = (1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13));
  Bgk<double> p{1.0, 0, 0, 0};
  const long reps = 10;
  for (int r = 0; r < 3; ++r) {
    auto T = [&](auto fn) { auto t0 = std::chrono::steady_clock::now(); for (long i = 0; i < reps; ++i) fn();
      return n * reps / std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count(); };
    double c = T([&] { sweep<1, false>(f, cells, lead, lead + n, p); });
    double a = T([&] { sweep<0, false>(f, cells, lead, lead + n, p); });
    double o = T([&] { sweep<2, false>(f, cells, lead, lead + n, p); });
    double op = T([&] { sweep<2, true>(f, cells, lead, lead + n, p); });
    double ox = T([&] { sweep<3, false>(f, cells, lead, lead + n, p); });
    double oy = T([&] { sweep<4, false>(f, cells, lead, lead + n, p); });
    double oc = T([&] { sweep<5, false>(f, cells, lead, lead + n, p); });
    std::printf("MLUPS copy %.0f | even %.3f | odd %.3f odd+pf %.3f odd-x-only %.3f odd-rows-only %.3f odd-copy %.3f\n", c, a / c, o / c, op / c, ox / c, oy / c, oc / c);
  }
}
