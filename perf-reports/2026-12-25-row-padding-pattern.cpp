// Row padding cost: the in-place pattern (15 arrays, read and write each cell once,
// no arithmetic) over rows stored sx cells apart and swept over w cells each, against
// the contiguous pass over the same cell count. Paper grid 300 x 100 x 100.
#include <omp.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>
#include <algorithm>
#include <sys/mman.h>
template <class T>
T* alloc(size_t n) {
  size_t b = ((n * sizeof(T) + (2 << 20) - 1) / (2 << 20)) * (2 << 20);
  T* p = (T*)aligned_alloc(2 << 20, b);
  madvise(p, b, MADV_HUGEPAGE);
  memset(p, 0, b);
  return p;
}
constexpr int Q = 15;
const int opp[Q] = {0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13};
template <class T>
void rows(T* __restrict f, long cells, int sx, int w, int ny, int nz) {
  const long sxy = long(sx) * (ny + 2), base = sxy + sx;
#pragma omp parallel for collapse(2) schedule(static)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long r = base + long(sx) * y + sxy * z;
#pragma omp simd
      for (int x = 0; x < w; ++x) {
        T v[Q];
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) v[q] = f[q * cells + r + x];
#pragma GCC unroll 16
        for (int q = 0; q < Q; ++q) f[opp[q] * cells + r + x] = v[q];
      }
    }
}
template <class T>
void flat(T* __restrict f, long cells, long n) {
#pragma omp parallel for schedule(static)
  for (long b = 0; b < n; b += 512) {
    const long e = std::min(n, b + 512);
#pragma omp simd
    for (long i = b; i < e; ++i) {
      T v[Q];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) v[q] = f[q * cells + i];
#pragma GCC unroll 16
      for (int q = 0; q < Q; ++q) f[opp[q] * cells + i] = v[q];
    }
  }
}
template <class T>
void run(int lanes, int rounds) {
  const int nx = 300, ny = 100, nz = 100;
  const long n = long(nx) * ny * nz;
  const int nxv = ((nx + lanes - 1) / lanes) * lanes, sxa = ((nxv + 2 + lanes - 1) / lanes) * lanes;  // 39 / 20 lines
  const int sxs[3] = {sxa, ((nx + lanes - 1) / lanes) * lanes, nx};
  const int ws[3] = {sxa, ((nx + lanes - 1) / lanes) * lanes, nx};
  const long cells = long(sxa) * (ny + 2) * (nz + 2) + 64;  // room for any layout (+ pad)
  const long stride = cells + 40;  // a pad, as the kernels' streams have
  T* f = alloc<T>(stride * Q);
  auto t = [&](auto fn) { auto a = std::chrono::steady_clock::now(); fn(); return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count(); };
  std::vector<double> r[3];
  for (int k = 0; k < 3; ++k) rows(f, stride, sxs[k], ws[k], ny, nz);
  flat(f, stride, n);
  for (int i = 0; i < rounds; ++i) {
    const double tf = t([&] { flat(f, stride, n); });
    for (int k = 0; k < 3; ++k) {
      const double tr = t([&] { rows(f, stride, sxs[k], ws[k], ny, nz); });
      r[k].push_back(tf / tr);
    }
  }
  for (int k = 0; k < 3; ++k) {
    std::sort(r[k].begin(), r[k].end());
    std::printf("%s rows of %d cells, %d swept (%.2f lines of %d): rate vs contiguous, median %.3f (quartiles %.3f-%.3f)\n",
                sizeof(T) == 8 ? "double" : "float", sxs[k], ws[k], double(ws[k]) / lanes, lanes, r[k][r[k].size() / 2],
                r[k][r[k].size() / 4], r[k][3 * r[k].size() / 4]);
  }
}
int main(int argc, char** argv) {
  const int rounds = argc > 1 ? atoi(argv[1]) : 20;
  run<double>(8, rounds);
  run<float>(16, rounds);
}
