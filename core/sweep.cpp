#include "core/sweep.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <omp.h>
#include <fcntl.h>
#include <spawn.h>
#include <cerrno>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <toml++/toml.h>

#include "core/channel_run.hpp"
#include "core/checkpoint.hpp"
#include "core/io_hdf5.hpp"
#include "core/scene_reader.hpp"
#include "core/stop.hpp"

extern char** environ;

namespace lbdem {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {
// The running cases' pids, for the handler of a second SIGINT / SIGTERM
// (core/stop.hpp): the cases end at once too (their files are safe, each is
// written to a temporary name and renamed).
constexpr int kMaxRunning = 4096;
volatile pid_t g_case_pid[kMaxRunning] = {};
extern "C" void end_cases_now() {
  for (int k = 0; k < kMaxRunning; ++k)
    if (g_case_pid[k] > 0) kill(g_case_pid[k], SIGKILL);
}

std::string value_text(const toml::node& n) {
  if (auto v = n.value<double>(); v && n.is_number()) return fmt::format("{:g}", *v);
  if (auto s = n.value<std::string>()) return *s;
  if (auto b = n.value<bool>()) return *b ? "true" : "false";
  throw SceneError("sweep values must be numbers, strings or booleans");
}

std::string toml_text(const toml::node& n) {  // for --set
  if (n.is_string()) return fmt::format("\"{}\"", *n.value<std::string>());
  return value_text(n);
}

const std::vector<std::string> kColumns = {
    "eta_r", "eta_r_err", "eta_r_wall", "eta_r_volume", "eta_r_volume_err", "N1", "N1_err", "N2", "N2_err",
    "eta_p_fraction", "eta_p_fraction_err", "R_d", "R_d_err", "R_c", "R_c_err", "phi", "alpha", "n_particles",
    "seconds", "steps"};

}  // namespace

int run_sweep(const std::string& sweep_file, const SweepOptions& opt) {
  toml::table t;
  try {
    t = toml::parse_file(sweep_file);
  } catch (const std::exception& e) {
    throw SceneError(fmt::format("cannot read sweep file '{}': {}", sweep_file, e.what()));
  }
  const toml::table* sw = t["sweep"].as_table();
  if (!sw) throw SceneError(sweep_file + ": missing table [sweep]");
  for (const auto& [k, v] : *sw)
    if (k != "scene" && k != "output" && k != "parallel" && k != "set" && k != "grid")
      throw SceneError(fmt::format("{}: unknown key sweep.{}; allowed: scene, output, parallel, set, grid",
                                   sweep_file, std::string(k.str())));
  const auto scene_rel = (*sw)["scene"].value<std::string>();
  if (!scene_rel) throw SceneError(sweep_file + ": missing key sweep.scene (a scene file)");
  const fs::path scene = fs::path(sweep_file).parent_path() / *scene_rel;
  const std::string output = (*sw)["output"].value_or(std::string("results/sweep"));
  const long parallel = (*sw)["parallel"].value_or(1L);
  const int total_threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  if (parallel < 1 || parallel > total_threads)
    throw SceneError(fmt::format("{}: sweep.parallel = {} out of range; allowed range [1, {}] (threads)",
                                 sweep_file, parallel, total_threads));
  std::vector<std::string> fixed;
  if (const toml::table* st = (*sw)["set"].as_table())
    for (const auto& [k, v] : *st) fixed.push_back(std::string(k.str()) + "=" + toml_text(v));
  std::vector<std::pair<std::string, std::vector<const toml::node*>>> axes;
  if (const toml::table* g = (*sw)["grid"].as_table())
    for (const auto& [k, v] : *g) {
      const toml::array* a = v.as_array();
      if (!a || a->empty())
        throw SceneError(fmt::format("{}: sweep.grid.\"{}\" must be a non-empty array", sweep_file, std::string(k.str())));
      std::vector<const toml::node*> vals;
      for (const auto& e : *a) vals.push_back(&e);
      axes.emplace_back(std::string(k.str()), vals);
    }
  // Cartesian product.
  struct Case {
    std::string name;
    std::vector<std::string> sets;
    std::map<std::string, std::string> keys;
    long steps = 0;     // the case's run length (from its checked scene)
    double cells = 0;
  };
  std::vector<Case> cases(1);
  for (const auto& [key, vals] : axes) {
    std::vector<Case> next;
    for (const Case& c : cases)
      for (const toml::node* v : vals) {
        Case d = c;
        if (!d.name.empty()) d.name += '_';
        d.name.append(key, key.rfind('.') + 1);
        d.name += value_text(*v);
        d.sets.push_back(key + "=" + toml_text(*v));
        d.keys[key] = value_text(*v);
        next.push_back(d);
      }
    cases.swap(next);
  }
  double case_memory = 0;  // the largest case's peak memory, bytes
  for (Case& c : cases) {
    if (c.name.empty()) c.name = "case";
    std::vector<std::string> all = fixed;
    all.insert(all.end(), c.sets.begin(), c.sets.end());
    c.sets = all;
    const Scene sc = load_scene(scene.string(), c.sets);
    const LatticeUnits u = lattice_units(sc);  // validate every case before running any
    try {
      check_run_memory(sc, u);
    } catch (const SceneError& e) {
      throw SceneError(fmt::format("{}: case {}: {}", sweep_file, c.name, e.what()));
    }
    case_memory = std::max(case_memory, run_memory_bytes(sc, u));
    c.steps = u.total_steps;
    c.cells = double(u.nx) * u.ny * u.nz;
  }
  // the cases that run at once must fit beside each other
  const double have = available_memory_bytes();
  if (memory_check_enabled() && have > 0 && double(parallel) * case_memory > have) {
    throw SceneError(fmt::format("{}: sweep.parallel = {}: {} cases at once need about {:.3g} GiB ({:.3g} GiB "
                                 "each), {:.3g} GiB of memory is available; allowed range [1, {}] "
                                 "(LBDEM_MEMORY_CHECK=0 runs anyway)",
                                 sweep_file, parallel, parallel, double(parallel) * case_memory / kGiB,
                                 case_memory / kGiB, have / kGiB, std::max(1L, long(have / case_memory))));
  }
  auto status_of = [&](const std::string& name) -> std::string {
    const fs::path s = fs::path(output) / name / "summary.json";
    if (!fs::exists(s)) return "";
    try {
      return json::parse(std::ifstream(s)).value("status", "");
    } catch (...) {
      return "";
    }
  };
  // the step a case's checkpoint holds (0: none, or unreadable)
  auto checkpoint_step = [&](const std::string& name) -> long {
    const fs::path ck = fs::path(output) / name / "checkpoint.h5";
    if (!fs::exists(ck)) return 0;
    try {
      return std::stol(CheckpointReader(ck.string()).attr("step"));
    } catch (...) {
      return 0;
    }
  };
  // each case's first step in this sweep (its checkpoint's), and the cell updates
  // left in all (completed cases: none)
  std::vector<long> from(cases.size(), 0);
  double todo = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    if (status_of(cases[k].name) == "completed") continue;
    from[k] = std::min(cases[k].steps, checkpoint_step(cases[k].name));
    todo += cases[k].cells * double(cases[k].steps - from[k]);
  }
  if (opt.check) {  // lbdem sweep --check: the cases, their state and size; nothing run or written
    std::printf("sweep %s: %zu cases of %s -> %s (checked, nothing run)\n", sweep_file.c_str(), cases.size(),
                scene.string().c_str(), output.c_str());
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const Case& c = cases[k];
      const bool done = status_of(c.name) == "completed", resume = fs::exists(fs::path(output) / c.name / "checkpoint.h5");
      std::printf("  %-32s %ld steps on %.3g M cells  %s\n", c.name.c_str(), c.steps, c.cells / 1e6,
                  done ? "done (skipped)"
                  : resume ? fmt::format("resumes from its checkpoint at step {}", from[k]).c_str() : "to run");
    }
    std::printf("  to do: %.4g G cell updates (hours = that / (MLUPS x 3.6); the progress line of a run shows its MLUPS)\n",
                todo / 1e9);
    return 0;
  }
  fs::create_directories(output);
  const int per_case = std::max(1, int(total_threads / parallel));
  std::printf("sweep %s: %zu cases of %s, %ld at once with %d threads each -> %s\n", sweep_file.c_str(),
              cases.size(), scene.string().c_str(), parallel, per_case, output.c_str());
  // SIGINT / SIGTERM / SIGUSR1: no new case starts, the running ones are asked to
  // stop (SIGUSR1: each stops at its next sample step with a checkpoint,
  // core/stop.hpp) and are waited for; the sweep then writes its table and exits
  // with kExitStopped. A second SIGINT / SIGTERM ends the cases and the sweep at once.
  install_stop_handlers(end_cases_now);
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0, failed = 0, stopped = 0;
  double done_updates = 0;  // cell updates run by this sweep's cases so far
  const auto t_sweep = std::chrono::steady_clock::now();
  bool passed_on = false;
  auto wait_one = [&] {
    int st = 0;
    pid_t pid = 0;
    while ((pid = waitpid(-1, &st, WNOHANG)) == 0 || (pid < 0 && errno == EINTR)) {  // poll: a signal to pass on may come
      if (stop_signal() && !passed_on) {
        passed_on = true;
        std::printf("  stop        %s: asking the %zu running case(s) to stop at their next sample step\n",
                    signal_name(stop_signal()), running.size());
        std::fflush(stdout);
        for (const auto& [p, k] : running) kill(p, SIGUSR1);
      }
      usleep(50000);
    }
    if (pid < 0) {  // no children left (not expected)
      running.clear();
      return;
    }
    const std::size_t k = running[pid];
    running.erase(pid);
    for (int i = 0; i < kMaxRunning; ++i)
      if (g_case_pid[i] == pid) g_case_pid[i] = 0;
    const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
    const bool halted = WIFEXITED(st) && WEXITSTATUS(st) == kExitStopped;
    failed += !ok && !halted;
    stopped += halted;
    std::printf("  [%zu/%zu] %s %s\n", k + 1, cases.size(), cases[k].name.c_str(),
                ok ? "completed" : halted ? "stopped (resumes from its checkpoint at the next sweep)"
                   : fmt::format("FAILED (see {}/{}/log.txt)", output, cases[k].name).c_str());
    // progress by cell updates: the steps the case ran in this sweep (summary.json "steps")
    long end = from[k];
    try {
      end = json::parse(std::ifstream(fs::path(output) / cases[k].name / "summary.json")).value("steps", from[k]);
    } catch (...) {
    }
    done_updates += cases[k].cells * double(std::max(0L, std::min(end, cases[k].steps) - from[k]));
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sweep).count();
    std::printf("  progress    %.4g of %.4g G cell updates (%.1f %%), elapsed %s, ETA %s\n", done_updates / 1e9,
                todo / 1e9, todo > 0 ? 100.0 * done_updates / todo : 100.0, hms(el).c_str(),
                done_updates > 0 ? hms(el * (todo - done_updates) / done_updates).c_str() : "--:--:--");
    std::fflush(stdout);
  };
  bool out_of_time = false;
  for (; next < cases.size() && !stop_signal() && !out_of_time; ++next) {
    const Case& c = cases[next];
    const fs::path dir = fs::path(output) / c.name;
    if (status_of(c.name) == "completed") {
      std::printf("  [%zu/%zu] %s done before, skipped\n", next + 1, cases.size(), c.name.c_str());
      continue;
    }
    while (long(running.size()) >= parallel) wait_one();
    if (stop_signal()) break;
    // the time left of --max-wall-time (a case gets it as its own --max-wall-time)
    const double left_s = opt.max_wall_time > 0
        ? opt.max_wall_time - std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sweep).count()
        : 0.0;
    if (opt.max_wall_time > 0 && left_s <= 0) {
      out_of_time = true;
      break;
    }
    fs::create_directories(dir);
    std::vector<std::string> args = {opt.self_exe, "run", scene.string()};
    for (const std::string& s : c.sets) args.insert(args.end(), {"--set", s});
    if (opt.max_wall_time > 0) args.insert(args.end(), {"--max-wall-time", fmt::format("{:.3f}", left_s)});
    args.insert(args.end(), {"--set", "run.progress_interval=60", "-t", std::to_string(per_case), "-o", dir.string()});
    const bool resume = fs::exists(dir / "checkpoint.h5");
    if (resume) args.insert(args.end(), {"--restart", dir.string()});
    std::printf("  [%zu/%zu] %s %s\n", next + 1, cases.size(), c.name.c_str(), resume ? "resumed from its checkpoint" : "started");
    std::fflush(stdout);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    const std::string log = (dir / "log.txt").string();
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid;
    if (posix_spawn(&pid, opt.self_exe.c_str(), &fa, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start " + opt.self_exe);
    posix_spawn_file_actions_destroy(&fa);
    running[pid] = next;
    for (int i = 0; i < kMaxRunning; ++i)
      if (g_case_pid[i] == 0) { g_case_pid[i] = pid; break; }
  }
  while (!running.empty()) wait_one();

  // Table of all cases.
  std::vector<std::string> keys;
  for (const auto& [k, v] : axes) keys.push_back(k);
  std::ofstream csv(fs::path(output) / "table.csv");
  csv << "case,status";
  for (const auto& k : keys) csv << "," << k;
  for (const auto& c : kColumns) csv << "," << c;
  csv << "\n";
  std::vector<double> rows;
  long n_ok = 0;
  for (const Case& c : cases) {
    json j;
    try {
      j = json::parse(std::ifstream(fs::path(output) / c.name / "summary.json"));
    } catch (...) {
      j = json::object();
    }
    csv << c.name << "," << j.value("status", "missing");
    for (const auto& k : keys) csv << "," << c.keys.at(k);
    for (const auto& col : kColumns) {
      const double v = j.contains(col) && j[col].is_number() ? j[col].get<double>() : NAN;
      csv << "," << fmt::format("{:.10g}", v);
      rows.push_back(v);
    }
    csv << "\n";
    n_ok += j.value("status", "") == "completed";
  }
  csv.close();
  {
    const std::string h5 = (fs::path(output) / "table.h5").string();
    H5Series tab(h5 + ".tmp");
    tab.attribute("columns", json(kColumns).dump());
    for (std::size_t r = 0; r < cases.size(); ++r)
      tab.append("/table", std::vector<double>(rows.begin() + long(r * kColumns.size()),
                                               rows.begin() + long((r + 1) * kColumns.size())));
    tab.close();
    fs::rename(h5 + ".tmp", h5);
  }
  std::printf("table: %s/table.csv and table.h5 (%ld of %zu cases completed)\n", output.c_str(), n_ok, cases.size());
  if (failed) return 3;
  if (stopped || stop_signal() || out_of_time) {
    std::printf("sweep stopped by %s: run it again to go on (finished cases are skipped, stopped ones resume)\n",
                stop_signal() ? signal_name(stop_signal()) : "a wall-time limit");
    return kExitStopped;
  }
  return n_ok < long(cases.size()) ? 3 : 0;
}

namespace {

struct FitResult {
  std::string model;
  std::vector<std::string> names;
  std::vector<double> p, err;
  double r2 = NAN;
  int points = 0;
  std::string note;
};

// Least squares (Gauss-Newton with step halving) of y = f(phi; p).
FitResult least_squares(const std::string& model, std::vector<std::string> names, std::vector<double> p0,
                        const std::vector<double>& x, const std::vector<double>& y,
                        const std::function<double(double, const std::vector<double>&)>& f) {
  FitResult r;
  r.model = model;
  r.names = names;
  r.points = int(x.size());
  const int np = int(p0.size()), n = int(x.size());
  if (n <= np) {
    r.note = fmt::format("needs more than {} points, has {}", np, n);
    r.p.assign(np, NAN);
    r.err.assign(np, NAN);
    return r;
  }
  std::vector<double> p = p0;
  auto sse = [&](const std::vector<double>& q) {
    double s = 0;
    for (int i = 0; i < n; ++i) { const double d = f(x[i], q) - y[i]; s += std::isfinite(d) ? d * d : 1e300; }
    return s;
  };
  Eigen::MatrixXd J(n, np);
  for (int it = 0; it < 200; ++it) {
    Eigen::VectorXd res(n);
    for (int i = 0; i < n; ++i) {
      res[i] = f(x[i], p) - y[i];
      for (int k = 0; k < np; ++k) {
        std::vector<double> q = p;
        const double h = 1e-7 * std::max(1.0, std::fabs(p[k]));
        q[k] += h;
        J(i, k) = (f(x[i], q) - f(x[i], p)) / h;
      }
    }
    const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(-J.transpose() * res);
    double lam = 1;
    const double s0 = sse(p);
    std::vector<double> q(np);
    for (; lam > 1e-8; lam *= 0.5) {
      for (int k = 0; k < np; ++k) q[k] = p[k] + lam * step[k];
      if (sse(q) < s0) break;
    }
    if (lam <= 1e-8) break;
    p = q;
    if (step.norm() * lam < 1e-12 * (1 + Eigen::Map<Eigen::VectorXd>(p.data(), np).norm())) break;
  }
  const double s = sse(p);
  double mean = 0, tss = 0;
  for (double v : y) mean += v / n;
  for (double v : y) tss += (v - mean) * (v - mean);
  r.p = p;
  r.r2 = tss > 0 ? 1 - s / tss : NAN;
  const Eigen::MatrixXd cov = (J.transpose() * J).inverse() * (s / (n - np));
  for (int k = 0; k < np; ++k) r.err.push_back(std::sqrt(std::max(0.0, cov(k, k))));
  return r;
}

}  // namespace

int run_fit(const std::string& table_csv, const std::string& out_json, double phi_m_fixed) {
  std::ifstream in(table_csv);
  if (!in) throw SceneError("cannot read table '" + table_csv + "'");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) head.push_back(c);
  }
  auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return int(i);
    throw SceneError(table_csv + ": no column " + name);
  };
  const int c_status = col("status"), c_phi = col("phi"), c_alpha = col("alpha"), c_eta = col("eta_r");
  std::map<double, std::pair<std::vector<double>, std::vector<double>>> by_alpha;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    if (int(f.size()) != int(head.size()) || f[c_status] != "completed") continue;
    const double a = std::round(std::stod(f[c_alpha]) * 1000) / 1000;
    by_alpha[a].first.push_back(std::stod(f[c_phi]));
    by_alpha[a].second.push_back(std::stod(f[c_eta]));
  }
  json out = json::object();
  for (auto& [alpha, xy] : by_alpha) {
    const auto& [x, y] = xy;
    std::vector<double> xd, yd;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (x[i] <= 0.11) { xd.push_back(x[i]); yd.push_back(y[i]); }  // dilute: nominal phi <= 0.1
    const double pmax = *std::max_element(x.begin(), x.end());
    std::vector<FitResult> fits;
    fits.push_back(least_squares("Einstein (phi <= 0.11)", {"B"}, {2.5}, xd, yd,
                                 [](double p, const std::vector<double>& q) { return 1 + q[0] * p; }));
    fits.push_back(least_squares("Maron-Pierce", {"phi_m"}, {std::max(0.6, 1.2 * pmax)}, x, y,
                                 [](double p, const std::vector<double>& q) { return std::pow(1 - p / q[0], -2.0); }));
    if (phi_m_fixed > 0)
      fits.push_back(least_squares(fmt::format("Krieger-Dougherty (phi_m = {:g} fixed)", phi_m_fixed), {"B"}, {2.5}, x, y,
                                   [phi_m_fixed](double p, const std::vector<double>& q) {
                                     return std::pow(1 - p / phi_m_fixed, -q[0] * phi_m_fixed);
                                   }));
    fits.push_back(least_squares("Krieger-Dougherty (both free)", {"B", "phi_m"}, {2.5, std::max(0.6, 1.2 * pmax)}, x, y,
                                 [](double p, const std::vector<double>& q) { return std::pow(1 - p / q[1], -q[0] * q[1]); }));
    fits.push_back(least_squares("Batchelor-Green", {"B"}, {2.5}, x, y,
                                 [](double p, const std::vector<double>& q) { return 1 + q[0] * p + 6.95 * p * p; }));
    json ja = json::array();
    std::printf("alpha = %g (%zu points)\n", alpha, x.size());
    for (const FitResult& r : fits) {
      json jr = {{"model", r.model}, {"points", r.points}, {"R2", r.r2}};
      std::string txt;
      for (std::size_t k = 0; k < r.names.size(); ++k) {
        jr[r.names[k]] = r.p[k];
        jr[r.names[k] + "_err"] = r.err[k];
        txt += fmt::format("{} = {:.4g} +- {:.2g}  ", r.names[k], r.p[k], r.err[k]);
      }
      if (!r.note.empty()) jr["note"] = r.note;
      std::printf("  %-42s %s R^2 = %.4f %s\n", r.model.c_str(), txt.c_str(), r.r2, r.note.c_str());
      ja.push_back(jr);
    }
    out[fmt::format("{:g}", alpha)] = ja;
  }
  if (!out_json.empty()) write_file_atomic(out_json, out.dump(2) + "\n");
  return 0;
}

}  // namespace lbdem
