// Session 34: each ceiling before c90ed0c (14 arrays) against the present one (15),
// alternated in one process on the paper grid, double and float.
#include "kernels/shape.hpp"
#include "bench/ceiling.hpp"
#include "ceiling_old.hpp"  // see README.md
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <sys/mman.h>
#include <vector>
using namespace lbdem;
template <class T> int run() {
  Shape s = make_shape(300, 100, 100, 64 / sizeof(T));
  size_t bytes = ((s.size() * sizeof(T) + (1 << 21) - 1) >> 21) << 21;
  T* f = static_cast<T*>(aligned_alloc(1 << 21, bytes));
  madvise(f, bytes, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < s.size(); ++i) f[i] = T(1.0 / 9);
  const long n = (s.interior() / 512) * 512;
  const double ci = s.interior();
  std::vector<std::pair<std::string, std::function<double()>>> V = {
      {"old in place (14 arrays)", [&] { oldbench::ceiling_in_place(f, s.cells, n); return double(n); }},
      {"new in place (15 arrays)", [&] { bench::ceiling_in_place(f, s.cells, n); return double(n); }},
      {"old aa pattern", [&] { oldbench::ceiling_aa_pattern(f, s); return 2 * ci; }},
      {"new aa pattern", [&] { bench::ceiling_aa_pattern(f, s); return 2 * ci; }},
      {"old in place + prefetch", [&] { oldbench::ceiling_in_place_prefetch(f, s.cells, n); return double(n); }},
      {"new in place + prefetch", [&] { bench::ceiling_in_place_prefetch(f, s.cells, n); return double(n); }},
  };
  const int R = 15;
  std::vector<std::vector<double>> M(V.size());
  for (int r = 0; r < R; ++r)
    for (size_t k = 0; k < V.size(); ++k) {
      auto t0 = std::chrono::steady_clock::now();
      double c = 0;
      for (int i = 0; i < 3; ++i) c += V[k].second();
      M[k].push_back(c / std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
  for (size_t k = 0; k < V.size(); k += 2) {
    std::vector<double> rat, a = M[k], b = M[k + 1];
    for (int r = 0; r < R; ++r) rat.push_back(M[k + 1][r] / M[k][r]);
    std::sort(rat.begin(), rat.end()); std::sort(a.begin(), a.end()); std::sort(b.begin(), b.end());
    std::printf("%-6s %-26s %6.0f MLUPS | %-26s %6.0f MLUPS | new/old median %.3f [%.3f %.3f]\n", sizeof(T) == 8 ? "double" : "float",
                V[k].first.c_str(), a[R / 2], V[k + 1].first.c_str(), b[R / 2], rat[R / 2], rat[R / 4], rat[3 * R / 4]);
  }
  return 0;
}
int main() { run<double>(); run<float>(); }
