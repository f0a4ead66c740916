#include "exec.hpp"

#include <omp.h>

#include <cstdlib>
#include <cstring>

namespace lbdem::exec {

Placement probe_placement() {
  Placement p{};
#if defined(LBDEM_OFFLOAD)
  p.offload_build = true;
  p.num_devices = omp_get_num_devices();
  int initial = 1;
#pragma omp target map(from : initial)
  { initial = omp_is_initial_device(); }
  p.on_device = (initial == 0);
#else
  p.offload_build = false;
  p.num_devices = 0;
  p.on_device = false;
#endif
  return p;
}

#if defined(LBDEM_OFFLOAD)
namespace {
int kernel_device() {  // where target regions run: the default device, else the host
  return omp_get_num_devices() > 0 ? omp_get_default_device() : omp_get_initial_device();
}
}  // namespace
void* device_malloc(std::size_t bytes) { return omp_target_alloc(bytes ? bytes : 1, kernel_device()); }
void device_release(void* p) {
  if (p) omp_target_free(p, kernel_device());
}
void copy_to_device(void* dst, const void* src, std::size_t bytes) {
  if (bytes) omp_target_memcpy(dst, src, bytes, 0, 0, kernel_device(), omp_get_initial_device());
}
void copy_to_host(void* dst, const void* src, std::size_t bytes) {
  if (bytes) omp_target_memcpy(dst, src, bytes, 0, 0, omp_get_initial_device(), kernel_device());
}
#else
void* device_malloc(std::size_t bytes) { return std::malloc(bytes ? bytes : 1); }
void device_release(void* p) { std::free(p); }
void copy_to_device(void* dst, const void* src, std::size_t bytes) { if (bytes) std::memcpy(dst, src, bytes); }
void copy_to_host(void* dst, const void* src, std::size_t bytes) { if (bytes) std::memcpy(dst, src, bytes); }
#endif

int max_threads() { return omp_get_max_threads(); }
void set_threads(int n) { omp_set_num_threads(n); }

}  // namespace lbdem::exec
