// Accuracy-versus-cost harness (issue 6): runs the reference problems under the
// knobs that trade accuracy for speed, one knob at a time around a base setting,
// and records wall time, MLUPS and the error of each setting.
//
//   problems  jeffery     Jeffery period of a free alpha = 0.4 spheroid in the
//                         J1 channel (scenes/validation/jeffery_alpha04.toml),
//                         reference 2 pi (r_e + 1/r_e) (physics.md 4, J1)
//             drag        L4 drag coefficient of a sphere in a simple cubic array,
//                         chi = 0.5, reference Sangani & Acrivos (physics.md 4, L4)
//             suspension  eta_r of 14 spheres (phi = 0.204) sheared in a small
//                         channel (scenes/accuracy/suspension_phi02.toml); no
//                         closed form: reference is the finest setting of the knob
//   knobs     rstar (particle resolution, cells), speedup (lattice shear rate over
//             the paper's, Re_p = 0.0136 x speedup), tau, precision, refill,
//             substeps (DEM), sample (sampling interval, strain), remap (steps between
//             particle maps, coupling.remap_interval), preset (run.preset)
//
// Each case runs once; its result is kept in OUT/cases/<id>/ (summary.json for
// channel runs, result.json for drag), so an interrupted harness resumes.
// Output: OUT/accuracy.csv; scripts/plot_accuracy.py draws error against time
// with the Pareto front.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/channel_run.hpp"
#include "core/drag_array.hpp"
#include "core/jeffery.hpp"
#include "core/scene.hpp"
#include "core/scene_reader.hpp"
#include "core/suspension.hpp"

namespace fs = std::filesystem;
using namespace lbdem;

namespace {

struct Setting {
  double rstar = 6, speedup = 5, tau = 1;
  std::string precision = "double", refill = "equilibrium";
  int substeps = 1;
  double sample = 0.05;
  int remap = 2;        // coupling.remap_interval
  bool preset = false;  // run.preset = "fast" (its own knob values)
  std::string id(const std::string& problem) const {
    if (preset) return fmt::format("{}_preset_fast_r{:g}", problem, rstar);
    return fmt::format("{}_r{:g}_s{:g}_tau{:g}_{}_{}_n{}_dt{:g}{}", problem, rstar, speedup, tau, precision,
                       refill, substeps, sample, remap == 2 ? "" : fmt::format("_m{}", remap));
  }
};

struct Case {
  std::string problem, knob, value;
  Setting s;
};

struct Result {
  bool ok = false;
  double measured = NAN, measured_err = 0, seconds = NAN, mlups = NAN, rep = NAN, mach = NAN;
  long cells = 0, steps = 0;
  std::string status;
};

// --- problem set-ups -------------------------------------------------------------

// Jeffery: r1 = 5 um, r2 = 2 um (r* = 3.684 um); the J1 channel 32 x 32 x 24 um,
// lengths rounded to whole cells at the chosen resolution.
std::vector<std::string> jeffery_overrides(const Setting& s) {
  const double rstar_phys = std::cbrt(5e-6 * 5e-6 * 2e-6);
  const double dx = rstar_phys / s.rstar;
  const double L[3] = {32e-6, 32e-6, 24e-6};
  std::vector<std::string> o;
  o.push_back(fmt::format("domain.dx={:.17g}", dx));
  o.push_back(fmt::format("domain.length=[{:.17g}, {:.17g}, {:.17g}]", std::round(L[0] / dx) * dx,
                          std::round(L[1] / dx) * dx, std::round(L[2] / dx) * dx));
  o.push_back("run.strain=9.8");  // the half period T/2 = 9.11 with margin
  return o;
}

// Suspension: spheres r = 3.74 um in a channel 8r x 6r x 6r (commensurate with
// dx = r / r*, so every resolution holds the same physical box and packing).
std::vector<std::string> suspension_overrides(const Setting& s, const std::string& packing) {
  const double r = 3.74e-6, dx = r / s.rstar;
  std::vector<std::string> o;
  o.push_back(fmt::format("domain.dx={:.17g}", dx));
  o.push_back(fmt::format("domain.length=[{:.17g}, {:.17g}, {:.17g}]", 8 * r, 6 * r, 6 * r));
  if (!packing.empty()) {
    o.push_back("particles.phi=0");
    o.push_back(fmt::format("particles.file=\"{}\"", packing));
  }
  return o;
}

void knob_overrides(const Setting& s, std::vector<std::string>& o) {
  o.push_back("run.progress_interval=0");
  o.push_back("run.checkpoint_interval=0");
  if (s.preset) {
    o.push_back("run.preset=\"fast\"");
    return;
  }
  o.push_back(fmt::format("flow.speedup={:g}", s.speedup));
  o.push_back(fmt::format("fluid.tau={:g}", s.tau));
  o.push_back(fmt::format("lattice.precision=\"{}\"", s.precision));
  o.push_back(fmt::format("coupling.refill=\"{}\"", s.refill));
  o.push_back(fmt::format("contact.substeps={}", s.substeps));
  o.push_back(fmt::format("run.sample_interval={:g}", s.sample));
  o.push_back(fmt::format("coupling.remap_interval={}", s.remap));
}

Result read_summary(const fs::path& dir, bool validation) {
  Result r;
  std::ifstream in(dir / "summary.json");
  if (!in) return r;
  const nlohmann::json j = nlohmann::json::parse(in);
  r.status = j.value("status", "");
  r.ok = r.status == "completed";
  r.seconds = j.value("seconds", NAN);
  r.mlups = j.value("mlups", NAN);
  r.steps = j.value("steps", 0L);
  const auto& lat = j["lattice"];
  r.cells = lat.value("nx", 0L) * lat.value("ny", 0L) * lat.value("nz", 0L);
  r.mach = lat.value("mach", NAN);
  if (validation) {
    if (j.contains("validation") && j["validation"]["measured"].is_number())
      r.measured = j["validation"]["measured"].get<double>();
  } else {
    r.measured = j.value("eta_r", NAN);
    r.measured_err = j.value("eta_r_err", 0.0);
  }
  return r;
}

Result run_channel_case(const std::string& scene, std::vector<std::string> o, const fs::path& dir,
                        int threads, bool validation) {
  Scene sc = load_scene(scene, o);
  const double rs = particle_rstar(sc);
  Result r = read_summary(dir, validation);
  if (!r.ok) {  // not finished in an earlier run of the harness
    fs::create_directories(dir);
    RunOptions opt;
    opt.outdir = dir.string();
    opt.threads = threads;
    run_channel(sc, opt);
    r = read_summary(dir, validation);
  }
  r.rep = sc.shear_rate * rs * rs / sc.viscosity;
  return r;
}

// Drag: a = r* cells, L = 4a (chi = 0.5). The body force sets the flow speed; the
// "speedup" knob scales it (the base force gives Re = u a / nu ~ 1e-3).
Result run_drag_case(const Setting& s, const fs::path& dir, int threads) {
  Result r;
  {
    std::ifstream in(dir / "result.json");
    if (in) {
      const nlohmann::json j = nlohmann::json::parse(in);
      r.ok = true;
      r.measured = j["K"]; r.seconds = j["seconds"]; r.mlups = j["mlups"]; r.cells = j["cells"];
      r.steps = j["steps"]; r.rep = j["Re"]; r.mach = j["mach"];
      return r;
    }
  }
  fs::create_directories(dir);
  if (threads > 0) omp_set_num_threads(threads);
  const int L = int(std::lround(4 * s.rstar));
  const double a = L / 4.0;
  const double nu = (s.tau - 0.5) / 3;
  // Base: u ~ g L^2 / nu scale; keep the base flow speed independent of L and tau:
  // g = 2e-6 at L = 32, tau = 1 (the unit test), scaled by nu / L^2.
  const double g = 2e-6 * (nu / (1.0 / 6)) * (32.0 * 32.0) / (double(L) * L) * s.speedup;
  const auto t0 = std::chrono::steady_clock::now();
  ArrayResult a_r = s.precision == "float" ? sphere_in_array<float>(L, a, s.tau, false, g, 0, 400000)
                                           : sphere_in_array<double>(L, a, s.tau, false, g, 0, 400000);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ok = true;
  r.measured = a_r.K;
  r.seconds = sec;
  r.cells = a_r.cells;
  r.steps = a_r.steps;
  r.mlups = double(a_r.cells) * a_r.steps / sec / 1e6;
  r.rep = a_r.mean_speed * 2 * a / nu;  // array Reynolds number u d / nu
  r.mach = a_r.mean_speed * std::sqrt(3.0);
  nlohmann::json j = {{"K", r.measured}, {"seconds", sec}, {"mlups", r.mlups}, {"cells", r.cells},
                      {"steps", r.steps}, {"Re", r.rep}, {"mach", r.mach}, {"force_balance", a_r.force_balance}};
  write_file_atomic((dir / "result.json").string(), j.dump(2) + "\n");
  return r;
}

// --- the case list -----------------------------------------------------------------

std::vector<Case> make_cases(const std::string& problem, bool full) {
  std::vector<Case> c;
  Setting base;
  if (problem == "jeffery") base.rstar = 5.89;  // r1 = 8 cells
  if (problem == "drag") { base.rstar = 6; base.speedup = 1; }
  auto add = [&](const std::string& knob, const std::string& value, Setting s) {
    c.push_back({problem, knob, value, s});
  };
  // resolution
  std::vector<double> rs = problem == "jeffery" ? std::vector<double>{3.68, 5.89, 7.37}
                                                : std::vector<double>{4, 6, 7.5, 10};
  if (problem == "jeffery" && full) rs.push_back(10.0);
  for (double r : rs) { Setting s = base; s.rstar = r; add("rstar", fmt::format("{:g}", r), s); }
  // lattice speed (drag: body force factor)
  for (double v : {1.0, 2.0, 5.0, 10.0, 20.0}) { Setting s = base; s.speedup = v; add("speedup", fmt::format("{:g}", v), s); }
  for (double v : {0.6, 0.8, 1.0, 1.5, 2.0}) { Setting s = base; s.tau = v; add("tau", fmt::format("{:g}", v), s); }
  for (const char* v : {"double", "float"}) { Setting s = base; s.precision = v; add("precision", v, s); }
  if (problem != "drag") {
    for (const char* v : {"equilibrium", "extrapolated"}) { Setting s = base; s.refill = v; add("refill", v, s); }
  }
  if (problem != "drag") {
    for (int v : {2, 4, 10, 20}) { Setting s = base; s.remap = v; add("remap", fmt::format("{}", v), s); }
  }
  if (problem == "suspension") {
    for (int v : {1, 2, 5}) { Setting s = base; s.substeps = v; add("substeps", fmt::format("{}", v), s); }
    for (double v : {0.01, 0.05, 0.2}) { Setting s = base; s.sample = v; add("sample", fmt::format("{:g}", v), s); }
  }
  if (problem == "suspension") {  // the paper's setting at the paper's resolution (reference of the preset)
    Setting s = base; s.rstar = 7.5; s.speedup = 1; add("paper", "r7.5_s1", s);
  }
  if (problem != "drag") {  // the fast preset at the base resolution and at the paper's
    for (double r : {base.rstar, problem == "jeffery" ? 7.37 : 7.5}) {
      Setting s = base; s.preset = true; s.rstar = r; add("preset", fmt::format("fast_r{:g}", r), s);
    }
  }
  return c;
}

// The finest setting of each knob (the error of a case is measured against it,
// other knobs at the base): largest r*, the paper's rate, the paper's tau = 1,
// double, the extrapolated refill, most sub-steps, densest sampling. The preset
// compares against the finest-resolution case at the paper's rate... which is
// not run (too expensive); it uses the case at its own r* with speedup 1 (the
// "paper" case for the suspension at r* = 7.5; Jeffery there has only its ODE).
bool is_finest(const Case& c, const std::vector<Case>& all) {
  if (c.knob == "rstar") {
    double m = 0;
    for (const Case& o : all)
      if (o.knob == "rstar" && o.problem == c.problem) m = std::max(m, o.s.rstar);
    return c.s.rstar == m;
  }
  if (c.knob == "speedup") return c.s.speedup == 1;
  if (c.knob == "tau") return c.s.tau == 1;
  if (c.knob == "precision") return c.s.precision == "double";
  if (c.knob == "refill") return c.s.refill == "extrapolated";
  if (c.knob == "substeps") return c.s.substeps == 5;
  if (c.knob == "sample") return c.s.sample == 0.01;
  if (c.knob == "remap") return c.s.remap == 2;
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lbdem-bench-accuracy: run time against error for the reference problems (issue 6)"};
  std::string out = "results/accuracy";
  std::vector<std::string> problems = {"drag", "jeffery", "suspension"};
  std::vector<std::string> knobs;
  int threads = 0;
  bool full = false, list = false;
  app.add_option("-o,--output", out, "output directory (cases/, accuracy.csv)");
  app.add_option("-p,--problems", problems, "drag, jeffery, suspension")->delimiter(',');
  app.add_option("-k,--knobs", knobs, "only these knobs (rstar, speedup, tau, precision, refill, remap, substeps, sample, paper, preset)")
      ->delimiter(',');
  app.add_option("-t,--threads", threads, "OpenMP threads (default all)");
  app.add_flag("--full", full, "also the Jeffery case at r* = 10 (about 15 min on 2 cores)");
  app.add_flag("--list", list, "list the cases and exit");
  CLI11_PARSE(app, argc, argv);
  const std::string root = LBDEM_SOURCE_DIR;
  try {
    std::vector<Case> cases;
    for (const std::string& p : problems) {
      if (p != "drag" && p != "jeffery" && p != "suspension")
        throw SceneError(fmt::format("--problems: '{}' is not a problem; allowed: drag, jeffery, suspension", p));
      for (Case& c : make_cases(p, full))
        if (knobs.empty() || std::find(knobs.begin(), knobs.end(), c.knob) != knobs.end()) cases.push_back(c);
    }
    if (list) {
      for (const Case& c : cases) std::printf("%-10s %-9s %-12s %s\n", c.problem.c_str(), c.knob.c_str(),
                                              c.value.c_str(), c.s.id(c.problem).c_str());
      return 0;
    }
    fs::create_directories(fs::path(out) / "cases");
    // The suspension packing: made once (base resolution), reused by every case.
    std::string packing;
    if (std::find(problems.begin(), problems.end(), "suspension") != problems.end()) {
      const fs::path pdir = fs::path(out) / "cases" / "suspension_packing";
      packing = fs::absolute(pdir / "packing.h5").string();
      if (!fs::exists(packing)) {
        Scene sc = load_scene(root + "/scenes/accuracy/suspension_phi02.toml", suspension_overrides(Setting{}, ""));
        RunOptions opt;
        opt.outdir = pdir.string();
        opt.threads = threads;
        fs::create_directories(pdir);
        if (run_pack(sc, opt) != 0) throw SceneError("the suspension packing did not reach its volume fraction");
      }
    }
    std::map<std::string, Result> done;
    std::vector<Result> res(cases.size());
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      const std::string id = c.s.id(c.problem);
      if (done.count(id)) { res[i] = done[id]; continue; }
      const fs::path dir = fs::path(out) / "cases" / id;
      std::printf("[%zu/%zu] %s %s = %s (%s)\n", i + 1, cases.size(), c.problem.c_str(), c.knob.c_str(),
                  c.value.c_str(), id.c_str());
      std::fflush(stdout);
      Result r;
      if (c.problem == "drag") {
        r = run_drag_case(c.s, dir, threads);
      } else {
        std::vector<std::string> o = c.problem == "jeffery" ? jeffery_overrides(c.s) : suspension_overrides(c.s, packing);
        knob_overrides(c.s, o);
        const std::string scene = root + (c.problem == "jeffery" ? "/scenes/validation/jeffery_alpha04.toml"
                                                                  : "/scenes/accuracy/suspension_phi02.toml");
        r = run_channel_case(scene, o, dir, threads, c.problem == "jeffery");
      }
      std::printf("    -> measured %.6g in %.1f s (%.1f MLUPS)\n", r.measured, r.seconds, r.mlups);
      done[id] = r;
      res[i] = r;
    }
    // Errors: against the external reference (jeffery, drag) and against the finest
    // setting of the same knob (and problem).
    const double ref_jeffery = jeffery::period(0.4);
    const double ref_drag = sangani_acrivos_K(0.5);
    std::ofstream csv(fs::path(out) / "accuracy.csv");
    csv << "problem,knob,value,rstar,speedup,tau,precision,refill,remap_interval,substeps,sample_interval,preset,"
           "Re,mach,cells,steps,seconds,mlups,measured,measured_err,reference,error_ref,finest,error_finest\n";
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      const Result& r = res[i];
      double ref = NAN;
      if (c.problem == "jeffery") ref = ref_jeffery;
      if (c.problem == "drag") ref = ref_drag;
      double finest = NAN;
      for (std::size_t k = 0; k < cases.size(); ++k) {
        const Case& o = cases[k];
        if (o.problem != c.problem) continue;
        if (c.knob == "preset") {  // the same resolution at the paper's rate, other knobs at the base
          if ((o.knob == "speedup" || o.knob == "paper") && o.s.speedup == 1 && o.s.rstar == c.s.rstar)
            finest = res[k].measured;
        } else if (o.knob == c.knob && is_finest(o, cases)) {
          finest = res[k].measured;
        }
      }
      const Setting& s = c.s;
      csv << fmt::format("{},{},{},{:g},{:g},{:g},{},{},{},{},{:g},{},{:.4g},{:.4g},{},{},{:.3f},{:.2f},{:.8g},{:.3g},{:.8g},{:.5g},{:.8g},{:.5g}\n",
                         c.problem, c.knob, c.value, s.rstar, s.preset ? NAN : s.speedup, s.preset ? NAN : s.tau,
                         s.preset ? "" : s.precision, s.preset ? "" : s.refill,
                         s.preset ? std::string("") : std::to_string(s.remap), s.substeps, s.sample,
                         s.preset ? "fast" : "", r.rep, r.mach, r.cells, r.steps, r.seconds, r.mlups, r.measured,
                         r.measured_err, ref, r.measured / ref - 1, finest, r.measured / finest - 1);
    }
    std::printf("wrote %s\n", (fs::path(out) / "accuracy.csv").string().c_str());
  } catch (const SceneError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
