#include "stream_collide.hpp"

namespace lbdem {

using d3q15::opposite;
using d3q15::Q;

namespace {
template <class T, bool Forced, bool Swap>
void collide_local(T* __restrict f, const Shape& s, const Bgk<T>& p) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
  const Bgk<T> par = p;
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        T v[Q];
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) v[q] = f[q * cells + n];
        collide_bgk<T, Forced>(v, par);
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) f[(Swap ? opposite(q) : q) * cells + n] = v[q];
      }
    }
}
}  // namespace

template <class T, bool Forced>
void stream_collide_aa_even(T* f, const Shape& s, const Bgk<T>& p) {
  collide_local<T, Forced, true>(f, s, p);
}

template <class T, bool Forced>
void collide_in_place(T* f, const Shape& s, const Bgk<T>& p) {
  collide_local<T, Forced, false>(f, s, p);
}

template <class T, bool Forced>
void stream_collide_aa_odd(T* __restrict f, const Shape& s, const Bgk<T>& p) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
  const Bgk<T> par = p;
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        T v[Q];
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
          v[q] = f[opposite(q) * cells + n - o];
        }
        collide_bgk<T, Forced>(v, par);
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
          f[q * cells + n + o] = v[q];
        }
      }
    }
}

template <class T, bool Forced>
void stream_collide_pull(const T* __restrict src, T* __restrict dst, const Shape& s,
                         const Bgk<T>& p) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy, base = s.base;
  const int nx = s.nxv, ny = s.ny, nz = s.nz;  // whole vectors (shape.hpp)
  const Bgk<T> par = p;
  LBDEM_ROWS_LOOP
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      LBDEM_ROWS_LOOP_INNER
      for (int x = 0; x < nx; ++x) {
        const long n = base + x + sx * y + sxy * z;
        T v[Q];
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) {
          const long o = d3q15::cx[q] + sx * d3q15::cy[q] + sxy * d3q15::cz[q];
          v[q] = src[q * cells + n - o];
        }
        collide_bgk<T, Forced>(v, par);
        LBDEM_UNROLL
        for (int q = 0; q < Q; ++q) dst[q * cells + n] = v[q];
      }
    }
}

#define LBDEM_INSTANTIATE(T, F)                                                        \
  template void stream_collide_aa_even<T, F>(T*, const Shape&, const Bgk<T>&);         \
  template void stream_collide_aa_odd<T, F>(T*, const Shape&, const Bgk<T>&);          \
  template void stream_collide_pull<T, F>(const T*, T*, const Shape&, const Bgk<T>&);  \
  template void collide_in_place<T, F>(T*, const Shape&, const Bgk<T>&);
LBDEM_INSTANTIATE(double, false)
LBDEM_INSTANTIATE(double, true)
LBDEM_INSTANTIATE(float, false)
LBDEM_INSTANTIATE(float, true)
#undef LBDEM_INSTANTIATE

}  // namespace lbdem
