// Random non-overlapping packings of identical spheroids in the channel (walls at
// y = 0 and y = L_y, periodic in x and z), reproducible from a seed.
//
// Algorithm: grow with overlap removal. Orientations are fixed at the start and
// never change: the symmetry axes are a spherical Fibonacci point set (N nearly
// equal-area points, so <n n> = I/3 to O(1/N)) under a random rotation, assigned to
// particles in random order, each with a random spin about its axis. Positions
// start uniformly random with the bodies shrunk by a scale s0 (volume fraction
// 0.05). Each stage raises s and relaxes: every overlapping pair (narrow phase
// of kernels/dem_narrow.hpp on the bodies inflated by (1 + gap)) is pushed apart
// along its contact normal by half its overlap each, a body overlapping a wall is
// pushed out of it; displacements are summed per particle in pair order (so any
// thread count gives the same packing) and capped. A stage ends when no overlap
// is left; the growth step adapts to how many sweeps the last stage needed. At
// s = 1 the true bodies have a clearance of about gap times their size. The final
// state is checked with the exact narrow phase on the true shapes.
#pragma once

#include <Eigen/Dense>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lbdem {

struct PackingSpec {
  std::array<double, 3> box{};   // lengths (any length unit; lattice units in lbdem)
  double r1 = 0, r2 = 0;         // semi-axes (equatorial, along the symmetry axis)
  long n = 0;                    // particle count
  double gap = 0.02;             // relative inflation while packing (clearance at the end)
  std::uint64_t seed = 1;
  double max_seconds = 300;      // give up (ok = false) after this
  bool densest = false;          // after reaching the target, keep growing a copy (bodies may rotate) to find the densest phi
};

struct PackingResult {
  std::vector<Eigen::Vector3d> x;
  std::vector<Eigen::Quaterniond> q;
  double phi = 0;              // volume fraction of the true bodies
  double max_overlap = 0;      // largest overlap (exact narrow phase, true shapes), relative to r*
  double phi_densest = 0;      // with densest: largest overlap-free phi reached (same N, bodies scaled)
  long sweeps = 0, stages = 0;
  double seconds = 0;
  bool ok = false;
  std::string message;
};

PackingResult pack_spheroids(const PackingSpec& spec);

// Largest overlap over all pairs and walls of the given state (exact narrow phase,
// bodies scaled by `scale`); negative when every pair is apart.
double max_overlap(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Quaterniond>& q,
                   double r1, double r2, const std::array<double, 3>& box, double scale = 1.0);

// Small portable generator (xoshiro256**, seeded by splitmix64): the same stream on
// every platform and library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t next();
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
 private:
  std::uint64_t s_[4];
};

}  // namespace lbdem
