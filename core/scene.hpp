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
  std::string motion = "free";             // free, fixed
};

struct Scene {
  std::string name, path;
  // [domain]: channel lengths (x flow, y gradient = wall to wall, z vorticity) and spacing
  std::array<double, 3> length{};
  double dx = 0;
  // [fluid]
  double density = 1000, viscosity = 1e-6, tau = 1.0;
  // [flow]: walls at y = 0 and y = 2h move at -/+ shear_rate * h
  double shear_rate = 0;
  // [lattice]
  std::string precision = "double", scheme = "aa";
  // [run] (strain units unless noted)
  double strain = 1, average_from = 0, sample_interval = 0.05;
  long check_interval = 200;       // steps between stability checks
  double progress_interval = 5;    // seconds between progress lines (0: off)
  int threads = 0;                 // 0: OMP default
  std::uint64_t seed = 1;
  // [output]
  bool timeseries = true;
  // [particles]
  double particle_density = 1200;          // kg/m^3
  std::vector<ParticleSpec> particles;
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
std::string describe_units(const Scene& s, const LatticeUnits& u);
nlohmann::ordered_json scene_json(const Scene& s);
nlohmann::ordered_json units_json(const LatticeUnits& u);

}  // namespace lbdem
