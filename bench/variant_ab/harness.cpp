// In-process A/B of kernel variants (bench/variant_ab/README.md): each variant a shared
// object built by mkvar.sh, alternated sweep by sweep, each sweep followed by one
// in-place ceiling pass on its own array.
#include <omp.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>
#include "kernels/shape.hpp"
#include "bench/ceiling.hpp"
#include "core/aligned_buffer.hpp"
#include "bench/variant_ab/variants.hpp"
using namespace lbdem;
using clk = std::chrono::steady_clock;
template <class T> int run(int argc, char** argv, int iters, int mode) {
  const Shape s = make_shape(300, 100, 100, 64 / sizeof(T), getenv("PAD") ? atol(getenv("PAD")) : -1);
  if (getenv("PAD")) printf("pad %s cells %ld\n", getenv("PAD"), s.cells);
  const bool dbl = sizeof(T) == 8;
  using Fn = variant_ab::Variants<T>::Fn;
  variant_ab::Variants<T> vs;
  if (!variant_ab::load_variants(argv + 4, argc - 4, vs)) return 1;
  const std::vector<Fn>& ev = vs.even;
  const std::vector<Fn>& od = vs.odd;
  const std::vector<std::string> names(argv + 4, argv + argc);
  const int nv = int(ev.size());
  AlignedBuffer<T> f(s.size()), c(s.size());
  // small shifted populations (f - w_q), the same for every variant; tau = 1 below
  for (long i = 0; i < s.size(); ++i) { f[i] = T(1e-3 * ((i * 7) % 13)); c[i] = T(1e-3); }
  std::vector<double> tk(nv, 0), tc(nv, 0);
  const long n = (s.interior() / 512) * 512;
  for (int it = 0; it < iters; ++it)
    for (int v = 0; v < nv; ++v) {
      auto t0 = clk::now();
      Fn a = mode == 3 ? od[v] : ev[v], b = mode == 2 ? ev[v] : od[v];  // the sweep pair of the mode
      a(f.data(), &s, 1.0);
      b(f.data(), &s, 1.0);
      auto t1 = clk::now();
      bench::ceiling_in_place(c.data(), s.cells, n);
      auto t2 = clk::now();
      if (it > 0) { tk[v] += std::chrono::duration<double>(t1 - t0).count(); tc[v] += std::chrono::duration<double>(t2 - t1).count(); }
    }
  for (int v = 0; v < nv; ++v) {
    const double mk = 2.0 * s.interior() * (iters - 1) / tk[v] / 1e6, mc = double(n) * (iters - 1) / tc[v] / 1e6;
    printf("%s %s mode %d kernel %.1f ceil %.1f roofline %.3f vs_first %.3f\n", dbl ? "double" : "float", names[v].c_str(), mode, mk, mc, mk / mc, tk[0] / tk[v]);
  }
  return 0;
}
int main(int argc, char** argv) {
  const int iters = argc > 2 ? atoi(argv[2]) : 0, mode = argc > 3 ? atoi(argv[3]) : -1;
  const std::string prec = argc > 1 ? argv[1] : "";
  if (argc < 5 || (prec != "double" && prec != "float") || iters < 2 || (mode != 0 && mode != 2 && mode != 3)) {
    fprintf(stderr, "usage: %s double|float ITERATIONS(>=2) MODE(0: even+odd, 2: even twice, 3: odd twice) VARIANT.so...\n", argv[0]);
    return 2;
  }
  const bool dbl = prec == "double";
  return dbl ? run<double>(argc, argv, iters, mode) : run<float>(argc, argv, iters, mode);
}
