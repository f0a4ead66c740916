// Links per boundary entry (fluid cell, particle) on the benchmark packing of
// lbdem-bench-coupling (phi 0.4): a histogram from the owner map after two steps.
// Build (release tree built), one line:
//   g++ -O2 -std=c++20 -fopenmp -march=native -I. -Ikernels -I/usr/include/eigen3
//   perf-reports/2026-12-25-session30-tools/links_per_entry.cpp build/release/core/liblbdem_core.a
//   build/release/kernels/liblbdem_kernels.a -o /tmp/links_per_entry && /tmp/links_per_entry 0.4
#include <cstdio>
#include <map>
#include "bench/placement.hpp"
#include "core/coupling.hpp"
using namespace lbdem;
constexpr int NX = 300, NY = 100, NZ = 100;
constexpr double kShear = 4.17e-3 / NY;
int main(int argc, char** argv) {
  double alpha = argc > 1 ? atof(argv[1]) : 0.4;
  Fluid<double> fl(couette_params(NX, NY, NZ, 1.0, kShear));
  fl.initialise([](int, int y, int) { return couette_state(y, NY, kShear); });
  Particles p;
  bench::place(p, alpha, 0.4, 7, NX, NY, NZ);
  ParticleCoupling<double> c(fl, p);
  c.step(); c.step();
  const auto& own = c.owner();
  long hist[16] = {}, entries = 0, links = 0;
  for (int z = 0; z < NZ; ++z) for (int y = 0; y < NY; ++y) {
    for (int x = 0; x < NX; ++x) {
      long n = x + NX * (y + long(NY) * z);
      if (own[n] >= 0) continue;
      std::map<int,int> cnt;
      for (int i = 1; i < 15; ++i) {
        int xx = (x + d3q15::cx[i] + NX) % NX, yy = y + d3q15::cy[i], zz = (z + d3q15::cz[i] + NZ) % NZ;
        if (yy < 0 || yy >= NY) continue;
        int o = own[xx + NX * (yy + long(NY) * zz)];
        if (o >= 0) cnt[o]++;
      }
      for (auto& [o, k] : cnt) { hist[k]++; entries++; links += k; }
    }
  }
  printf("alpha %.1f entries %ld links %ld links/entry %.3f\n", alpha, entries, links, double(links) / entries);
  for (int k = 1; k < 15; ++k) if (hist[k]) printf("  %2d links: %8ld (%.1f %%)\n", k, hist[k], 100.0 * hist[k] / entries);
}
