// lbdem command line: parse, set up, run, report. No physics here.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/channel_run.hpp"
#include "core/checkpoint.hpp"
#include "core/provenance.hpp"
#include "core/scene.hpp"
#include "core/scene_reader.hpp"
#include "core/suspension.hpp"
#include "core/sweep.hpp"

namespace {
// --max-wall-time: a number of seconds >= 0
const CLI::Validator seconds_at_least_0(
    [](std::string& v) {
      try {
        std::size_t used = 0;
        if (std::stod(v, &used) >= 0 && used == v.size()) return std::string();
      } catch (...) {
      }
      return "--max-wall-time = " + v + " is not allowed; allowed range [0, inf) seconds (0: no limit)";
    },
    "SECONDS >= 0");
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lbdem: lattice Boltzmann + DEM solver for spheroid suspensions in shear flow"};
  app.require_subcommand(1);
  // lbdem --version: what built this binary (the same provenance as summary.json)
  app.set_version_flag("--version", std::string("lbdem ") + lbdem::build_commit() + "\n  compiler " +
#if defined(__clang__)
                                        "clang " +
#elif defined(__GNUC__)
                                        "g++ " +
#endif
                                        lbdem::build_compiler() + "\n  build    " + lbdem::build_flags() +
#if defined(LBDEM_OFFLOAD)
                                        "\n  kernels  OpenMP offload build (a device if one is visible, else the host)"
#else
                                        "\n  kernels  host-only build (OpenMP threads)"
#endif
  );
  std::string scene_path;
  std::vector<std::string> sets;
  lbdem::RunOptions opt;
  auto* run = app.add_subcommand("run", "run a scene (TOML, SI units)");
  std::string restart_dir;
  run->add_option("scene", scene_path, "scene file (with --restart: default the checkpoint's scene)");
  run->add_option("--restart", restart_dir,
                  "continue the run in DIR from DIR/checkpoint.h5 (output goes to DIR unless -o is given)");
  run->add_option("--set", sets, "override a scene key: --set run.strain=0.05 (repeatable)");
  run->add_option("-o,--output", opt.outdir, "output directory (summary.json, timeseries.h5)");
  run->add_option("-t,--threads", opt.threads, "OpenMP threads (default: run.threads or all)");
  run->add_option("--max-wall-time", opt.max_wall_time, "wall-clock limit of this process in seconds, instead of "
                  "run.max_wall_time (not kept for later restarts): the run stops with a checkpoint at the last sample "
                  "step it can reach within it (exit 4)")
      ->check(seconds_at_least_0);
  bool check = false;
  run->add_flag("--check", check, "check the scene (every key, the lattice units) and print its units, memory "
                "and particles, then exit: nothing is run or written");
  auto* pack = app.add_subcommand("pack", "pack a random suspension (particles.phi) and write packing.h5");
  pack->add_option("scene", scene_path, "scene file")->required();
  pack->add_option("--set", sets, "override a scene key: --set particles.phi=0.4 (repeatable)");
  pack->add_option("-o,--output", opt.outdir, "output directory (summary.json, packing.h5)");
  pack->add_option("-t,--threads", opt.threads, "OpenMP threads (default: run.threads or all)");
  std::string sweep_file, table, fit_out;
  double phi_m = 0;
  auto* sweep = app.add_subcommand("sweep", "run a grid of cases (SWEEP.toml), skip finished ones, resume killed ones");
  sweep->add_option("sweep", sweep_file, "sweep file")->required();
  sweep->add_option("-t,--threads", opt.threads, "threads in all (split between parallel cases)");
  double sweep_wall = 0;
  sweep->add_option("--max-wall-time", sweep_wall, "wall-clock limit of the sweep in seconds: each case gets the time "
                    "left as its --max-wall-time and stops with a checkpoint before it; no case starts after it (exit 4)")
      ->check(seconds_at_least_0);
  bool sweep_check = false;
  sweep->add_flag("--check", sweep_check, "check every case and list them (done, to resume, to run) with their "
                  "steps and the cell updates left, then exit: nothing is run or written");
  auto* fit = app.add_subcommand("fit", "fit eta_r(phi) per alpha: Einstein, Maron-Pierce, Krieger-Dougherty, Batchelor-Green");
  fit->add_option("table", table, "table.csv of a sweep")->required();
  fit->add_option("-o,--output", fit_out, "write the fits as JSON");
  fit->add_option("--phi-m", phi_m, "phi_m for the Krieger-Dougherty fit with phi_m fixed (e.g. Donev et al. 2004)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (fit->parsed()) return lbdem::run_fit(table, fit_out, phi_m);
    if (sweep->parsed()) {
      lbdem::SweepOptions so;
      so.threads = opt.threads;
      so.self_exe = std::filesystem::canonical("/proc/self/exe").string();
      so.check = sweep_check;
      so.max_wall_time = sweep_wall;
      return lbdem::run_sweep(sweep_file, so);
    }
    if (run->parsed() && !restart_dir.empty()) {
      opt.restart = restart_dir + "/checkpoint.h5";
      if (run->count("-o") == 0) opt.outdir = restart_dir;
      if (scene_path.empty()) {  // the scene and overrides the run started with, then the new --set
        const lbdem::CheckpointReader ck(opt.restart);
        scene_path = ck.attr("scene_path");
        std::vector<std::string> all = nlohmann::json::parse(ck.attr("scene_overrides")).get<std::vector<std::string>>();
        all.insert(all.end(), sets.begin(), sets.end());
        sets = all;
      }
    }
    if (scene_path.empty()) {
      std::fprintf(stderr, "error: lbdem run needs a scene file (or --restart DIR)\n");
      return 2;
    }
    const lbdem::Scene sc = lbdem::load_scene(scene_path, sets);
    if (pack->parsed()) return lbdem::run_pack(sc, opt);
    if (check) return lbdem::check_channel(sc);
    return lbdem::run_channel(sc, opt);
  } catch (const lbdem::SceneError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
