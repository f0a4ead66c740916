// Sweep times by position in a block: B ceiling passes, then B kernel (even+odd) passes, repeated.
#include <dlfcn.h>
#include <omp.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>
#include "kernels/shape.hpp"
#include "bench/ceiling.hpp"
#include "core/aligned_buffer.hpp"
using namespace lbdem;
using clk = std::chrono::steady_clock;
int main(int argc, char** argv) {
  using T = double;
  const int B = atoi(argv[2]), rounds = atoi(argv[3]);
  const Shape s = make_shape(300, 100, 100, 64 / sizeof(T), -1);
  using Fn = void (*)(T*, const Shape*, double);
  void* h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
  Fn ev = (Fn)dlsym(h, "v_even_d"), od = (Fn)dlsym(h, "v_odd_d");
  AlignedBuffer<T> f(s.size()), c(s.size());
  for (long i = 0; i < s.size(); ++i) { f[i] = T(1e-3 * ((i * 7) % 13)); c[i] = T(1e-3); }
  const long n = (s.interior() / 512) * 512;
  std::vector<double> tc(B, 0), tk(B, 0);
  for (int r = 0; r < rounds; ++r) {
    for (int b = 0; b < B; ++b) {
      auto t0 = clk::now();
      bench::ceiling_in_place(c.data(), s.cells, n);
      bench::ceiling_in_place(c.data(), s.cells, n);
      if (r) tc[b] += std::chrono::duration<double>(clk::now() - t0).count();
    }
    for (int b = 0; b < B; ++b) {
      auto t0 = clk::now();
      ev(f.data(), &s, 1.0); od(f.data(), &s, 1.0);
      if (r) tk[b] += std::chrono::duration<double>(clk::now() - t0).count();
    }
  }
  for (int b = 0; b < B; ++b)
    printf("pos %d ceiling %.1f kernel %.1f MLUPS\n", b, 2.0 * n * (rounds - 1) / tc[b] / 1e6, 2.0 * s.interior() * (rounds - 1) / tk[b] / 1e6);
}
