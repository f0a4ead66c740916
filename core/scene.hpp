// A scene in SI units, read from TOML and validated, and its lattice units.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lbdem {

// One particle given explicitly in a scene (SI units).
struct ParticleSpec {
  std::array<double, 3> center{};          // m
  std::array<double, 3> axis{0, 0, 1};     // symmetry axis direction (normalised on use)
  double r1 = 0, r2 = 0;                   // m: equatorial and axial semi-axes
  std::string motion = "free";             // free, fixed, prescribed
  // prescribed: the particle moves with these for the whole run (SI; the lattice
  // values are scaled by flow.speedup with the shear rate)
  std::array<double, 3> velocity{};          // m/s, velocity[1] = 0 (no motion towards a wall)
  std::array<double, 3> angular_velocity{};  // rad/s
};

// A random suspension ([particles] phi > 0): identical spheroids packed by
// core/packing.hpp, or read from a packing file.
struct SuspensionSpec {
  double phi = 0;                 // target volume fraction (0: none)
  double alpha = 0;               // nominal aspect ratio (table row), 0 when r1, r2 were given
  double r1 = 0, r2 = 0;          // m
  long count = 0;                 // particle count: ceil(phi V / (4/3 pi count_radius^3)) unless given
  double count_radius = 3.683e-6; // m; the smallest r* of the table, so every shape reaches phi
  double gap = 0.02;              // relative clearance of the packing
  std::string file;               // packing.h5 to start from (instead of packing)
  double max_seconds = 300;       // packing time limit
  bool densest = false;           // lbdem pack: also report the densest phi reachable
};

// [contact]: DEM contact model (physics.md section 3); SI units.
struct ContactSpec {
  bool enabled = true;
  double youngs_modulus = 1e6, poisson_ratio = 0.3, friction = 0.27, damping = 0.5;
  int substeps = 1;
  double skin = 0;                // m; 0: one lattice spacing
};

struct Scene {
  std::string name, path;
  std::vector<std::string> overrides;  // the --set arguments it was loaded with
  // [domain]: channel lengths (x flow, y gradient = wall to wall, z vorticity) and spacing
  std::array<double, 3> length{};
  double dx = 0;
  // [fluid]
  double density = 1000, viscosity = 1e-6, tau = 1.0;
  // [flow]: walls at y = 0 and y = 2h move at -/+ shear_rate * h. shear_rate is
  // the simulated rate: flow.shear_rate times flow.speedup (Stokes-regime rheology
  // does not depend on it while Re_p stays small; the run takes speedup x fewer steps).
  double shear_rate = 0;
  double shear_rate_requested = 0, speedup = 1;
  // [coupling]: refill of uncovered cells ("equilibrium" or "extrapolated")
  std::string refill = "equilibrium";
  int remap_interval = 2;          // steps between maps (even)
  double remap_distance = 0.1;     // cells: remap earlier once surfaces may have moved this far
  // [run] preset: "none" or "fast" (defaults of the accuracy knobs, perf-reports)
  std::string preset = "none";
  // [lattice]
  std::string precision = "double", scheme = "aa";
  // particle-free AA runs: both steps in one sweep ("on"), never ("off"), or
  // whichever is faster, timed while the run goes ("auto"; the same bits either way)
  std::string temporal_blocking = "auto";
  // [run] (strain units unless noted)
  double strain = 1, average_from = 0, sample_interval = 0.05;
  long check_interval = 200;       // steps between stability checks
  double progress_interval = 5;    // seconds between progress lines (0: off)
  double checkpoint_interval = 1;  // strain between checkpoints (0: none)
  double max_wall_time = 0;        // s: stop with a checkpoint at the last sample step within it (0: no limit)
  int threads = 0;                 // 0: OMP default
  std::uint64_t seed = 1;
  // [output]
  bool timeseries = true;
  double fields_interval = 0;      // strain between ParaView snapshots (0: none)
  // [particles]
  double particle_density = 1200;          // kg/m^3
  std::vector<ParticleSpec> particles;
  SuspensionSpec suspension;
  ContactSpec contact;
  // [validation]: "" or one of "jeffery", "sphere_spin"
  std::string validation;
};

// Lattice units: SI -> lattice, once (dx, dt, rho_f are the unit scales).
struct LatticeUnits {
  int nx = 0, ny = 0, nz = 0;
  double dx = 0, dt = 0, rho = 0;   // m, s, kg/m^3
  double tau = 0, nu = 0;           // nu in lattice units
  double shear_rate = 0;            // per step
  double wall_speed = 0;            // |u_wall| (each wall moves at +-wall_speed)
  double mach = 0;                  // wall_speed / c_s
  double steps_per_strain = 0;
  long total_steps = 0, sample_steps = 0, average_from_step = 0;
  double stress_scale() const { return rho * dx * dx / (dt * dt); }  // Pa per lattice stress
  double force_scale() const { return rho * dx * dx * dx * dx / (dt * dt); }  // N per lattice force
};

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides);
LatticeUnits lattice_units(const Scene& s);  // throws SceneError when the lattice is out of range
// Largest equivalent radius (r1^2 r2)^(1/3) of the scene's particles, m (0: none).
double particle_rstar(const Scene& s);
std::string describe_units(const Scene& s, const LatticeUnits& u);
nlohmann::ordered_json scene_json(const Scene& s);
nlohmann::ordered_json units_json(const LatticeUnits& u);

}  // namespace lbdem
