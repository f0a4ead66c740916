#include "core/channel_run.hpp"
#include "core/step_chooser.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <type_traits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iterator>
#include <cctype>
#include <memory>

#include "core/checkpoint.hpp"
#include "core/coupling.hpp"
#include "core/fluid.hpp"
#include "core/jeffery.hpp"
#include "core/io_hdf5.hpp"
#include "core/io_xdmf.hpp"
#include "core/provenance.hpp"
#include "core/scene_reader.hpp"
#include "core/rheology.hpp"
#include "core/statistics.hpp"
#include "core/stop.hpp"
#include "core/suspension.hpp"
#include "kernels/exec.hpp"

namespace lbdem {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << text;
    o.flush();
    if (!o) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--:--";
  const long t = long(s + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

namespace {

using Sample = RheologySample;

std::vector<double> sym6_row(const Sym6& a, double scale) {
  return {a[0] * scale, a[1] * scale, a[2] * scale, a[3] * scale, a[4] * scale, a[5] * scale};
}

template <class T>
int run(const Scene& sc, const LatticeUnits& u, const RunOptions& opt) {
  using clk = std::chrono::steady_clock;
  const auto t_start = clk::now();
  const std::vector<int> cpus = own_cpus();
  const CpuSample cpu0 = read_cpu_sample("/proc/stat", "/proc/self/stat", cpus);
  FluidParams p = couette_params(u.nx, u.ny, u.nz, u.tau, u.shear_rate);
  p.scheme = sc.scheme == "pull" ? Scheme::Pull : Scheme::AA;
  Fluid<T> fl(p);
  // u = gamma_dot (y - h) with the first-order non-equilibrium part of that shear.
  fl.initialise([&](int, int y, int) { return couette_state(y, u.ny, u.shear_rate); });

  std::unique_ptr<CheckpointReader> ck;
  if (!opt.restart.empty()) ck = std::make_unique<CheckpointReader>(opt.restart);
  // Particles from the scene (SI -> lattice units).
  Particles parts;
  for (const ParticleSpec& ps : sc.particles) {
    const Eigen::Vector3d axis = Eigen::Vector3d(ps.axis[0], ps.axis[1], ps.axis[2]).normalized();
    parts.add(Eigen::Vector3d(ps.center[0], ps.center[1], ps.center[2]) / u.dx,
              Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis), ps.r1 / u.dx,
              ps.r2 / u.dx, sc.particle_density / sc.density,
              ps.motion == "fixed" ? Motion::Fixed : ps.motion == "prescribed" ? Motion::Prescribed : Motion::Free);
    if (ps.motion == "prescribed") {  // SI -> lattice units, at the simulated rate (flow.speedup)
      const std::size_t i = parts.size() - 1;
      const double vs = sc.speedup * u.dt / u.dx, ws = sc.speedup * u.dt;
      parts.vx[i] = ps.velocity[0] * vs; parts.vy[i] = ps.velocity[1] * vs; parts.vz[i] = ps.velocity[2] * vs;
      parts.wx[i] = ps.angular_velocity[0] * ws; parts.wy[i] = ps.angular_velocity[1] * ws;
      parts.wz[i] = ps.angular_velocity[2] * ws;
    }
  }
  const double density_ratio = sc.particle_density / sc.density;
  fs::create_directories(opt.outdir);
  if (!sc.suspension.file.empty()) {
    add_particles(parts, read_particle_snapshot(sc.suspension.file), u, density_ratio, sc.suspension.file);
    std::printf("  particles   %zu read from %s\n", parts.size(), sc.suspension.file.c_str());
  } else if (sc.suspension.phi > 0 && !ck) {
    const PackingResult pr = pack_scene(sc, u, true);
    if (!pr.ok)
      throw SceneError(fmt::format("particles.phi = {:g}: the packer stopped at phi {:.4f} ({}); lower "
                                   "particles.phi or raise packing.max_seconds", sc.suspension.phi, pr.phi,
                                   pr.message));
    const PackingSpec sp = packing_spec(sc, u);
    const ParticleSnapshot snap = packing_snapshot(pr, sp, u);
    write_particle_snapshot((fs::path(opt.outdir) / "packing.h5").string(), snap);
    add_particles(parts, snap, u, density_ratio, "packing");
  }
  if (ck) {
    Particles restored = get_particles(*ck);
    if (!parts.size() && sc.suspension.phi > 0) parts = restored;  // packed at the first start
    if (restored.size() != parts.size())
      throw SceneError(fmt::format("--restart: the checkpoint holds {} particles, the scene {}",
                                   restored.size(), parts.size()));
    parts = restored;
  }
  // Free particles start moving with the undisturbed shear flow at their centre
  // (velocity gamma_dot (y - h), spin -gamma_dot/2 about z).
  for (std::size_t i = 0; i < parts.size() && !ck; ++i)
    if (parts.motion[i] == int(Motion::Free)) {
      parts.vx[i] = u.shear_rate * (parts.y[i] - 0.5 * u.ny);
      parts.wz[i] = -0.5 * u.shear_rate;
    }
  double phi = 0, r_star = 1;
  for (std::size_t i = 0; i < parts.size(); ++i)
    phi += 4.0 / 3.0 * M_PI * parts.r1[i] * parts.r1[i] * parts.r2[i] / (double(u.nx) * u.ny * u.nz);
  if (parts.size()) r_star = std::cbrt(parts.r1[0] * parts.r1[0] * parts.r2[0]);
  std::unique_ptr<ParticleCoupling<T>> coupling;
  std::unique_ptr<Dem> dem;
  if (parts.size() > 0) {
    coupling = std::make_unique<ParticleCoupling<T>>(fl, parts);
    coupling->set_refill(sc.refill == "extrapolated" ? ParticleCoupling<T>::Refill::Extrapolated
                                                     : ParticleCoupling<T>::Refill::Equilibrium);
    coupling->set_remap(sc.remap_interval, sc.remap_distance);
    coupling->set_stresslet_interval(u.sample_steps);  // a diagnostic: only for the samples
  }
  if (parts.size() > 0 && sc.contact.enabled) {
    const DemParams dp = dem_params(sc, u);
    dem = std::make_unique<Dem>(parts, dp);
    coupling->set_dem(dem.get());
    const double rs = r_star;
    const double m = parts.mass[0], v = u.shear_rate * rs;  // a typical approach speed
    const double Es = dp.E / (2 * (1 - dp.poisson * dp.poisson));
    const double dmax = std::pow(15 * (m / 2) * v * v / (16 * Es * std::sqrt(rs / 2)), 0.4);
    std::printf("  contacts    Hertz E = %.4g (lattice), mu = %g, c_n = %g (restitution %.3f), %d sub-step(s); "
                "contact time at gamma_dot r* ~ %.0f steps\n", dp.E, dp.friction, dp.damping,
                dem::restitution_coefficient(dp.damping, 2000), dp.substeps, 2.943 * dmax / v);
  }
  // Validation tracking: zero crossings of n_x (Jeffery), spin samples (sphere).
  std::vector<double> crossings, spins;
  double prev_nx = parts.size() ? parts.axis(0).x() : 0;
  if (sc.validation == "jeffery" && std::fabs(prev_nx) < 1e-12) crossings.push_back(0.0);

  // Restart: fluid, coupling, contacts and accumulators from the checkpoint.
  long t0 = 0;
  std::vector<Sample> samples;
  double mass0 = fl.total_mass();
  if (ck) {
    if (ck->attr("precision") != sc.precision)
      throw SceneError("--restart: the checkpoint was written with lattice.precision = " + ck->attr("precision"));
    t0 = std::stol(ck->attr("step"));
    read_populations(*ck, fl.populations(), fl.shape());
    fl.upload();
    fl.set_time(t0);
    if (coupling) {
      typename ParticleCoupling<T>::State cs;
      cs.owner = ck->ints("/coupling/owner");
      cs.prev_f = ck->doubles("/coupling/prev_f");
      cs.prev_t = ck->doubles("/coupling/prev_t");
      cs.prev_s = ck->doubles("/coupling/prev_s");
      const std::vector<int> flags = ck->ints("/coupling/flags");
      cs.have_prev = flags.at(0);
      cs.mapped = flags.at(1);
      if (flags.size() > 2) cs.since_map = flags[2];
      if (ck->has("/coupling/moved")) cs.moved = ck->doubles("/coupling/moved").at(0);
      coupling->restore(cs);
    }
    if (dem && ck->has("/dem/ij")) {
      Dem::State ds;
      ds.ij = ck->ints("/dem/ij");
      ds.hist = ck->doubles("/dem/hist");
      ds.x0 = ck->doubles("/dem/x0");
      ds.y0 = ck->doubles("/dem/y0");
      ds.z0 = ck->doubles("/dem/z0");
      dem->restore(ds);
    }
    const std::vector<double> flat = ck->doubles("/run/samples");
    constexpr std::size_t w = sizeof(Sample) / sizeof(double);
    samples.resize(flat.size() / w);
    static_assert(std::is_trivially_copyable_v<Sample> && sizeof(Sample) % sizeof(double) == 0);
    if (!samples.empty()) std::memcpy(static_cast<void*>(samples.data()), flat.data(), samples.size() * sizeof(Sample));
    crossings = ck->doubles("/run/crossings");
    spins = ck->doubles("/run/spins");
    const std::vector<double> misc = ck->doubles("/run/misc");
    prev_nx = misc.at(0);
    mass0 = misc.at(1);
    std::printf("  restart     from %s at step %ld (strain %.4g), %zu samples\n", opt.restart.c_str(), t0,
                t0 * u.shear_rate, samples.size());
    ck.reset();
  }
  static_assert(sizeof(Sample) % sizeof(double) == 0 && std::is_trivially_copyable_v<Sample>);
  double ckpt_seconds = 0;  // how long the last checkpoint took (run.max_wall_time)
  auto write_checkpoint = [&](long step) {
    const auto t_ck = clk::now();
    CheckpointWriter w((fs::path(opt.outdir) / "checkpoint.h5").string());
    w.attr("step", std::to_string(step));
    w.attr("precision", sc.precision);
    w.attr("scene_path", sc.path);
    w.attr("scene_overrides", nlohmann::json(sc.overrides).dump());
    fl.download();
    put_populations(w, fl.populations(), fl.shape());
    put_particles(w, parts);
    if (coupling) {
      const typename ParticleCoupling<T>::State cs = coupling->state();
      w.put("/coupling/owner", cs.owner);
      w.put("/coupling/prev_f", cs.prev_f);
      w.put("/coupling/prev_t", cs.prev_t);
      w.put("/coupling/prev_s", cs.prev_s);
      w.put("/coupling/flags", std::vector<int>{cs.have_prev, cs.mapped, cs.since_map});
      w.put("/coupling/moved", std::vector<double>{cs.moved});
    }
    if (dem) {
      const Dem::State ds = dem->state();
      w.put("/dem/ij", ds.ij);
      w.put("/dem/hist", ds.hist);
      w.put("/dem/x0", ds.x0);
      w.put("/dem/y0", ds.y0);
      w.put("/dem/z0", ds.z0);
    }
    w.put("/run/samples", reinterpret_cast<const double*>(samples.data()),
          samples.size() * (sizeof(Sample) / sizeof(double)));
    w.put("/run/crossings", crossings);
    w.put("/run/spins", spins);
    w.put("/run/misc", std::vector<double>{prev_nx, mass0});
    w.commit();
    ckpt_seconds = std::chrono::duration<double>(clk::now() - t_ck).count();
  };
  std::unique_ptr<XdmfSeries> xdmf;
  const long field_steps = sc.fields_interval > 0
      ? std::max(u.sample_steps, u.sample_steps * std::lround(sc.fields_interval * u.steps_per_strain / u.sample_steps))
      : 0;
  if (field_steps > 0) xdmf = std::make_unique<XdmfSeries>(opt.outdir, u.nx, u.ny, u.nz, u.dx, t0, u.dt, u.shear_rate, parts.size());
  const long ckpt_steps = sc.checkpoint_interval > 0
      ? std::max(u.sample_steps, u.sample_steps * std::lround(sc.checkpoint_interval * u.steps_per_strain / u.sample_steps))
      : 0;

  const std::string ts_final = (fs::path(opt.outdir) / "timeseries.h5").string();
  const std::string ts_part = ts_final + ".part";
  std::unique_ptr<H5Series> ts;
  if (sc.timeseries && t0 > 0) {
    if (!fs::exists(ts_part) && fs::exists(ts_final)) fs::rename(ts_final, ts_part);
    if (fs::exists(ts_part)) ts = std::make_unique<H5Series>(ts_part, samples.size());
    else std::fprintf(stderr, "warning: no time series to continue in %s; starting a new one\n", opt.outdir.c_str());
  }
  if (sc.timeseries && !ts) {
    ts = std::make_unique<H5Series>(ts_part);
    ts->attribute("scene", scene_json(sc).dump());
    ts->attribute("lattice", units_json(u).dump());
    ts->attribute("commit", build_commit());
  }

  // whether this run has the one-sweep pair at all (host AA with walls, no
  // particles; pair_fused() also asks for an even time, which the start is)
  const bool pair_sweep = !coupling && fl.pair_fused();
  if (pair_sweep)
    std::printf("  stepping    temporal blocking %s (%s)\n", sc.temporal_blocking.c_str(),
                sc.temporal_blocking == "auto" ? "two steps in one sweep or two sweeps, whichever is faster here, "
                                                 "timed every 4000 steps; the same bits either way"
                : sc.temporal_blocking == "on" ? "two steps in one sweep" : "one sweep per step");
  std::printf("  set-up      %.2f s\n", std::chrono::duration<double>(clk::now() - t_start).count());
  {
    // Other busy processes on this run's cores during the set-up: with OpenMP's
    // default spinning at barriers, sharing cores costs 2-2.6x (two demo runs at once
    // on 2 cores, perf-reports/2026-12-25-session33-memory-oversubscription.md).
    const double others = other_cpu_cores(cpu0, read_cpu_sample("/proc/stat", "/proc/self/stat", cpus),
                                          double(sysconf(_SC_CLK_TCK)));
    const int threads = omp_get_max_threads(), cores = cpus.empty() ? omp_get_num_procs() : int(cpus.size());
    // (with more threads than cores libgomp already spins less: GOMP_SPINCOUNT in its manual)
    if (threads <= cores && others > cores - threads + 0.5 && !std::getenv("GOMP_SPINCOUNT") &&
        !std::getenv("OMP_WAIT_POLICY"))
      std::printf("  warning     other processes kept %.1f of this run's %d cores busy during the set-up, and the run "
                  "has %d threads: sharing cores with OpenMP's default spinning can make it 2-3x slower. Give it "
                  "its cores, or set GOMP_SPINCOUNT=1000 (or OMP_WAIT_POLICY=passive) for runs that share them.\n",
                  others, cores, threads);
  }
  std::fflush(stdout);
  const auto t_loop = clk::now();
  const double area = double(u.nx) * u.nz;
  const double eta_lb = u.nu;  // rho0 = 1
  const long ncells = long(u.nx) * u.ny * u.nz;
  std::string status = "completed", failure;
  auto last_progress = clk::now();
  const long check = sc.check_interval + (sc.check_interval % 2);
  StepChooser chooser(StepChooser::parse(sc.temporal_blocking));
  // A stop asked for (SIGINT, SIGTERM, run.max_wall_time) takes effect at the next
  // sample step, where a checkpoint continues the run bit for bit (core/stop.hpp;
  // the handlers are installed by run_channel, before the set-up).
  std::string stop_reason;
  const double wall_limit = opt.max_wall_time >= 0 ? opt.max_wall_time : sc.max_wall_time;
  const std::string wall_name = opt.max_wall_time >= 0 ? "--max-wall-time" : "run.max_wall_time";
  long t = t0;
  for (; t < u.total_steps;) {
    // Without particles, two steps at once where the step between them has no
    // check or sample (both come at even steps): the same bits as two steps, with
    // the populations crossing memory once (Fluid::step_pair).
    if (coupling) {
      coupling->step();
      ++t;
    } else if (fl.pair_fused() && t + 2 <= u.total_steps && (t + 1) % check != 0 && (t + 1) % u.sample_steps != 0) {
      chooser.two_steps(fl);  // lattice.temporal_blocking: the pair or two single steps, the same bits
      t += 2;
    } else {
      fl.step();
      ++t;
    }
    if (sc.validation == "jeffery") {
      const double nx_now = parts.axis(0).x();
      if ((prev_nx < 0 && nx_now >= 0) || (prev_nx > 0 && nx_now <= 0))
        crossings.push_back(t - 1 + prev_nx / (prev_nx - nx_now));
      prev_nx = nx_now;
    }
    if (t % check == 0 || t == u.total_steps) {
      const Health h = fl.check_density(0.5, 1.5);
      if (!h.ok) {
        status = "unstable";
        failure = fmt::format(
            "density left [0.5, 1.5] (or is NaN) at step {} (strain {:.4g}) in cell ({}, {}, {}) "
            "= ({:.4g}, {:.4g}, {:.4g}) m; density range [{:.4g}, {:.4g}]. Likely cause: the "
            "lattice is too coarse or too fast for this tau (Ma = {:.3f}, tau = {:g}). Reduce "
            "flow.shear_rate or domain.dx, or raise fluid.tau.",
            t, t * u.shear_rate, h.x, h.y, h.z, (h.x + 0.5) * u.dx, (h.y + 0.5) * u.dx,
            (h.z + 0.5) * u.dx, h.rho_min, h.rho_max, u.mach, u.tau);
        break;
      }
    }
    if (t % u.sample_steps == 0) {
      const WallForceSum w = fl.take_wall_forces();
      Sample s{};
      s.strain = t * u.shear_rate;
      s.sigma12_wall = (w.bottom[0] - w.top[0]) / (2 * area * w.steps);
      s.sigma22_wall = (w.bottom[1] - w.top[1]) / (2 * area * w.steps);  // relative to p0 (bounce_link.hpp)
      const MomentsView m = fl.moments_view(true);  // no copy: the run holds its moments once
      // Viscous stress summed over fluid cells (cells inside particles hold no fluid).
      Sym6 fsum{};
      double mass = 0;
      const int* own = coupling ? coupling->owner().data() : nullptr;
      for (long i = 0; i < ncells; ++i) {
        mass += m.rho[i];
        if (own && own[i] >= 0) continue;
        for (int k = 0; k < 6; ++k) fsum[k] += m.sigma[k][i];
      }
      s.mass = mass;
      if (xdmf && t % field_steps == 0) {
        const double* uu[3] = {m.u[0], m.u[1], m.u[2]};
        xdmf->write(t, t * u.dt, t * u.shear_rate, m.rho, uu, own, u.dx / u.dt, parts);
      }
      rheology_sample(s, fsum, parts, dem ? &dem->contacts() : nullptr, double(ncells), r_star);
      samples.push_back(s);
      if (sc.validation == "sphere_spin" && s.strain >= sc.average_from - 1e-12)
        spins.push_back(-parts.wz[0] / (0.5 * u.shear_rate));
      if (ts) {
        const double ss = u.stress_scale();
        ts->append("/time/step", {double(t)});
        ts->append("/time/strain", {s.strain});
        ts->append("/wall/force_bottom_N", {w.bottom[0] / w.steps * u.force_scale(),
                                            w.bottom[1] / w.steps * u.force_scale(),
                                            w.bottom[2] / w.steps * u.force_scale()});
        ts->append("/wall/force_top_N", {w.top[0] / w.steps * u.force_scale(),
                                         w.top[1] / w.steps * u.force_scale(),
                                         w.top[2] / w.steps * u.force_scale()});
        ts->append("/stress/sigma12_wall_Pa", {s.sigma12_wall * ss});
        ts->append("/stress/sigma22_wall_Pa", {s.sigma22_wall * ss});
        ts->append("/stress/sigma_volume_Pa", sym6_row(s.total, ss));
        ts->append("/stress/sigma_fluid_Pa", sym6_row(s.fluid, ss));
        ts->append("/stress/sigma_particle_Pa", sym6_row(s.particle, ss));
        ts->append("/stress/sigma_contact_Pa", sym6_row(s.contact, ss));
        ts->append("/orientation/order_tensor", sym6_row(s.order, 1.0));
        ts->append("/eta_r", {s.sigma12_wall / (eta_lb * u.shear_rate)});
        ts->append("/mass_relative_change", {mass / mass0 - 1});
        if (parts.size() > 0) {
          const double vs = u.dx / u.dt, fs_ = u.force_scale();
          std::vector<double> pos, quat, vel, om, frc, trq;
          for (std::size_t i = 0; i < parts.size(); ++i) {
            pos.insert(pos.end(), {parts.x[i] * u.dx, parts.y[i] * u.dx, parts.z[i] * u.dx});
            quat.insert(quat.end(), {parts.qw[i], parts.qx[i], parts.qy[i], parts.qz[i]});
            vel.insert(vel.end(), {parts.vx[i] * vs, parts.vy[i] * vs, parts.vz[i] * vs});
            om.insert(om.end(), {parts.wx[i] / u.dt, parts.wy[i] / u.dt, parts.wz[i] / u.dt});
            frc.insert(frc.end(), {parts.fx[i] * fs_, parts.fy[i] * fs_, parts.fz[i] * fs_});
            trq.insert(trq.end(), {parts.tx[i] * fs_ * u.dx, parts.ty[i] * fs_ * u.dx, parts.tz[i] * fs_ * u.dx});
          }
          ts->append("/particles/position_m", pos);
          ts->append("/particles/quaternion_wxyz", quat);
          ts->append("/particles/velocity_m_s", vel);
          ts->append("/particles/angular_velocity_1_s", om);
          ts->append("/particles/force_N", frc);
          ts->append("/particles/torque_Nm", trq);
          if (dem) {
            ts->append("/contacts/count", {double(dem->contacts().size())});
            ts->append("/contacts/R_c", {s.R_c});
            ts->append("/contacts/R_d", {s.R_d});
            ts->append("/contacts/wall_contacts", {s.wall_contacts});
          }
        }
        ts->flush();
      }
      if (ckpt_steps > 0 && t % ckpt_steps == 0 && t < u.total_steps) write_checkpoint(t);
    }
    const auto now = clk::now();
    if (stop_reason.empty()) {
      const double wall = std::chrono::duration<double>(now - t_start).count();
      if (const int sig = stop_signal()) {
        stop_reason = signal_name(sig);
      } else if (wall_limit > 0 && t % u.sample_steps == 0 && t > t0 && t < u.total_steps) {
        // the last sample step before the limit: stop here if the next one (at this
        // run's step rate, plus the time the final checkpoint and summary take, about
        // as long as the last checkpoint) would end past it
        const double per_step = std::chrono::duration<double>(now - t_loop).count() / double(t - t0);
        if (wall + per_step * double(u.sample_steps) + 2.0 * ckpt_seconds >= wall_limit)
          stop_reason = fmt::format("{} = {:g} s", wall_name, wall_limit);
      } else if (wall_limit > 0 && wall >= wall_limit) {  // past it already (a slow step or set-up)
        stop_reason = fmt::format("{} = {:g} s", wall_name, wall_limit);
      }
      if (!stop_reason.empty() && t < u.total_steps) {
        const long at = std::min(u.total_steps, (t + u.sample_steps - 1) / u.sample_steps * u.sample_steps);
        std::printf("  stop        asked for by %s at step %ld: stopping at step %ld (strain %.4g) with a checkpoint%s\n",
                    stop_reason.c_str(), t, at, at * u.shear_rate,
                    stop_signal() ? " (SIGINT or SIGTERM again ends the run at once)" : "");
        std::fflush(stdout);
      }
    }
    if (!stop_reason.empty() && t % u.sample_steps == 0 && t < u.total_steps) {
      status = "stopped";
      break;
    }
    if (sc.progress_interval > 0 &&
        std::chrono::duration<double>(now - last_progress).count() >= sc.progress_interval) {
      last_progress = now;
      const double el = std::chrono::duration<double>(now - t_loop).count();
      const std::string eta_r = samples.empty() ? std::string("-") :
          fmt::format("{:.6f}", samples.back().sigma12_wall / (eta_lb * u.shear_rate));
      std::printf("  step %ld/%ld (%4.1f%%)  strain %.3f/%.3f  eta_r %s  %.1f MLUPS  elapsed %s  ETA %s\n",
                  t, u.total_steps, 100.0 * t / u.total_steps, t * u.shear_rate, sc.strain, eta_r.c_str(),
                  double(ncells) * (t - t0) / el / 1e6, hms(el).c_str(),
                  hms(el / std::max(1L, t - t0) * (u.total_steps - t)).c_str());
      std::fflush(stdout);
    }
  }
  const double seconds = std::chrono::duration<double>(clk::now() - t_start).count();
  const double loop_seconds = std::chrono::duration<double>(clk::now() - t_loop).count();
  if (ts) {
    ts->close();
    fs::rename(ts_part, ts_final);
  }

  // Time averages over the strain window, each with a block-average error.
  const double eg = eta_lb * u.shear_rate;  // eta_f gamma_dot
  std::vector<double> e_wall, e_vol, s12, s22, n1, n2, ep, rd, rc, ord[6];
  for (const Sample& s : samples)
    if (s.strain >= sc.average_from - 1e-12) {
      e_wall.push_back(s.sigma12_wall / eg);
      e_vol.push_back(s.total[3] / eg);
      s12.push_back(s.sigma12_wall * u.stress_scale());
      s22.push_back(s.sigma22_wall * u.stress_scale());
      n1.push_back((s.total[0] - s.total[1]) / eg);
      n2.push_back((s.total[1] - s.total[2]) / eg);
      ep.push_back(s.contact[3] / eg);
      if (std::isfinite(s.R_d)) rd.push_back(s.R_d);
      rc.push_back(s.R_c);
      for (int k = 0; k < 6; ++k) ord[k].push_back(s.order[k]);
    }
  const Estimate ew = block_average(e_wall), ef = block_average(e_vol), es = block_average(s12),
                 e22 = block_average(s22), en1 = block_average(n1), en2 = block_average(n2),
                 eep = block_average(ep), erd = block_average(rd), erc = block_average(rc);
  const exec::Placement pl = exec::probe_placement();
  json j;
  j["status"] = status;
  if (!failure.empty()) j["failure"] = failure;
  if (status == "stopped") j["stop_reason"] = stop_reason;
  j["eta_r"] = ew.mean;
  j["eta_r_err"] = ew.err;
  j["eta_r_wall"] = ew.mean;
  j["eta_r_wall_err"] = ew.err;
  j["eta_r_volume"] = ef.mean;
  j["eta_r_volume_err"] = ef.err;
  // N1* = (S11 - S22)/(eta_r eta_f gamma_dot), N2* likewise (volume route, eta_r from the walls).
  j["N1"] = en1.mean / ew.mean;
  j["N1_err"] = en1.err / std::fabs(ew.mean);
  j["N2"] = en2.mean / ew.mean;
  j["N2_err"] = en2.err / std::fabs(ew.mean);
  j["eta_p_fraction"] = eep.mean / ew.mean;
  j["eta_p_fraction_err"] = eep.err / std::fabs(ew.mean);
  j["R_d"] = rd.empty() ? json(nullptr) : json(erd.mean);
  j["R_d_err"] = rd.empty() ? json(nullptr) : json(erd.err);
  j["R_c"] = erc.mean;
  j["R_c_err"] = erc.err;
  {
    std::vector<double> tr;
    for (const Sample& s : samples)
      if (s.strain >= sc.average_from - 1e-12) tr.push_back(s.contact[0] + s.contact[1] + s.contact[2]);
    j["contact_stress_trace"] = block_average(tr).mean * u.stress_scale();  // Pa; < 0 for repulsive contacts
  }
  {
    json o = json::array();
    for (int k = 0; k < 6; ++k) o.push_back(block_average(ord[k]).mean);
    j["order_tensor"] = o;  // <n n>: 11, 22, 33, 12, 13, 23
  }
  j["phi"] = phi;
  j["alpha"] = parts.size() ? parts.r2[0] / parts.r1[0] : 0.0;
  j["wall_shear_stress_Pa"] = es.mean;
  j["wall_shear_stress_Pa_err"] = es.err;
  j["sigma22_wall_Pa"] = e22.mean;
  j["strain_window"] = {sc.average_from, t * u.shear_rate};
  j["n_samples"] = ew.n;
  j["mass_relative_change"] = samples.empty() ? 0.0 : samples.back().mass / mass0 - 1;
  j["steps"] = t;
  if (coupling) {
    j["remaps"] = coupling->remaps();
    const auto& tm = coupling->timings();  // seconds per phase of the coupled steps
    j["coupling_seconds"] = {{"map", tm.map},       {"cover_uncover", tm.changes}, {"links", tm.links},
                             {"fluid_fused", tm.fluid}, {"post_links", tm.post},  {"reduce", tm.reduce},
                             {"solid", tm.solid}};
    // the link lists after the last map (their size sets the coupling's cost)
    j["coupling_links"] = {{"links", coupling->links()}, {"boundary_entries", coupling->boundary_entries()},
                           {"slots", coupling->slots()}, {"relayouts", coupling->relayouts()},
                           {"rows_rebuilt_last_map", coupling->rows_rebuilt()}};
  }
  if (!coupling)
    j["temporal_blocking"] = {{"mode", sc.temporal_blocking}, {"available", pair_sweep},
                              {"pair_steps", chooser.pair_steps()},
                              {"single_steps", chooser.single_steps()}, {"trials", chooser.trials()},
                              {"last_single_over_pair", chooser.last_ratio()}};
  j["seconds"] = seconds;
  j["mlups"] = double(ncells) * (t - t0) / loop_seconds / 1e6;  // time loop only (set-up excluded)
  if (t0 > 0) j["restarted_from_step"] = t0;
  {
    // Checksum of the final state (populations, particle positions and orientations):
    // equal checksums mean bitwise-equal runs.
    // Interior cells only: ghost and padding slots hold scratch that may depend on
    // the thread partition.
    fl.download();
    const Shape& sh = fl.shape();
    std::uint64_t h = 1469598103934665603ULL;
    for (int q = 0; q < d3q15::Q; ++q)
      for (int z = 0; z < sh.nz; ++z)
        for (int y = 0; y < sh.ny; ++y)
          h = fnv1a(fl.populations() + long(q) * sh.cells + sh.idx(0, y, z), sizeof(T) * sh.nx, h);
    for (const auto* v : {&parts.x, &parts.y, &parts.z, &parts.qw, &parts.qx, &parts.qy, &parts.qz, &parts.vx})
      h = fnv1a(v->data(), v->size() * sizeof(double), h);
    j["state_checksum"] = fmt::format("{:016x}", h);
  }
  j["n_particles"] = parts.size();
  if (!sc.validation.empty()) {
    double measured = NAN, reference = NAN;
    std::string what;
    if (sc.validation == "jeffery") {
      const double re = parts.r2[0] / parts.r1[0];
      reference = jeffery::period(re);
      what = "Jeffery period T*gamma_dot from zero crossings of n_x (half periods)";
      if (crossings.size() >= 2)
        measured = 2 * (crossings.back() - crossings.front()) / double(crossings.size() - 1) * u.shear_rate;
    } else {
      reference = 1.0;
      what = "spin -Omega_z / (gamma_dot / 2) averaged over the strain window";
      if (!spins.empty()) measured = block_average(spins).mean;
    }
    j["validation"] = {{"kind", sc.validation}, {"quantity", what}, {"measured", measured},
                       {"reference", reference}, {"rel_error", measured / reference - 1}};
    std::printf("validation %s: measured %.5f, reference %.5f, relative error %+.4f\n",
                sc.validation.c_str(), measured, reference, measured / reference - 1);
  }
  j["scene"] = scene_json(sc);
  j["lattice"] = units_json(u);
  j["provenance"] = {{"commit", build_commit()}, {"compiler", build_compiler()},
                     {"flags", build_flags()}, {"threads", omp_get_max_threads()},
                     {"kernels_on", pl.on_device ? "device" : "host"}, {"seed", sc.seed}};
  // lets a longer run continue (only on a sample step: the wall sums are then empty)
  // (a stopped run always writes one: that is what it stopped for)
  if (((status == "completed" && sc.checkpoint_interval > 0) || status == "stopped") && t % u.sample_steps == 0)
    write_checkpoint(t);
  write_file_atomic((fs::path(opt.outdir) / "summary.json").string(), j.dump(2) + "\n");

  if (status == "stopped") {
    std::printf("stopped: %ld of %ld steps (strain %.4g of %.4g) in %s, by %s; checkpoint and summary written.\n"
                "  continue with: lbdem run --restart %s\n",
                t, u.total_steps, t * u.shear_rate, sc.strain, hms(seconds).c_str(), stop_reason.c_str(),
                opt.outdir.c_str());
    return kExitStopped;
  }
  if (status != "completed") {
    std::fprintf(stderr, "error: simulation unstable: %s\n", failure.c_str());
    return 3;
  }
  std::printf("done: %ld steps in %s (%.1f MLUPS); eta_r = %.9f +- %.2g (wall), %.9f (volume)\n", t,
              hms(seconds).c_str(), double(ncells) * (t - t0) / loop_seconds / 1e6, ew.mean, ew.err, ef.mean);
  if (pair_sweep && chooser.mode() == StepChooser::Mode::Auto && chooser.trials() > 0)
    std::printf("  temporal blocking: %ld steps in pairs, %ld single; last trial: pair %.2fx the single steps\n",
                chooser.pair_steps(), chooser.single_steps(), chooser.last_ratio());
  if (coupling) {
    const auto& tm = coupling->timings();
    const double other = loop_seconds - (tm.map + tm.changes + tm.links + tm.fluid + tm.post + tm.reduce + tm.solid);
    std::printf("      time: fluid + fused links %.1f s, map %.1f s, cover/uncover %.1f s, link build %.1f s, "
                "boundary-plane links %.1f s, sums %.1f s, solid (DEM) %.1f s, other (sampling, output) %.1f s\n",
                tm.fluid, tm.map, tm.changes, tm.links, tm.post, tm.reduce, tm.solid, other);
  }
  if (parts.size())
    std::printf("      phi %.4f, N1* %.4f +- %.2g, N2* %.4f +- %.2g, contact share %.4f, R_c %.3f, R_d %s\n", phi,
                en1.mean / ew.mean, en1.err / std::fabs(ew.mean), en2.mean / ew.mean, en2.err / std::fabs(ew.mean),
                eep.mean / ew.mean, erc.mean, rd.empty() ? "-" : fmt::format("{:.4f}", erd.mean).c_str());
  return 0;
}

}  // namespace

double run_memory_bytes(const Scene& sc, const LatticeUnits& u) {
  const int bytes = sc.precision == "float" ? 4 : 8;
  const Shape sh = make_shape(u.nx, u.ny, u.nz, 64 / bytes);
  const double grids = sc.scheme == "pull" ? 2 : 1;
  const double cells = double(u.nx) * u.ny * u.nz;
  const bool particles = !sc.particles.empty() || !sc.suspension.file.empty() || sc.suspension.phi > 0;
  constexpr double kBase = 32.0 * 1024 * 1024;  // the process itself (libraries, HDF5): 38 MB peak on a 24 k-cell grid
  // Fluid::initialise: natural-order values of 16 planes at a time (pull: and the planes on either side)
  const double start_cells = double(u.nx) * u.ny * (std::min(u.nz, 16) + (sc.scheme == "pull" ? 2 : 0));
  return kBase + 1.05 * (grids * double(sh.size()) * bytes + cells * (80.0 + (particles ? 64.0 : 0.0)) +
                         start_cells * 120.0);
}

namespace {
// A number from a file (the first token); -1 where it cannot be read ("max": -1).
double read_number(const std::string& path) {
  std::ifstream in(path);
  std::string t;
  if (!(in >> t)) return -1;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  return end && *end == 0 ? v : -1;
}
// A key's value in a cgroup memory.stat file (-1: not there).
double stat_value(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string k;
  double v = 0;
  while (in >> k >> v)
    if (k == key) return v;
  return -1;
}
}  // namespace

double cgroup_memory_left(const std::string& proc_cgroup, const std::string& root) {
  std::ifstream in(proc_cgroup);
  std::string line, v2, v1;
  while (std::getline(in, line)) {
    if (line.rfind("0::", 0) == 0) v2 = line.substr(3);
    const std::size_t m = line.find(":memory:");
    if (m != std::string::npos) v1 = line.substr(m + 8);
  }
  double left = -1;
  auto consider = [&](const std::string& dir, const char* limit_file, const char* usage_file, const char* cache_key) {
    const double lim = read_number(dir + "/" + limit_file);
    double use = read_number(dir + "/" + usage_file);
    if (!(lim > 0 && lim < 1e18 && use >= 0)) return;
    const double cache = stat_value(dir + "/memory.stat", cache_key);
    if (cache > 0) use = std::max(0.0, use - cache);
    left = left < 0 ? lim - use : std::min(left, lim - use);
  };
  for (const std::string& d : {root + v2, root})
    consider(d, "memory.max", "memory.current", "file");
  for (const std::string& d : {root + "/memory" + v1, root + "/memory"})
    consider(d, "memory.limit_in_bytes", "memory.usage_in_bytes", "total_cache");
  return left;
}

CpuSample read_cpu_sample(const std::string& stat, const std::string& self_stat, const std::vector<int>& cpus) {
  CpuSample c;
  c.wall = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  {
    std::ifstream in(stat);
    std::string line;
    double busy = 0;
    bool any = false;
    while (std::getline(in, line)) {
      if (line.rfind("cpu", 0) != 0 || line.size() < 4 || !std::isdigit(static_cast<unsigned char>(line[3]))) continue;
      const int id = std::atoi(line.c_str() + 3);
      if (!cpus.empty() && std::find(cpus.begin(), cpus.end(), id) == cpus.end()) continue;
      std::istringstream f(line.substr(line.find(' ')));
      double user = 0, nice = 0, sys = 0, idle = 0, iowait = 0, irq = 0, softirq = 0;
      if (!(f >> user >> nice >> sys >> idle >> iowait >> irq >> softirq)) continue;
      busy += user + nice + sys + irq + softirq;
      any = true;
    }
    if (any) c.busy = busy;
  }
  {
    std::ifstream in(self_stat);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t close = text.rfind(')');  // the command name may hold spaces
    if (close != std::string::npos) {
      std::istringstream f(text.substr(close + 1));
      std::string field;
      double utime = -1, stime = -1;
      for (int k = 3; f >> field; ++k) {  // field 3 is the state; utime is 14, stime 15
        if (k == 14) utime = std::atof(field.c_str());
        if (k == 15) { stime = std::atof(field.c_str()); break; }
      }
      if (utime >= 0 && stime >= 0) c.self = utime + stime;
    }
  }
  return c;
}

std::vector<int> own_cpus() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0)
    for (int i = 0; i < CPU_SETSIZE; ++i)
      if (CPU_ISSET(i, &set)) cpus.push_back(i);
  return cpus;
}

double other_cpu_cores(const CpuSample& a, const CpuSample& b, double ticks_per_second) {
  const double dt = b.wall - a.wall;
  if (a.busy < 0 || b.busy < 0 || a.self < 0 || b.self < 0 || !(dt >= 0.05) || !(ticks_per_second > 0)) return -1;
  return std::max(0.0, (b.busy - a.busy) - (b.self - a.self)) / (ticks_per_second * dt);
}

double available_memory_bytes() {
  if (const char* v = std::getenv("LBDEM_MEMORY_AVAILABLE")) {  // bytes, or with a K, M or G suffix
    char* end = nullptr;
    double b = std::strtod(v, &end);
    if (end && (*end == 'K' || *end == 'k')) b *= 1024.0;
    else if (end && (*end == 'M' || *end == 'm')) b *= 1024.0 * 1024.0;
    else if (end && (*end == 'G' || *end == 'g')) b *= kGiB;
    if (b > 0) return b;
  }
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double kb = 0, have = 0;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") {
      have = kb * 1024.0;
      break;
    }
  const double cg = cgroup_memory_left("/proc/self/cgroup", "/sys/fs/cgroup");
  if (cg > 0 && (have <= 0 || cg < have)) have = cg;
  return have;
}

bool memory_check_enabled() {
  const char* v = std::getenv("LBDEM_MEMORY_CHECK");
  return !(v && std::string(v) == "0");
}

void check_run_memory(const Scene& sc, const LatticeUnits& u) {
  const double need = run_memory_bytes(sc, u), have = available_memory_bytes();
  if (!memory_check_enabled() || have <= 0 || need <= have) return;
  // the memory grows as dx^-3 (the cell count); the smallest dx that fits, rounded up
  const double dx_min = sc.dx * std::cbrt(need / have) * 1.01;
  throw SceneError(fmt::format(
      "domain.dx = {:g} m gives {} x {} x {} cells, which need about {:.3g} GiB with lattice.precision = \"{}\"; "
      "{:.3g} GiB of memory is available; allowed range: domain.dx >= {:.3g} m at this domain.length ({}"
      "LBDEM_MEMORY_CHECK=0 runs anyway)",
      sc.dx, u.nx, u.ny, u.nz, need / kGiB, sc.precision, have / kGiB, dx_min,
      sc.precision == "float" ? "" : "or lattice.precision = \"float\"; "));
}

int check_channel(const Scene& sc) {
  const LatticeUnits u = lattice_units(sc);  // throws SceneError (exit 2) like a run would
  std::printf("%s", describe_units(sc, u).c_str());
  const int bytes = sc.precision == "float" ? 4 : 8;
  const Shape sh = make_shape(u.nx, u.ny, u.nz, 64 / bytes);
  const double grids = sc.scheme == "pull" ? 2 : 1;
  std::printf("  memory      populations %.1f MiB (%s of %ld padded cells x 15 x %d bytes)\n",
              grids * double(sh.size()) * bytes / (1024.0 * 1024.0), grids > 1 ? "two grids" : "one grid",
              sh.cells, bytes);
  const double have = available_memory_bytes();
  std::printf("  memory      about %.2f GiB in all at its peak (%s)\n", run_memory_bytes(sc, u) / kGiB,
              have > 0 ? fmt::format("{:.1f} GiB available", have / kGiB).c_str()
                       : "available memory unknown");
  check_run_memory(sc, u);
  if (!sc.particles.empty()) {
    int n_free = 0, n_fixed = 0, n_pres = 0;
    for (const ParticleSpec& ps : sc.particles)
      (ps.motion == "fixed" ? n_fixed : ps.motion == "prescribed" ? n_pres : n_free)++;
    std::printf("  bodies      %zu listed: %d free, %d fixed, %d prescribed\n", sc.particles.size(), n_free,
                n_fixed, n_pres);
  } else if (!sc.suspension.file.empty()) {
    std::printf("  bodies      read from %s at start\n", sc.suspension.file.c_str());
  } else if (sc.suspension.phi > 0) {
    std::printf("  bodies      %ld spheroids (r1 %.3g m, r2 %.3g m) packed at start to phi %.3f (seed %llu)\n",
                sc.suspension.count, sc.suspension.r1, sc.suspension.r2, sc.suspension.phi,
                static_cast<unsigned long long>(sc.seed));
  }
  std::printf("scene OK: nothing was run or written\n");
  return 0;
}

int run_channel(const Scene& sc, const RunOptions& opt) {
  install_stop_handlers();  // a signal during the set-up (packing) stops the run at its first sample step
  const int threads = opt.threads > 0 ? opt.threads : sc.threads;
  if (threads > 0) omp_set_num_threads(threads);
  const LatticeUnits u = lattice_units(sc);
  check_run_memory(sc, u);  // before anything is allocated or written
  std::printf("%s", describe_units(sc, u).c_str());
  const exec::Placement pl = exec::probe_placement();
  std::printf("  kernels     run on the %s (%s build, %d device(s) visible), %d OpenMP threads\n",
              pl.on_device ? "device" : "host", pl.offload_build ? "offload" : "host-only",
              pl.num_devices, omp_get_max_threads());
  std::printf("  output      %s\n", opt.outdir.c_str());
  std::fflush(stdout);
  return sc.precision == "float" ? run<float>(sc, u, opt) : run<double>(sc, u, opt);
}

}  // namespace lbdem
