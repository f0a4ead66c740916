// Diagnostic (not built by the project): the AA odd row kernel (odd_row_lines,
// tau = 1, no forcing, double) on a 296 x 4 x 4 grid in L2, one thread, with the
// Shape at run time, as compile-time constants, and with only the stream stride
// or only the row/plane strides constant (needs odd-row-template-params.patch).
// Build from the repository root, after the release build and with the patch applied:
//   g++ -std=c++20 -I. perf-reports/2026-12-24-fixed-shape/shape_defines.cpp -o /tmp/shape
//   g++ -std=c++20 -I. -O3 -DNDEBUG -fopenmp -march=native -mprefer-vector-width=512 \
//     -foffload=disable $(/tmp/shape) perf-reports/2026-12-24-fixed-shape/odd_fixed_shape.cpp \
//     build/release/kernels/liblbdem_kernels.a -o /tmp/odd_fixed_shape && /tmp/odd_fixed_shape
#include "kernels/stream_collide.cpp"
#include <chrono>
#include <cstdio>
#include <vector>
using namespace lbdem;
template <class T, const Shape& S>
__attribute__((noinline)) void sweep_const(T* f, const Bgk<Lanes<T>>& pv) {
  for (int z = 0; z < S.nz; ++z)
    for (int y = 0; y < S.ny; ++y) odd_row_lines<T, false, false, true>(f, S, pv, nullptr, false, y, z, false);
}
template <class T, long C, long X, long XY>
__attribute__((noinline)) void sweep_part(T* f, const Shape& s, const Bgk<Lanes<T>>& pv) {
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y) odd_row_lines<T, false, false, true, C, X, XY>(f, s, pv, nullptr, false, y, z, false);
}
template <class T>
__attribute__((noinline)) void sweep_rt(T* f, const Shape& s, const Bgk<Lanes<T>>& pv) {
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y) odd_row_lines<T, false, false, true>(f, s, pv, nullptr, false, y, z, false);
}
constexpr Shape kS{NXV_NX, NXV_NY, NXV_NZ, NXV_NXV, NXV_SX, NXV_SXY, NXV_BASE, NXV_CELLS};
int main() {
  using T = double;
  const Shape s = kS;
  T* fp = static_cast<T*>(std::aligned_alloc(64, (s.size() + 64) * sizeof(T))); for (long i = 0; i < s.size() + 64; ++i) fp[i] = T(1e-3); struct { T* d; T* data() { return d; } } f{fp};
  using L = Lanes<T>;
  const Bgk<L> pv{L(1.0), L(0.0), L(0.0), L(0.0)};
  const long lines = long(s.nxv / 8) * s.ny * s.nz;
  for (int rep = 0; rep < 6; ++rep) {
    double tr = 0, tc = 0, t1 = 0, t2 = 0;
    for (int it = 0; it < 400; ++it) {
      auto a = std::chrono::steady_clock::now();
      sweep_rt<T>(f.data(), s, pv);
      auto b = std::chrono::steady_clock::now();
      sweep_const<T, kS>(f.data(), pv);
      auto c = std::chrono::steady_clock::now();
      sweep_part<T, NXV_CELLS, 0, 0>(f.data(), s, pv);
      auto d = std::chrono::steady_clock::now();
      sweep_part<T, 0, NXV_SX, NXV_SXY>(f.data(), s, pv);
      auto e = std::chrono::steady_clock::now();
      t1 += std::chrono::duration<double>(d - c).count();
      t2 += std::chrono::duration<double>(e - d).count();
      tr += std::chrono::duration<double>(b - a).count();
      tc += std::chrono::duration<double>(c - b).count();
    }
    std::printf("runtime %.2f, all const %.2f, cells const %.2f, sx/sxy const %.2f ns/line\n", tr / 400 / lines * 1e9, tc / 400 / lines * 1e9, t1 / 400 / lines * 1e9, t2 / 400 / lines * 1e9);
  }
}
