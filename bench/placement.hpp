// Particle placement for the coupling benchmarks: a random non-overlapping packing
// (core/packing.hpp, seeded) of identical spheroids at the requested volume
// fraction, walls at y = 0 and y = NY, periodic in x and z.
//
// Until 2026-12-17 this was a jittered simple-cubic lattice. At phi = 0.4 its sites
// are closer than the bodies are wide (alpha = 0.4: spacing 14.8 cells for a
// diameter of 20), so the bodies overlapped: 37.1 % of the cells covered instead of
// 40 % and 2.14 M links instead of the 2.72 M of the packed paper scene (2,990 per
// body instead of 3,800; a lone body has 3,940), i.e. the coupled step was timed
// on a lighter suspension than the one `lbdem run scenes/paper.toml` steps
// (perf-reports/2026-12-17-session13-packed-benchmarks.md). Issue 3 asks for
// non-overlapping placement.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <tuple>

#include "core/packing.hpp"
#include "core/particles.hpp"

namespace lbdem::bench {

// physics.md table, in cells at dx = 0.5 um: alpha 0.4 -> (10, 4), sphere -> 7.48
struct BodyShape { double r1, r2; };
inline BodyShape body_shape(double alpha) { return alpha < 0.5 ? BodyShape{10.0, 4.0} : BodyShape{7.48, 7.48}; }

// The packing for (alpha, phi, seed, grid), computed once per process.
inline const PackingResult& packed(double alpha, double phi, unsigned seed, int NX, int NY, int NZ) {
  using Key = std::tuple<double, double, unsigned, int, int, int>;
  static std::map<Key, PackingResult> cache;
  const Key key{alpha, phi, seed, NX, NY, NZ};
  auto it = cache.find(key);
  if (it == cache.end()) {
    const BodyShape b = body_shape(alpha);
    PackingSpec sp;
    sp.box = {double(NX), double(NY), double(NZ)};
    sp.r1 = b.r1;
    sp.r2 = b.r2;
    sp.n = std::lround(phi * NX * NY * NZ / (4.0 / 3 * M_PI * b.r1 * b.r1 * b.r2));
    sp.seed = seed;
    PackingResult r = pack_spheroids(sp);
    if (!r.ok) {
      std::fprintf(stderr, "bench placement: packing alpha %g phi %g failed: %s\n", alpha, phi, r.message.c_str());
      std::exit(1);
    }
    it = cache.emplace(key, std::move(r)).first;
  }
  return it->second;
}

// Adds the packed bodies to p (density ratio 1.2, at rest).
inline void place(Particles& p, double alpha, double phi, unsigned seed, int NX, int NY, int NZ) {
  const PackingResult& r = packed(alpha, phi, seed, NX, NY, NZ);
  const BodyShape b = body_shape(alpha);
  for (std::size_t i = 0; i < r.x.size(); ++i) p.add(r.x[i], r.q[i], b.r1, b.r2, 1.2);
}

}  // namespace lbdem::bench
