#include "core/suspension.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/provenance.hpp"
#include "core/scene_reader.hpp"

namespace lbdem {

namespace fs = std::filesystem;

PackingSpec packing_spec(const Scene& s, const LatticeUnits& u) {
  PackingSpec sp;
  sp.box = {double(u.nx), double(u.ny), double(u.nz)};
  sp.r1 = s.suspension.r1 / u.dx;
  sp.r2 = s.suspension.r2 / u.dx;
  sp.n = s.suspension.count;
  sp.gap = s.suspension.gap;
  sp.seed = s.seed;
  sp.max_seconds = s.suspension.max_seconds;
  sp.densest = s.suspension.densest;
  return sp;
}

ParticleSnapshot packing_snapshot(const PackingResult& r, const PackingSpec& sp, const LatticeUnits& u) {
  ParticleSnapshot s;
  for (std::size_t i = 0; i < r.x.size(); ++i) {
    s.position.insert(s.position.end(), {r.x[i].x() * u.dx, r.x[i].y() * u.dx, r.x[i].z() * u.dx});
    s.quaternion.insert(s.quaternion.end(), {r.q[i].w(), r.q[i].x(), r.q[i].y(), r.q[i].z()});
    s.semi_axes.insert(s.semi_axes.end(), {sp.r1 * u.dx, sp.r2 * u.dx});
  }
  s.box_lo = {0, 0, 0};
  s.box_hi = {sp.box[0] * u.dx, sp.box[1] * u.dx, sp.box[2] * u.dx};
  s.periodic = {1, 0, 1};
  return s;
}

void add_particles(Particles& p, const ParticleSnapshot& s, const LatticeUnits& u, double density_ratio,
                   const std::string& source) {
  const double L[3] = {u.nx * u.dx, u.ny * u.dx, u.nz * u.dx};
  for (int d = 0; d < 3; ++d)
    if (std::fabs(s.box_hi[d] - s.box_lo[d] - L[d]) > 1e-9 * L[d])
      throw SceneError(fmt::format("{}: box length {:g} m along axis {} differs from the scene's channel "
                                   "({:g} m)", source, s.box_hi[d] - s.box_lo[d], d, L[d]));
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3d x(s.position[3 * i] - s.box_lo[0], s.position[3 * i + 1] - s.box_lo[1],
                            s.position[3 * i + 2] - s.box_lo[2]);
    const Eigen::Quaterniond q(s.quaternion[4 * i], s.quaternion[4 * i + 1], s.quaternion[4 * i + 2],
                               s.quaternion[4 * i + 3]);
    if (!(q.norm() > 0)) throw SceneError(fmt::format("{}: particle {} has a zero quaternion", source, i));
    p.add(x / u.dx, q, s.semi_axes[2 * i] / u.dx, s.semi_axes[2 * i + 1] / u.dx, density_ratio);
  }
}

DemParams dem_params(const Scene& s, const LatticeUnits& u) {
  DemParams d;
  d.E = s.contact.youngs_modulus / u.stress_scale();
  d.poisson = s.contact.poisson_ratio;
  d.friction = s.contact.friction;
  d.damping = s.contact.damping;
  d.box = {double(u.nx), double(u.ny), double(u.nz)};
  d.periodic = {true, false, true};
  d.walls = true;
  d.wall_u_bottom = -u.wall_speed;
  d.wall_u_top = u.wall_speed;
  d.skin = s.contact.skin > 0 ? s.contact.skin / u.dx : 1.0;
  d.substeps = s.contact.substeps;
  return d;
}

PackingResult pack_scene(const Scene& s, const LatticeUnits& u, bool verbose) {
  const PackingSpec sp = packing_spec(s, u);
  if (verbose) {
    std::printf("  packing     %ld spheroids r1 = %.4g, r2 = %.4g cells (alpha %.3f), target phi %.4f, seed %llu\n",
                sp.n, sp.r1, sp.r2, sp.r2 / sp.r1,
                sp.n * 4.0 / 3.0 * M_PI * sp.r1 * sp.r1 * sp.r2 / (sp.box[0] * sp.box[1] * sp.box[2]),
                (unsigned long long)sp.seed);
    std::fflush(stdout);
  }
  PackingResult r = pack_spheroids(sp);
  if (verbose) {
    std::printf("  packed      phi %.4f in %.2f s (%ld sweeps, %ld stages), max overlap %.3g r*%s\n", r.phi,
                r.seconds, r.sweeps, r.stages, r.max_overlap, r.ok ? "" : ", FAILED");
    if (sp.densest) std::printf("  densest     phi %.4f reached with the same count\n", r.phi_densest);
    std::fflush(stdout);
  }
  return r;
}

int run_pack(const Scene& s, const RunOptions& opt) {
  const int threads = opt.threads > 0 ? opt.threads : s.threads;
  if (threads > 0) omp_set_num_threads(threads);
  if (!(s.suspension.phi > 0) || s.suspension.count <= 0)
    throw SceneError("lbdem pack needs a random suspension: set particles.phi > 0 (e.g. --set particles.phi=0.3)");
  const LatticeUnits u = lattice_units(s);
  std::printf("scene '%s' (%s)\n", s.name.c_str(), s.path.c_str());
  const PackingSpec sp = packing_spec(s, u);
  const PackingResult r = pack_scene(s, u, true);
  fs::create_directories(opt.outdir);
  write_particle_snapshot((fs::path(opt.outdir) / "packing.h5").string(), packing_snapshot(r, sp, u));
  nlohmann::ordered_json j;
  j["status"] = r.ok ? "completed" : "failed";
  if (!r.ok) j["failure"] = r.message;
  j["phi_target"] = s.suspension.phi;
  j["phi_reached"] = r.phi;
  j["n_particles"] = sp.n;
  j["alpha"] = sp.r2 / sp.r1;
  j["r1_m"] = s.suspension.r1;
  j["r2_m"] = s.suspension.r2;
  j["max_overlap"] = r.max_overlap;
  j["seed"] = s.seed;
  j["seconds"] = r.seconds;
  j["sweeps"] = r.sweeps;
  if (sp.densest) j["phi_densest"] = r.phi_densest;
  j["scene"] = scene_json(s);
  j["provenance"] = {{"commit", build_commit()}, {"compiler", build_compiler()}, {"threads", omp_get_max_threads()}};
  write_file_atomic((fs::path(opt.outdir) / "summary.json").string(), j.dump(2) + "\n");
  std::printf("wrote %s/packing.h5 and %s/summary.json\n", opt.outdir.c_str(), opt.outdir.c_str());
  if (!r.ok) {
    std::fprintf(stderr, "error: packing failed: %s (reached phi %.4f of %.4f); raise packing.max_seconds "
                 "or lower particles.phi\n", r.message.c_str(), r.phi, s.suspension.phi);
    return 3;
  }
  return 0;
}

}  // namespace lbdem
