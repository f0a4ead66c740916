#include "core/scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/scene_reader.hpp"

namespace lbdem {

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double kMaxMach = 0.3;
// run.preset = "fast" (perf-reports/2026-12-14-accuracy.md)
constexpr double kFastSpeedup = 5.0;
constexpr const char* kFastRefill = "equilibrium";
constexpr const char* kFastPrecision = "float";
constexpr int kFastRemap = 10;
}  // namespace

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  SceneReader r(path, overrides);
  Scene s;
  s.path = path;
  s.overrides = overrides;
  s.name = r.text("scene.name", "unnamed");
  s.length = r.vec3_required("domain.length", 0, inf, true, "m");
  s.dx = r.number_required("domain.dx", 0, inf, true, false, "m");
  s.density = r.number("fluid.density", 1000, 0, inf, true, false, "kg/m^3");
  s.viscosity = r.number("fluid.kinematic_viscosity", 1e-6, 0, inf, true, false, "m^2/s");
  s.tau = r.number("fluid.tau", 1.0, 0.5, 10, true, false, "(lattice relaxation time)");
  // run.preset = "fast": defaults chosen by the accuracy-versus-cost harness
  // (bench/accuracy, perf-reports/*-accuracy.md); keys given explicitly win.
  s.preset = r.choice("run.preset", "none", {"none", "fast"});
  const bool fast = s.preset == "fast";
  s.shear_rate_requested = r.number_required("flow.shear_rate", 0, inf, true, false, "1/s");
  s.speedup = r.number("flow.speedup", fast ? kFastSpeedup : 1.0, 1, 100, false, false,
                       "(factor on the simulated shear rate)");
  s.shear_rate = s.shear_rate_requested * s.speedup;
  s.refill = r.choice("coupling.refill", fast ? kFastRefill : "equilibrium", {"equilibrium", "extrapolated"});
  s.precision = r.choice("lattice.precision", fast ? kFastPrecision : "double", {"double", "float"});
  s.remap_interval = int(r.integer("coupling.remap_interval", fast ? kFastRemap : 2, 2, 1000));
  if (s.remap_interval % 2 != 0)
    throw SceneError(fmt::format("coupling.remap_interval = {} is odd; allowed: even values in [2, 1000] "
                                 "(maps happen on even steps)", s.remap_interval));
  s.remap_distance = r.number("coupling.remap_distance", 0.1, 0, 10, false, false,
                              "(cells; 0: the interval alone decides)");
  s.scheme = r.choice("lattice.scheme", "aa", {"aa", "pull"});
  s.temporal_blocking = r.choice("lattice.temporal_blocking", "auto", {"auto", "on", "off"});
  s.strain = r.number_required("run.strain", 0, 1e5, true, false, "(strain units)");
  s.average_from = r.number("run.average_from", 0, 0, inf, false, false, "(strain units)");
  if (s.average_from >= s.strain) {  // a shortened run (--set run.strain=...) still averages
    std::fprintf(stderr, "warning: run.average_from = %g is not below run.strain = %g; "
                 "averaging over the whole run instead\n", s.average_from, s.strain);
    s.average_from = 0;
  }
  s.sample_interval = r.number("run.sample_interval", std::min(0.05, s.strain), 0, s.strain, true,
                               false, "(strain units, at most run.strain)");
  s.check_interval = r.integer("run.check_interval", 200, 2, 1000000000);
  s.progress_interval = r.number("run.progress_interval", 5, 0, inf, false, false, "s");
  s.checkpoint_interval = r.number("run.checkpoint_interval", 1, 0, inf, false, false,
                                   "(strain units; 0: no checkpoints)");
  s.max_wall_time = r.number("run.max_wall_time", 0, 0, inf, false, false,
                             "s (0: no limit; the run stops with a checkpoint at the last sample step it can reach within it)");
  s.threads = int(r.integer("run.threads", 0, 0, 4096));
  s.seed = std::uint64_t(r.integer("run.seed", 1, 0, std::numeric_limits<long>::max()));
  s.timeseries = r.boolean("output.timeseries", true);
  s.fields_interval = r.number("output.fields_interval", 0, 0, inf, false, false,
                               "(strain between ParaView snapshots; 0: none)");
  s.particle_density = r.number("particles.density", 1200, 0, inf, true, false, "kg/m^3");
  for (SceneReader& t : r.tables("particles.list")) {
    ParticleSpec ps;
    ps.center = t.vec3_required("center", -inf, inf, false, "m");
    ps.r1 = t.number_required("r1", 0, inf, true, false, "m");
    ps.r2 = t.number_required("r2", 0, inf, true, false, "m");
    if (t.has("axis")) ps.axis = t.vec3_required("axis", -inf, inf, false, "(direction)");
    ps.motion = t.choice("motion", "free", {"free", "fixed", "prescribed"});
    for (const char* key : {"velocity", "angular_velocity"})
      if (t.has(key) && ps.motion != "prescribed")
        throw SceneError(fmt::format("particles.list: {} is only for motion = \"prescribed\"; this particle's "
                                     "motion is \"{}\"", key, ps.motion));
    if (t.has("velocity")) ps.velocity = t.vec3_required("velocity", -inf, inf, false, "m/s");
    if (t.has("angular_velocity")) ps.angular_velocity = t.vec3_required("angular_velocity", -inf, inf, false, "rad/s");
    if (ps.velocity[1] != 0)
      throw SceneError(fmt::format("particles.list: velocity[1] = {:g} m/s would drive a prescribed particle "
                                   "into a wall; allowed value 0", ps.velocity[1]));
    t.reject_unknown();
    const double norm = std::sqrt(ps.axis[0] * ps.axis[0] + ps.axis[1] * ps.axis[1] + ps.axis[2] * ps.axis[2]);
    if (norm == 0) throw SceneError("particles.list: axis must not be the zero vector");
    for (int d = 0; d < 3; ++d)
      if (ps.center[d] < 0 || ps.center[d] > s.length[d])
        throw SceneError(fmt::format("particles.list: center[{}] = {:g} m lies outside the domain; "
                                     "allowed range [0, {:g}] m", d, ps.center[d], s.length[d]));
    const double R = std::max(ps.r1, ps.r2);
    if (ps.center[1] - R <= 0 || ps.center[1] + R >= s.length[1])
      throw SceneError(fmt::format("particles.list: a particle at y = {:g} m with radius {:g} m "
                                   "touches a wall; allowed centre range ({:g}, {:g}) m",
                                   ps.center[1], R, R, s.length[1] - R));
    s.particles.push_back(ps);
  }
  SuspensionSpec& su = s.suspension;
  su.phi = r.number("particles.phi", 0, 0, 0.45, false, false, "(volume fraction; with isotropic orientations "
                    "the packer reaches 0.449 for alpha = 0.4 and more for the other shapes)");
  const bool own_radii = r.has("particles.r1") || r.has("particles.r2");
  if (own_radii) {
    su.r1 = r.number_required("particles.r1", 0, inf, true, false, "m");
    su.r2 = r.number_required("particles.r2", 0, inf, true, false, "m");
    if (r.has("particles.alpha"))
      throw SceneError("particles.alpha and particles.r1/r2 both given; give one of them");
  } else {
    // physics.md section 1: radii of the study's four shapes.
    struct Row { double alpha, r1, r2; };
    constexpr Row rows[] = {{0.4, 5.00e-6, 2.00e-6}, {0.6, 4.37e-6, 2.73e-6}, {0.8, 3.97e-6, 3.17e-6},
                            {1.0, 3.74e-6, 3.74e-6}};
    su.alpha = r.number("particles.alpha", 0.4, 0, inf, true, false, "");
    bool found = false;
    for (const Row& row : rows)
      if (std::fabs(su.alpha - row.alpha) < 1e-9) { su.r1 = row.r1; su.r2 = row.r2; found = true; }
    if (!found)
      throw SceneError(fmt::format("particles.alpha = {:g} is not a shape of the study; allowed values: "
                                   "0.4, 0.6, 0.8, 1.0 (or give particles.r1 and particles.r2 in m)", su.alpha));
  }
  su.count_radius = r.number("particles.count_radius", 3.683e-6, 0, inf, true, false, "m");
  su.gap = r.number("particles.gap", 0.02, 0, 0.5, false, false, "(relative clearance)");
  su.file = r.text("particles.file", "");
  su.max_seconds = r.number("packing.max_seconds", 300, 0, inf, true, false, "s");
  su.densest = r.boolean("packing.densest", false);
  const double volume = s.length[0] * s.length[1] * s.length[2];
  su.count = long(std::ceil(su.phi * volume / (4.0 / 3.0 * M_PI * std::pow(su.count_radius, 3)) - 1e-9));
  su.count = r.integer("particles.count", su.count, 0, 10000000);
  if (su.phi > 0 && !su.file.empty())
    throw SceneError("particles.phi and particles.file both given; give one of them");
  if ((su.phi > 0 || !su.file.empty()) && !s.particles.empty())
    throw SceneError("particles.list and a random suspension (particles.phi or particles.file) both given; "
                     "give one of them");
  if (su.phi > 0) {
    const double phi_shape = su.count * 4.0 / 3.0 * M_PI * su.r1 * su.r1 * su.r2 / volume;
    if (phi_shape > 0.55)
      throw SceneError(fmt::format("particles.count = {} of this shape fills phi = {:.3f} of the channel; "
                                   "allowed range [0, 0.55]", su.count, phi_shape));
    if (2 * std::max(su.r1, su.r2) >= s.length[1])
      throw SceneError(fmt::format("particles: the body (largest semi-axis {:g} m) does not fit between "
                                   "the walls ({:g} m apart)", std::max(su.r1, su.r2), s.length[1]));
  }
  ContactSpec& ct = s.contact;
  ct.enabled = r.boolean("contact.enabled", true);
  ct.youngs_modulus = r.number("contact.youngs_modulus", 1e6, 0, inf, true, false, "Pa");
  ct.poisson_ratio = r.number("contact.poisson_ratio", 0.3, -1, 0.5, true, false, "");
  ct.friction = r.number("contact.friction", 0.27, 0, inf, false, false, "(Coulomb coefficient)");
  ct.damping = r.number("contact.damping", 0.5, 0, inf, false, false, "(damping ratio c_n)");
  ct.substeps = int(r.integer("contact.substeps", 1, 1, 1000));
  ct.skin = r.number("contact.skin", 0, 0, inf, false, false, "m (0: one lattice spacing)");
  s.validation = r.choice("validation.kind", "", {"", "jeffery", "sphere_spin"});
  if (!s.validation.empty() && s.particles.size() != 1)
    throw SceneError(fmt::format("validation.kind = \"{}\" needs exactly one particle in "
                                 "particles.list; got {}", s.validation, s.particles.size()));
  if (!s.validation.empty() && s.particles[0].motion != "free")
    throw SceneError(fmt::format("validation.kind = \"{}\" measures a free particle; particles.list[0].motion "
                                 "is \"{}\" (allowed: \"free\")", s.validation, s.particles[0].motion));
  r.reject_unknown();
  lattice_units(s);  // validates the lattice numbers too
  return s;
}

LatticeUnits lattice_units(const Scene& s) {
  LatticeUnits u;
  int* n[3] = {&u.nx, &u.ny, &u.nz};
  for (int d = 0; d < 3; ++d) {
    const double cells = s.length[d] / s.dx;
    const long r = std::lround(cells);
    if (std::fabs(cells - double(r)) > 1e-6 * std::max(1.0, cells))
      throw SceneError(fmt::format(
          "domain.dx = {:g} m does not divide domain.length[{}] = {:g} m ({:.6g} cells); "
          "allowed: a dx with length/dx an integer", s.dx, d, s.length[d], cells));
    const long minimum = d == 1 ? 4 : 1;
    if (r < minimum || r > 100000)
      throw SceneError(fmt::format("domain.length[{}]/domain.dx = {} cells; allowed range [{}, 100000]",
                                   d, r, minimum));
    *n[d] = int(r);
  }
  u.dx = s.dx;
  u.rho = s.density;
  u.tau = s.tau;
  u.nu = (s.tau - 0.5) / 3.0;
  u.dt = u.nu * s.dx * s.dx / s.viscosity;
  u.shear_rate = s.shear_rate * u.dt;
  u.wall_speed = u.shear_rate * u.ny / 2.0;
  u.mach = u.wall_speed * std::sqrt(3.0);
  if (u.mach > kMaxMach) {
    const double max_rate = kMaxMach / std::sqrt(3.0) / (u.ny / 2.0) / u.dt;
    throw SceneError(fmt::format(
        "flow.shear_rate = {:g} 1/s (x flow.speedup = {:g}) gives a wall Mach number {:.3f} at domain.dx = {:g} m and "
        "fluid.tau = {:g}; allowed range (0, {:.4g}] 1/s for the simulated rate (Mach <= {})",
        s.shear_rate_requested, s.speedup, u.mach, s.dx, s.tau, max_rate, kMaxMach));
  }
  u.steps_per_strain = 1.0 / u.shear_rate;
  // Prescribed particles: surface speed |v| + |omega| max(r1, r2) in lattice units
  // (scaled by flow.speedup, like the shear rate) at most the wall's Mach limit.
  for (const ParticleSpec& p : s.particles) {
    if (p.motion != "prescribed") continue;
    const auto norm = [](const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); };
    const double speed = norm(p.velocity) + norm(p.angular_velocity) * std::max(p.r1, p.r2);  // m/s
    const double to_lattice = s.speedup * u.dt / s.dx, mach = speed * to_lattice * std::sqrt(3.0);
    if (mach > kMaxMach)
      throw SceneError(fmt::format(
          "particles.list: a prescribed particle's surface speed |velocity| + |angular_velocity| max(r1, r2) = "
          "{:g} m/s (x flow.speedup = {:g}) is Mach {:.3f} in lattice units at domain.dx = {:g} m; allowed range "
          "[0, {:g}] m/s (Mach {:g})", speed, s.speedup, mach, s.dx, kMaxMach / std::sqrt(3.0) / to_lattice, kMaxMach));
  }
  auto even_steps = [&](double strain) { return 2 * std::max(1L, std::lround(strain * u.steps_per_strain / 2)); };
  u.total_steps = even_steps(s.strain);
  u.sample_steps = even_steps(s.sample_interval);
  u.average_from_step = std::lround(s.average_from * u.steps_per_strain);
  return u;
}

double particle_rstar(const Scene& s) {
  double rs = 0;
  if (s.suspension.phi > 0 || !s.suspension.file.empty())
    rs = std::cbrt(s.suspension.r1 * s.suspension.r1 * s.suspension.r2);
  for (const ParticleSpec& p : s.particles) rs = std::max(rs, std::cbrt(p.r1 * p.r1 * p.r2));
  return rs;
}

std::string describe_units(const Scene& s, const LatticeUnits& u) {
  std::string t;
  t += fmt::format("scene '{}' ({})\n", s.name, s.path);
  t += fmt::format("  grid        {} x {} x {} cells = {:.3g} M cells, D3Q15 BGK, {} storage, {} streaming\n",
                   u.nx, u.ny, u.nz, double(u.nx) * u.ny * u.nz / 1e6, s.precision, s.scheme);
  t += fmt::format("  dx, dt      {:.4g} m, {:.4g} s\n", u.dx, u.dt);
  t += fmt::format("  tau, nu_lb  {:.4g}, {:.5g}\n", u.tau, u.nu);
  t += fmt::format("  walls       +-{:.4g} (lattice), U_lb = {:.4g}, Ma = {:.4f}\n", u.wall_speed,
                   2 * u.wall_speed, u.mach);
  t += fmt::format("  shear rate  {:.4g} 1/s = {:.4g} per step, {:.1f} steps per unit strain\n",
                   s.shear_rate, u.shear_rate, u.steps_per_strain);
  if (s.speedup != 1)
    t += fmt::format("  speedup     x{:g} on the requested {:g} 1/s (flow.speedup{})\n", s.speedup,
                     s.shear_rate_requested, s.preset == "none" ? "" : ", run.preset = " + s.preset);
  t += fmt::format("  channel Re  {:.4g} (gamma_dot h^2 / nu)\n",
                   u.shear_rate * std::pow(u.ny / 2.0, 2) / u.nu);
  const double rs = particle_rstar(s);
  if (rs > 0) {
    const double rep = s.shear_rate * rs * rs / s.viscosity;
    t += fmt::format("  particles   r* = {:.3g} cells, Re_p = {:.3g} (gamma_dot r*^2 / nu){}\n", rs / s.dx, rep,
                     rep > 0.1 ? "  WARNING: above 0.1, outside the Stokes regime of physics.md" : "");
  }
  t += fmt::format("  run         strain {:g} = {} steps; samples every {} steps; averages from strain {:g}\n",
                   s.strain, u.total_steps, u.sample_steps, s.average_from);
  return t;
}

nlohmann::ordered_json scene_json(const Scene& s) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();  // [[particles.list]], SI
  for (const ParticleSpec& p : s.particles) {
    nlohmann::ordered_json e = {{"center", p.center}, {"r1", p.r1}, {"r2", p.r2}, {"axis", p.axis},
                                {"motion", p.motion}};
    if (p.motion == "prescribed") {
      e["velocity"] = p.velocity;
      e["angular_velocity"] = p.angular_velocity;
    }
    list.push_back(e);
  }
  return {{"name", s.name}, {"path", s.path},
          {"domain", {{"length", s.length}, {"dx", s.dx}}},
          {"fluid", {{"density", s.density}, {"kinematic_viscosity", s.viscosity}, {"tau", s.tau}}},
          {"flow", {{"shear_rate", s.shear_rate_requested}, {"speedup", s.speedup},
                    {"shear_rate_simulated", s.shear_rate}}},
          {"coupling", {{"refill", s.refill}, {"remap_interval", s.remap_interval},
                        {"remap_distance", s.remap_distance}}},
          {"lattice", {{"precision", s.precision}, {"scheme", s.scheme}, {"temporal_blocking", s.temporal_blocking}}},
          {"run", {{"strain", s.strain}, {"average_from", s.average_from},
                   {"sample_interval", s.sample_interval}, {"check_interval", s.check_interval},
                   {"checkpoint_interval", s.checkpoint_interval}, {"max_wall_time", s.max_wall_time},
                   {"threads", s.threads}, {"seed", s.seed}, {"preset", s.preset}}},
          {"output", {{"timeseries", s.timeseries}, {"fields_interval", s.fields_interval}}},
          {"particles", {{"density", s.particle_density}, {"listed", s.particles.size()},
                         {"phi", s.suspension.phi}, {"alpha", s.suspension.alpha}, {"r1", s.suspension.r1},
                         {"r2", s.suspension.r2}, {"count", s.suspension.count},
                         {"count_radius", s.suspension.count_radius}, {"gap", s.suspension.gap},
                         {"file", s.suspension.file}, {"list", list}}},
          {"contact", {{"enabled", s.contact.enabled}, {"youngs_modulus", s.contact.youngs_modulus},
                       {"poisson_ratio", s.contact.poisson_ratio}, {"friction", s.contact.friction},
                       {"damping", s.contact.damping}, {"substeps", s.contact.substeps},
                       {"skin", s.contact.skin}}},
          {"validation", {{"kind", s.validation}}}};
}

nlohmann::ordered_json units_json(const LatticeUnits& u) {
  return {{"nx", u.nx}, {"ny", u.ny}, {"nz", u.nz}, {"dx", u.dx}, {"dt", u.dt}, {"tau", u.tau},
          {"nu_lb", u.nu}, {"shear_rate_lb", u.shear_rate}, {"wall_speed_lb", u.wall_speed},
          {"mach", u.mach}, {"steps_per_strain", u.steps_per_strain}, {"total_steps", u.total_steps}};
}

}  // namespace lbdem
