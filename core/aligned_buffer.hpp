// Owning, 2 MiB-aligned array with transparent huge pages requested and an
// optional device mirror (OpenMP offload builds). Move-only.
#pragma once

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

#include "kernels/exec.hpp"

namespace lbdem {

template <class T>
class AlignedBuffer {
 public:
  AlignedBuffer() = default;
  explicit AlignedBuffer(std::size_t n) : n_(n) {
    constexpr std::size_t huge = std::size_t(2) << 20;
    std::size_t bytes = ((n * sizeof(T) + huge - 1) / huge) * huge;
    if (bytes == 0) bytes = huge;
    p_ = static_cast<T*>(std::aligned_alloc(huge, bytes));
    if (!p_) throw std::bad_alloc();
    madvise(p_, bytes, MADV_HUGEPAGE);
    std::memset(static_cast<void*>(p_), 0, bytes);  // first touch (and defined ghosts)
    exec::device_alloc(p_, n_);
    exec::to_device(p_, n_);
  }
  ~AlignedBuffer() { release(); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  AlignedBuffer(AlignedBuffer&& o) noexcept { swap(o); }
  AlignedBuffer& operator=(AlignedBuffer&& o) noexcept {
    if (this != &o) { release(); swap(o); }
    return *this;
  }
  void swap(AlignedBuffer& o) noexcept { std::swap(p_, o.p_); std::swap(n_, o.n_); }

  T* data() { return p_; }
  const T* data() const { return p_; }
  std::size_t size() const { return n_; }
  T& operator[](std::size_t i) { return p_[i]; }
  const T& operator[](std::size_t i) const { return p_[i]; }
  void to_host() { exec::to_host(p_, n_); }
  void to_device() { exec::to_device(p_, n_); }

 private:
  void release() {
    if (p_) { exec::device_free(p_, n_); std::free(p_); }
    p_ = nullptr; n_ = 0;
  }
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace lbdem
