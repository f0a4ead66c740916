// Loading kernel variants for the A/B tools of bench/variant_ab (README.md): each
// variant is a shared object built by mkvar.sh, with its own copy of the kernels
// (RTLD_DEEPBIND, and -Bsymbolic in mkvar.sh, keep its calls inside it).
#pragma once
#include <dlfcn.h>
#include <cstdio>
#include <vector>
#include "kernels/shape.hpp"

namespace lbdem::variant_ab {
template <class T>
struct Variants {
  using Fn = void (*)(T*, const Shape*, double);  // one AA step, omega
  std::vector<Fn> even, odd;
};
// Loads the shared objects paths[0 .. n); false (with a message) if one fails.
template <class T>
bool load_variants(char** paths, int n, Variants<T>& v) {
  const bool dbl = sizeof(T) == 8;
  for (int i = 0; i < n; ++i) {
    void* h = dlopen(paths[i], RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    if (!h) {
      std::fprintf(stderr, "%s\n", dlerror());
      return false;
    }
    v.even.push_back(reinterpret_cast<typename Variants<T>::Fn>(dlsym(h, dbl ? "v_even_d" : "v_even_f")));
    v.odd.push_back(reinterpret_cast<typename Variants<T>::Fn>(dlsym(h, dbl ? "v_odd_d" : "v_odd_f")));
    if (!v.even.back() || !v.odd.back()) {
      std::fprintf(stderr, "%s: no v_even/v_odd entry points (built by mkvar.sh?)\n", paths[i]);
      return false;
    }
  }
  return true;
}
}  // namespace lbdem::variant_ab
