// One sheared-channel run: set up the fluid from a scene, step it, sample wall
// and volume stresses, print progress, stop cleanly on instability, and write
// OUTDIR/summary.json and OUTDIR/timeseries.h5.
#pragma once

#include <string>
#include <vector>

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

inline constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;

// Memory a run of this scene needs at its peak, bytes: the populations (one padded
// grid, two for lattice.scheme = "pull"), the moments buffer (10 doubles per cell,
// which the run samples from without a copy), the start's natural-order values (a
// block of 16 planes, 18 for pull: 15 doubles per cell), and 64
// bytes per cell with particles (owner maps, cover flags, link entries: 29-63
// measured for phi 0.2-0.4). Checked against the peak resident size of `lbdem run`
// on grids of 3 and 5.9 M cells in both precisions (0.66, 0.48 and 1.24 GiB without
// particles, 1.02 GiB for pull on 3 M cells, 0.80 GiB for the paper scene at phi 0.3),
// 5 % added, and 32 MiB for the process itself.
double run_memory_bytes(const Scene& scene, const LatticeUnits& u);
// The memory to plan for, bytes: LBDEM_MEMORY_AVAILABLE (bytes, or with a K, M or G
// suffix) if set, else MemAvailable of /proc/meminfo, or what the process's memory
// cgroup still allows where that is less; 0 where none can be read.
double available_memory_bytes();
// What a memory cgroup still allows, bytes (-1: no limit found), from the process's
// cgroup list (proc_cgroup, as /proc/self/cgroup) and the cgroup mount (root, as
// /sys/fs/cgroup): v2 memory.max - memory.current, v1 memory.limit_in_bytes -
// memory.usage_in_bytes, each at the process's own path and at the mount's root
// (a cgroup namespace), the least of those found. The usage's page cache (memory.stat
// "file" in v2, "total_cache" in v1), which the kernel reclaims when it needs the
// memory, does not count as used.
double cgroup_memory_left(const std::string& proc_cgroup, const std::string& root);
// CPU time counters, to tell whether other processes share this run's cores.
struct CpuSample {
  double busy = -1;  // non-idle time (user, nice, system, irq, softirq) of the CPUs looked at, ticks
  double self = -1;  // this process's user + system time, all its threads, ticks
  double wall = 0;   // seconds (steady clock)
};
// From stat (as /proc/stat: the cpuN lines of the listed CPUs; all of them if cpus is
// empty) and self_stat (as /proc/self/stat: utime and stime); -1 where unreadable.
CpuSample read_cpu_sample(const std::string& stat, const std::string& self_stat, const std::vector<int>& cpus);
// This process's CPUs (its affinity mask), for read_cpu_sample.
std::vector<int> own_cpus();
// Cores' worth of CPU time other processes used on those CPUs between a and b;
// -1 where unknown or the window is shorter than 50 ms.
double other_cpu_cores(const CpuSample& a, const CpuSample& b, double ticks_per_second);
// Whether the memory check is on (LBDEM_MEMORY_CHECK=0 turns it off).
bool memory_check_enabled();
// Throws SceneError naming domain.dx, its value and the smallest dx that fits, if
// the run needs more memory than is available (memory check on, the memory available known).
void check_run_memory(const Scene& scene, const LatticeUnits& u);

// Writes text to path atomically (temporary file + rename).
void write_file_atomic(const std::string& path, const std::string& text);
// Seconds as hh:mm:ss ("--:--:--" if not finite or negative).
std::string hms(double seconds);

}  // namespace lbdem
