// Kernel-side copy of a host std::vector. Host builds: the vector itself (upload
// and kernel_ptr return its data, download does nothing), so host code keeps one
// path with no copies. Offload builds: a device buffer (exec::device_malloc) of the
// vector's size, filled by upload and read back by download, so that the data the
// kernels use stays on the device between steps and only what changed moves.
#pragma once

#include <cstddef>
#include <vector>

#include "kernels/exec.hpp"

namespace lbdem {

template <class T>
class DeviceArray {
 public:
  DeviceArray() = default;
  ~DeviceArray() { release(); }
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;

  // Copies h[0, n) to the kernel side; returns the address kernels read (in host
  // builds h itself: kernels must only read through it).
  T* upload(const T* h, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
    T* d = reserve(n);
    exec::copy_to_device(d, h, n * sizeof(T));
    return d;
#else
    (void)n;
    return const_cast<T*>(h);
#endif
  }
  T* upload(const std::vector<T>& h) { return upload(h.data(), h.size()); }
  // The kernel-side buffer for n elements that mirror h (in host builds h itself),
  // contents as left by the last kernel or upload.
  T* kernel_ptr(T* h, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
    (void)h;
    return reserve(n);
#else
    (void)n;
    return h;
#endif
  }
  T* kernel_ptr(std::vector<T>& h) { return kernel_ptr(h.data(), h.size()); }
  // Copies the kernel side back into h[0, n) (nothing to do in host builds).
  void download(T* h, std::size_t n) const {
#if defined(LBDEM_OFFLOAD)
    exec::copy_to_host(h, d_, n * sizeof(T));
#else
    (void)h; (void)n;
#endif
  }
  void download(std::vector<T>& h) const { download(h.data(), h.size()); }

 private:
#if defined(LBDEM_OFFLOAD)
  T* reserve(std::size_t n) {  // grows with headroom; never shrinks
    if (n > cap_) {
      release();
      cap_ = n + n / 4;
      d_ = static_cast<T*>(exec::device_malloc(cap_ * sizeof(T)));
    }
    return d_;
  }
#endif
  void release() {
#if defined(LBDEM_OFFLOAD)
    if (d_) exec::device_release(d_);
#endif
    d_ = nullptr;
    cap_ = 0;
  }
  T* d_ = nullptr;
  std::size_t cap_ = 0;
};

}  // namespace lbdem
