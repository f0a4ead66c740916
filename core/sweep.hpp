// Sweeps over scene keys on one node, and fits of eta_r(phi).
//
// A sweep file (TOML):
//   [sweep]
//   scene = "paper.toml"            # relative to the sweep file
//   output = "results/paper-sweep"  # relative to the working directory
//   parallel = 1                    # cases at once; threads are split between them
//   [sweep.set]                     # overrides for every case
//   "run.strain" = 20
//   [sweep.grid]                    # the Cartesian product of these values
//   "particles.alpha" = [0.4, 1.0]
//   "particles.phi" = [0.1, 0.2]
// Each case runs as its own `lbdem run` process in OUTPUT/<key>=<value>_...; a case
// whose summary.json says completed is skipped, one with a checkpoint is resumed
// from it (so a killed sweep picks up where it stopped). At the end every case's
// summary goes into OUTPUT/table.csv and OUTPUT/table.h5.
#pragma once

#include <string>

namespace lbdem {

struct SweepOptions {
  int threads = 0;        // total threads (0: all)
  std::string self_exe;   // path of the lbdem binary (for the case processes)
  bool check = false;     // validate and list the cases (state, steps, cell updates); run nothing
  // wall-clock limit of the whole sweep, s (0: none): each case starts with the time
  // left as its --max-wall-time, and no case starts once it is spent
  double max_wall_time = 0;
};

// Exit 0 when every case completed, 3 when some failed (the table is still
// written), 4 (kExitStopped) when it was stopped (a signal or max_wall_time) and
// can go on: a new start skips the finished cases and resumes the stopped ones.
int run_sweep(const std::string& sweep_file, const SweepOptions& opt);

// lbdem fit TABLE.csv: per alpha, Einstein 1 + B phi (phi <= 0.1), Maron-Pierce
// (1 - phi/phi_m)^-2, Krieger-Dougherty (1 - phi/phi_m)^(-B phi_m) with phi_m fixed
// (phi_m_fixed > 0) and with both free, Batchelor-Green 1 + B phi + 6.95 phi^2;
// least squares on eta_r with R^2 and standard errors from the Jacobian.
// Writes JSON to out_json and a table to stdout.
int run_fit(const std::string& table_csv, const std::string& out_json, double phi_m_fixed);

}  // namespace lbdem
