// One sheared-channel run: set up the fluid from a scene, step it, sample wall
// and volume stresses, print progress, stop cleanly on instability, and write
// OUTDIR/summary.json and OUTDIR/timeseries.h5.
#pragma once

#include <string>

#include "core/scene.hpp"

namespace lbdem {

struct RunOptions {
  std::string outdir = "results";
  int threads = 0;  // overrides run.threads when > 0
  std::string restart;  // checkpoint file to continue from ("" = fresh start)
  // this process's wall-clock limit, s, instead of run.max_wall_time (< 0: the
  // scene's); unlike a --set, not kept in the checkpoint for later restarts
  double max_wall_time = -1;
};

// Exit codes: 0 finished, 3 unstable (summary still written), 4 stopped early with
// a checkpoint (kExitStopped, core/stop.hpp).
int run_channel(const Scene& scene, const RunOptions& opt);
// lbdem run --check: the scene's lattice units, memory and particles, printed; 0.
// A bad scene throws SceneError, as for a run.
int check_channel(const Scene& scene);

// Writes text to path atomically (temporary file + rename).
void write_file_atomic(const std::string& path, const std::string& text);
// Seconds as hh:mm:ss ("--:--:--" if not finite or negative).
std::string hms(double seconds);

}  // namespace lbdem
