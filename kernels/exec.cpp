#include "exec.hpp"

#include <omp.h>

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

int max_threads() { return omp_get_max_threads(); }
void set_threads(int n) { omp_set_num_threads(n); }

}  // namespace lbdem::exec
