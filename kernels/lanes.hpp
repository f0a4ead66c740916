// Host-only 64-byte vector of T (8 doubles or 16 floats, one cache line) with
// the arithmetic the collision uses, so that collide_bgk<Lanes<T>> runs one
// vector of cells. Used where the kernel must place lanes itself: the AA odd
// step loads and stores aligned lines and shifts by one cell in registers,
// instead of the split-line accesses that a shifted stream gives (GCC vector
// extensions; the device build keeps the plain loops).
#pragma once

#include <cstddef>
#include <utility>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace lbdem {

template <class T>
struct Lanes {
  static constexpr int N = 64 / sizeof(T);
  typedef T Vec __attribute__((vector_size(64)));
  Vec v;
  Lanes() = default;
  Lanes(Vec a) : v(a) {}
  Lanes(double a) { for (int i = 0; i < N; ++i) v[i] = T(a); }
  Lanes(int a) : Lanes(double(a)) {}
  Lanes& operator+=(Lanes b) { v += b.v; return *this; }
  Lanes& operator-=(Lanes b) { v -= b.v; return *this; }
  friend Lanes operator+(Lanes a, Lanes b) { return Lanes(a.v + b.v); }
  friend Lanes operator-(Lanes a, Lanes b) { return Lanes(a.v - b.v); }
  friend Lanes operator*(Lanes a, Lanes b) { return Lanes(a.v * b.v); }
  friend Lanes operator/(Lanes a, Lanes b) { return Lanes(a.v / b.v); }

  static Vec load(const T* p) {  // p: 64-byte aligned
    Vec r;
    __builtin_memcpy(&r, __builtin_assume_aligned(p, 64), 64);
    return r;
  }
  static void store(T* p, Vec a) { __builtin_memcpy(__builtin_assume_aligned(p, 64), &a, 64); }
  // Lanes 0..N-2 of a at p; p[N-1] is not touched (not read, not written), so
  // another thread may write it meanwhile.
  static void store_but_last(T* p, Vec a) {
#if defined(__AVX512F__)
    if constexpr (sizeof(T) == 8)
      _mm512_mask_store_pd(p, __mmask8(0x7F), reinterpret_cast<__m512d>(a));
    else
      _mm512_mask_store_ps(p, __mmask16(0x7FFF), reinterpret_cast<__m512>(a));
#else
    for (int i = 0; i < N - 1; ++i) p[i] = a[i];
#endif
  }

  // Lanes k.. k+N-1 of the 2N lanes (a, b).
  template <int k>
  static Vec window(Vec a, Vec b) { return window_impl<k>(a, b, std::make_index_sequence<N>{}); }

 private:
  template <int k, std::size_t... I>
  static Vec window_impl(Vec a, Vec b, std::index_sequence<I...>) {
    return __builtin_shufflevector(a, b, (int(I) + k)...);
  }
};

}  // namespace lbdem
