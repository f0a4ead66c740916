// Non-overlapping-enough particle placement for benchmarks: jittered simple-cubic
// lattice with random orientations (seeded). For spheres it never overlaps; for
// alpha = 0.4 at high phi a few pairs may (the packer is core/packing.hpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "core/particles.hpp"

namespace lbdem::bench {

// physics.md table, in cells at dx = 0.5 um: alpha 0.4 -> (10, 4), sphere -> 7.48
inline void place(Particles& p, double alpha, double phi, unsigned seed, int NX, int NY, int NZ) {
  const double r1 = alpha < 0.5 ? 10.0 : 7.48, r2 = alpha < 0.5 ? 4.0 : 7.48;
  const double vol = 4.0 / 3 * M_PI * r1 * r1 * r2;
  const int n = int(std::lround(phi * NX * NY * NZ / vol));
  // lattice with cells of equal volume, y kept clear of the walls
  const double ymargin = std::max(r1, r2) + 1;
  const double a = std::cbrt(double(NX) * (NY - 2 * ymargin) * NZ / n);
  const int mx = std::max(1, int(NX / a)), my = std::max(1, int((NY - 2 * ymargin) / a)),
            mz = std::max(1, int(std::ceil(double(n) / (mx * my))));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  std::normal_distribution<double> G;
  int k = 0;
  for (int iz = 0; iz < mz && k < n; ++iz)
    for (int iy = 0; iy < my && k < n; ++iy)
      for (int ix = 0; ix < mx && k < n; ++ix, ++k) {
        const double jit = 0.1 * a;
        const Eigen::Vector3d c((ix + 0.5) * NX / mx + jit * U(rng),
                                ymargin + (iy + 0.5) * (NY - 2 * ymargin) / my + jit * U(rng),
                                (iz + 0.5) * double(NZ) / mz + jit * U(rng));
        const Eigen::Vector3d axis = Eigen::Vector3d(G(rng), G(rng), G(rng)).normalized();
        p.add(c, Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis), r1, r2, 1.2);
      }
}


}  // namespace lbdem::bench
