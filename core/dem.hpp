// Discrete element method for the spheroids: broad phase (cell list -> Verlet pair
// list with a skin, periodic images in x and z, rebuilt only when a particle has
// moved more than half the skin), narrow phase (kernels/dem_narrow.hpp), contact
// forces with per-pair tangential history (kernels/dem_force.hpp), walls as planes
// moving in x, and integration with optional sub-steps.
//
// Determinism: the narrow phase runs in parallel over pairs, each pair writing only
// its own slot; forces and torques are then summed serially in pair-list order
// (sorted by particle index), so the result has the same bits at any thread count.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"
#include "kernels/dem_force.hpp"
#include "kernels/dem_narrow.hpp"

namespace lbdem {

struct DemParams {
  // Material (lattice units for the moduli); walls use the particle material.
  double E = 1, poisson = 0.3, friction = 0.27, damping = 0.5;
  std::array<double, 3> box{};           // domain lengths (lattice units)
  std::array<bool, 3> periodic{true, false, true};
  bool walls = true;                     // planes y = 0 and y = box[1]
  double wall_u_bottom = 0, wall_u_top = 0;  // wall velocities along x
  double skin = 1;                       // pair-list skin (lattice units)
  int substeps = 1;                      // DEM sub-steps per call of advance()
};

// One active contact (for statistics: R_d, R_c, contact stress).
struct ContactRecord {
  int i, j;                  // j = -1 bottom wall, -2 top wall
  dem::V3 point, normal;     // normal from i towards j
  dem::V3 force;             // on j (i gets -force)
  dem::V3 rij;               // centre of j minus centre of i (minimum image; walls: to the foot point)
  double delta, R_eff;
  bool sliding;
};

// Pairs (i < j, sorted) whose bounding spheres (radius[i] + radius[j] + skin) overlap,
// from a cell list with minimum images along the periodic axes.
std::vector<std::array<int, 2>> find_pairs(const std::vector<double>& x, const std::vector<double>& y,
                                           const std::vector<double>& z, const std::vector<double>& radius,
                                           double skin, const std::array<double, 3>& box,
                                           const std::array<bool, 3>& periodic);

class Dem {
 public:
  Dem(Particles& p, const DemParams& prm);
  // Contact forces and torques of the current state into p.cf*, p.ct*; dt is the
  // step over which the tangential springs advance.
  void compute_forces(double dt);
  // substeps x (compute_forces + integrate_rigid_bodies) over a total time dt,
  // hydrodynamic forces held fixed.
  void advance(double dt);
  const std::vector<ContactRecord>& contacts() const { return contacts_; }
  const DemParams& params() const { return prm_; }
  void set_wall_velocities(double bottom, double top) { prm_.wall_u_bottom = bottom; prm_.wall_u_top = top; }
  // Counters since construction.
  long rebuilds() const { return rebuilds_; }
  long narrow_tests() const { return narrow_tests_; }
  double seconds() const { return seconds_; }   // wall time spent in advance()
  std::size_t pair_count() const { return pairs_.size(); }
  // Pair history, for checkpoints: (i, j, xi, lambda) per pair in the list.
  struct Pair {
    int i, j;              // j < 0: wall (-1 bottom, -2 top)
    dem::V3 xi = dem::V3::Zero();
    double lambda = 0.5;
  };
  const std::vector<Pair>& pairs() const { return pairs_; }
  // Restart: the pair list with its history and the positions at its build.
  struct State {
    std::vector<int> ij;          // 2 per pair
    std::vector<double> hist;     // 4 per pair: xi (3), lambda
    std::vector<double> x0, y0, z0;
  };
  State state() const;
  void restore(const State& s);

 private:
  void build_pairs();
  bool needs_rebuild() const;
  dem::V3 min_image(dem::V3 d) const;

  Particles& p_;
  DemParams prm_;
  std::vector<Pair> pairs_;
  std::vector<double> x0_, y0_, z0_;   // positions at the last rebuild
  std::size_t n_at_build_ = ~std::size_t(0);
  struct Result { bool active; dem::V3 F, point, li, lj, rij, normal; double delta, R; bool sliding; };
  std::vector<Result> res_;
  std::vector<dem::Spheroid> bodies_;
  std::vector<ContactRecord> contacts_;
  long rebuilds_ = 0, narrow_tests_ = 0;
  double seconds_ = 0;
};

}  // namespace lbdem
