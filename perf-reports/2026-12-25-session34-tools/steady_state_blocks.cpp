// Session 34: kernel_aa (even + odd sweep, the release kernels) against the 15-array
// in-place ceiling on the same array, in blocks of B sweep pairs, the first 2 of each
// block dropped (the protocol lbdem-bench uses since 9a8935b). Args: rounds, B.
// steady state: blocks of B sweep pairs of kernel_aa, then B sweep pairs of the 15-array in-place ceiling, same array;
// per-sweep-pair times, the first 2 of each block dropped
#include "kernels/stream_collide.hpp"
#include "bench/ceiling.hpp"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sys/mman.h>
#include <vector>
using namespace lbdem;
using clk = std::chrono::steady_clock;
template <class T> void run(int rounds, int B) {
  Shape s = make_shape(300, 100, 100, 64 / sizeof(T));
  size_t bytes = ((s.size() * sizeof(T) + (1 << 21) - 1) >> 21) << 21;
  T* f = static_cast<T*>(aligned_alloc(1 << 21, bytes));
  madvise(f, bytes, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < s.size(); ++i) f[i] = T((1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13)));
  Bgk<T> p{T(1), 0, 0, 0};
  const long n = (s.interior() / 512) * 512;
  const double ci = s.interior();
  for (int r = 0; r < rounds; ++r) {
    std::vector<double> k, c;
    for (int i = 0; i < B; ++i) {
      auto t0 = clk::now();
      stream_collide_aa_even<T, false>(f, s, p); stream_collide_aa_odd<T, false>(f, s, p);
      double us = std::chrono::duration<double, std::micro>(clk::now() - t0).count();
      if (i >= 2) k.push_back(2 * ci / us);
    }
    for (int i = 0; i < B; ++i) {
      auto t0 = clk::now();
      bench::ceiling_in_place(f, s.cells, n); bench::ceiling_in_place(f, s.cells, n);
      double us = std::chrono::duration<double, std::micro>(clk::now() - t0).count();
      if (i >= 2) c.push_back(2.0 * n / us);
    }
    std::sort(k.begin(), k.end()); std::sort(c.begin(), c.end());
    std::printf("%s round %d: kernel_aa %.0f [%.0f..%.0f] ceiling %.0f [%.0f..%.0f] ratio of medians %.3f\n", sizeof(T) == 8 ? "double" : "float", r,
                k[k.size() / 2], k.front(), k.back(), c[c.size() / 2], c.front(), c.back(), k[k.size() / 2] / c[c.size() / 2]);
  }
}
int main(int argc, char** argv) { int R = atoi(argv[1]), B = atoi(argv[2]); run<double>(R, B); run<float>(R, B); }
