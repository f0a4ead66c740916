// The only file that spells an OpenMP pragma. Kernels use these macros so the
// same loop body compiles for multicore hosts and for OpenMP device offload.
#pragma once

#if defined(LBDEM_OFFLOAD)
// Device build: one flat team loop over (z, y, x); the inner x loop carries no pragma.
#define LBDEM_ROWS_LOOP _Pragma("omp target teams distribute parallel for collapse(3)")
#define LBDEM_ROWS_LOOP_INNER
// Per-row work after a row's inner loop: not allowed between collapsed loops.
#define LBDEM_AFTER_ROW(...)
#define LBDEM_FOR _Pragma("omp target teams distribute parallel for")
#define LBDEM_FOR2 _Pragma("omp target teams distribute parallel for collapse(2)")
#define LBDEM_SIMD_SUM3(a, b, c)
#define LBDEM_SIMD
#define LBDEM_DECLARE_TARGET_BEGIN _Pragma("omp declare target")
#define LBDEM_DECLARE_TARGET_END _Pragma("omp end declare target")
#else
// Host build: threads over rows (fixed static partition), SIMD along x.
// LBDEM_LINE_SIMD(n): a loop over one line of n cells as one vector of n lanes.
#define LBDEM_PRAGMA(x) _Pragma(#x)
#define LBDEM_LINE_SIMD(n) LBDEM_PRAGMA(omp simd simdlen(n))
#define LBDEM_ROWS_LOOP _Pragma("omp parallel for collapse(2) schedule(static)")
#define LBDEM_ROWS_LOOP_INNER _Pragma("omp simd")
#define LBDEM_AFTER_ROW(...) __VA_ARGS__
#define LBDEM_FOR _Pragma("omp parallel for schedule(static)")
#define LBDEM_FOR2 _Pragma("omp parallel for collapse(2) schedule(static)")
// A loop vectorised with three sums (per-lane partial sums added in a fixed order,
// so the same bits at any thread count).
#define LBDEM_SIMD_SUM3(a, b, c) LBDEM_PRAGMA(omp simd reduction(+ : a, b, c))
// A loop of independent iterations as vectors (host; a plain loop on a device).
#define LBDEM_SIMD _Pragma("omp simd")
#define LBDEM_DECLARE_TARGET_BEGIN
#define LBDEM_DECLARE_TARGET_END
#endif

#define LBDEM_UNROLL _Pragma("GCC unroll 16")
// Always inlined: the collision on whole vectors (Lanes) is otherwise a call that
// passes the 15 populations through the stack.
#define LBDEM_INLINE inline __attribute__((always_inline))
// A function compiled exactly once (not inlined, not cloned per call site), for
// arithmetic that must give the same bits wherever it is called from.
#define LBDEM_ONE_COPY __attribute__((noipa))

namespace lbdem::exec {
// Host rows can run per-row work (particle links) right after the row; the
// device loop is flat, so that work runs as a separate pass there.
#if defined(LBDEM_OFFLOAD)
inline constexpr bool kRowFusion = false;
#else
inline constexpr bool kRowFusion = true;
#endif
}  // namespace lbdem::exec
// Host-side loops in core/ (set-up, output): threads only, never offloaded.
#define LBDEM_HOST_FOR _Pragma("omp parallel for schedule(static)")

#include <cstddef>

namespace lbdem::exec {

// Device data residency. In the host build these are no-ops; in the offload
// build they map buffers once (enter data) and move them only when asked.
template <class T> inline void device_alloc(T* p, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
#pragma omp target enter data map(alloc : p[0:n])
#else
  (void)p; (void)n;
#endif
}
template <class T> inline void device_free(T* p, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
#pragma omp target exit data map(delete : p[0:n])
#else
  (void)p; (void)n;
#endif
}
template <class T> inline void to_device(T* p, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
#pragma omp target update to(p[0:n])
#else
  (void)p; (void)n;
#endif
}
template <class T> inline void to_host(T* p, std::size_t n) {
#if defined(LBDEM_OFFLOAD)
#pragma omp target update from(p[0:n])
#else
  (void)p; (void)n;
#endif
}

// Device memory that the host does not mirror (omp_target_alloc on the device the
// target regions run on; the initial device, i.e. plain host memory, in host builds
// and on the host fallback). Kernels get such addresses only as struct members or
// through Raw (below): a plain pointer variable named in a target region is looked
// up as a host address and would not survive on a device.
void* device_malloc(std::size_t bytes);
void device_release(void* p);
void copy_to_device(void* dst, const void* src, std::size_t bytes);
void copy_to_host(void* dst, const void* src, std::size_t bytes);

// A pointer captured by value into a target region: a struct member is copied as
// it is, so a device address from device_malloc stays one (in host builds, any
// pointer works).
template <class T> struct Raw { T* p; };

struct Placement {
  bool offload_build;   // compiled with a device target
  int num_devices;      // omp_get_num_devices()
  bool on_device;       // a probe target region did not run on the initial device
};
// Runs a probe kernel and reports where kernels execute (GCC ignores
// OMP_TARGET_OFFLOAD=MANDATORY without a device, so this is checked explicitly).
Placement probe_placement();
int max_threads();
void set_threads(int n);

}  // namespace lbdem::exec
