// Session 34: the in-place ceiling as it was before c90ed0c (q -> opp(q): GCC drops
// the rest population's f[0] = f[0], 14 arrays move) against the same pass with an
// operation on every value (15 arrays move), a longer span, rows.
#include "kernels/shape.hpp"
#include "bench/ceiling.hpp"
#include "ceiling_old.hpp"  // see README.md
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <omp.h>
#include <string>
#include <sys/mman.h>
#include <vector>
using namespace lbdem;
constexpr int Q = 15;
// contiguous span [n0, n0 + len), in blocks of 512
template <int Mul>
__attribute__((noinline)) void span(double* __restrict f, long cells, long n0, long len) {
  const long n1 = n0 + len;
#pragma omp parallel for schedule(static)
  for (long b = n0; b < n1; b += 512) {
    const long e = b + 512 < n1 ? b + 512 : n1;
#pragma omp simd
    for (long x = b; x < e; ++x) {
      double v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + x];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + x] = Mul == 1 ? v[q] * 1.0000001 : Mul == 2 ? v[q] + 0.0 : Mul == 3 ? ((v[q] * 1.0000001) * 0.9999999) * 1.0000001 * 0.9999999 : Mul == 4 ? (v[q] + 1e-300 * v[(q + 1) % Q]) : v[q];
    }
  }
}
template <bool Mul>
__attribute__((noinline)) void rows(double* __restrict f, const Shape& s) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long row = base + sx * y + sxy * z;
#pragma omp simd
      for (int x = 0; x < nx; ++x) {
        double v[Q];
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) v[q] = f[q * cells + row + x];
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) f[d3q15::opposite(q) * cells + row + x] = Mul ? v[q] * 1.0000001 : v[q];
      }
    }
}
int main() {
  Shape s = make_shape(300, 100, 100, 8);
  size_t bytes = ((s.size() * 8 + (1 << 21) - 1) >> 21) << 21;
  double* f = static_cast<double*>(aligned_alloc(1 << 21, bytes));
  madvise(f, bytes, 14);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < s.size(); ++i) f[i] = (1.0 / 9) * (1 + 1e-3 * ((i * 7919) % 13));
  const long n = (s.interior() / 512) * 512;
  const long nspan = s.sxy * (s.nz - 1) + s.sx * s.ny;
  const double ci = s.interior();
  std::vector<std::pair<std::string, std::function<void()>>> V = {
      {"ceiling before c90ed0c", [&] { oldbench::ceiling_in_place(f, s.cells, n); }},
      {"span@0 interior, nomul", [&] { span<0>(f, s.cells, 0, n); }},
      {"span@0 interior, mul", [&] { span<1>(f, s.cells, 0, n); }},
      {"span@0 interior, add 0", [&] { span<2>(f, s.cells, 0, n); }},
      {"span@0 interior, 4 muls chain", [&] { span<3>(f, s.cells, 0, n); }},
      {"span@0 interior, fma neighbour", [&] { span<4>(f, s.cells, 0, n); }},
      {"span@0 1.033x, nomul", [&] { span<0>(f, s.cells, 0, nspan); }},
      {"span@base 1.033x, nomul", [&] { span<0>(f, s.cells, s.base, nspan); }},
      {"rows nomul", [&] { rows<false>(f, s); }},
      {"rows mul", [&] { rows<true>(f, s); }},
  };
  std::vector<std::vector<double>> R(V.size());
  for (int r = 0; r < 15; ++r)
    for (size_t k = 0; k < V.size(); ++k) {
      auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < 3; ++i) V[k].second();
      R[k].push_back(ci * 3 / std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
  for (size_t k = 0; k < V.size(); ++k) {
    std::vector<double> rat;
    for (int r = 0; r < 15; ++r) rat.push_back(R[k][r] / R[0][r]);
    std::sort(rat.begin(), rat.end());
    auto m = R[k]; std::sort(m.begin(), m.end());
    std::printf("%-26s %6.0f MLUPS(interior)  vs ceiling %.3f [%.3f %.3f]\n", V[k].first.c_str(), m[7], rat[7], rat[3], rat[11]);
  }
}
