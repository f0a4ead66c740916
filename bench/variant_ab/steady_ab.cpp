// Steady-state in-process A/B of kernel variants (bench/variant_ab/README.md). Each
// variant is a shared object built by mkvar.sh. A round runs, for each variant in
// turn, a block of B sweep pairs on ONE population array, then B sweep pairs of the
// 15-array in-place ceiling (forward pass and its inverse) on the same array; the
// first 2 pairs of every block are not counted, so kernels and ceiling are timed in
// their steady state, as lbdem-bench does since session 34. Medians over all rounds.
// usage: steady_ab double|float MODE ROUNDS B A.so B.so ...
//   MODE 0: even then odd step (kernel_aa); 2: two even steps; 3: two odd steps.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>
#include "bench/ceiling.hpp"
#include "bench/variant_ab/variants.hpp"
#include "core/aligned_buffer.hpp"
#include "kernels/shape.hpp"
using namespace lbdem;
using clk = std::chrono::steady_clock;
template <class T>
int run(int mode, int rounds, int B, int nv, char** so) {
  const bool dbl = sizeof(T) == 8;
  using Fn = variant_ab::Variants<T>::Fn;
  variant_ab::Variants<T> vs;
  if (!variant_ab::load_variants(so, nv, vs)) return 1;
  const std::vector<Fn>& ev = vs.even;
  const std::vector<Fn>& od = vs.odd;
  const Shape s = make_shape(300, 100, 100, 64 / sizeof(T));
  AlignedBuffer<T> f(s.size());
  for (long i = 0; i < s.size(); ++i) f[i] = T(1e-3 * ((i * 7) % 13));  // shifted populations, tau = 1
  const long n = (s.interior() / 512) * 512;
  std::vector<std::vector<double>> rate(nv + 1);  // MLUPS per counted sweep pair; [nv]: ceiling
  for (int r = 0; r < rounds; ++r)
    for (int v = 0; v < nv; ++v)
      for (int part = 0; part < 2; ++part)  // the variant's block, then the ceiling's
        for (int i = 0; i < B; ++i) {
          auto t0 = clk::now();
          if (part == 1) {
            bench::ceiling_in_place<T, false>(f.data(), s.cells, n);
            bench::ceiling_in_place<T, true>(f.data(), s.cells, n);
          } else {
            Fn a = mode == 3 ? od[v] : ev[v], b = mode == 2 ? ev[v] : od[v];
            a(f.data(), &s, 1.0);
            b(f.data(), &s, 1.0);
          }
          const double us = std::chrono::duration<double, std::micro>(clk::now() - t0).count();
          if (i >= 2) rate[part ? nv : v].push_back(2.0 * (part ? double(n) : double(s.interior())) / us);
        }
  auto median = [](std::vector<double> x) { std::sort(x.begin(), x.end()); return x[x.size() / 2]; };
  const double c = median(rate[nv]);
  std::printf("%s mode %d: ceiling %.0f MLUPS (15-array in-place, steady state)\n", dbl ? "double" : "float", mode, c);
  for (int v = 0; v < nv; ++v)
    std::printf("  %-28s %7.0f MLUPS  %.3f of the ceiling\n", so[v], median(rate[v]), median(rate[v]) / c);
  return 0;
}
int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s double|float MODE(0|2|3) ROUNDS B(>2) A.so [B.so ...]\n", argv[0]);
    return 2;
  }
  const int mode = std::atoi(argv[2]), rounds = std::atoi(argv[3]), B = std::atoi(argv[4]);
  if ((mode != 0 && mode != 2 && mode != 3) || rounds < 1 || B < 3) {
    std::fprintf(stderr, "MODE must be 0, 2 or 3, ROUNDS >= 1, B >= 3\n");
    return 2;
  }
  return std::strcmp(argv[1], "double") == 0 ? run<double>(mode, rounds, B, argc - 5, argv + 5)
                                             : run<float>(mode, rounds, B, argc - 5, argv + 5);
}
