// The memory check's cgroup reading (core/channel_run.hpp, cgroup_memory_left) on
// made-up cgroup trees: what a limit still allows is the limit less the usage
// without its page cache, the least over the places looked at; no limit, -1.
// Also the shared-core warning's CPU counters (CpuShare, at the end).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/channel_run.hpp"

namespace fs = std::filesystem;
using lbdem::cgroup_memory_left;

namespace {
constexpr double GiB = 1024.0 * 1024.0 * 1024.0;
void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}
// A cgroup directory with its limit and usage files (GiB) and memory.stat.
void cgroup(const fs::path& dir, const char* limit_file, double limit, const char* usage_file, double usage,
            const std::string& stat) {
  put(dir / limit_file, std::to_string(long(limit * GiB)) + "\n");
  put(dir / usage_file, std::to_string(long(usage * GiB)) + "\n");
  put(dir / "memory.stat", stat);
}
struct Tree {
  fs::path dir = fs::temp_directory_path() / ("lbdem-cgroup-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                              "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  Tree() { fs::remove_all(dir); }
  ~Tree() { fs::remove_all(dir); }
};
}  // namespace

TEST(MemoryCheck, CgroupV1LimitLessUsageWithoutPageCache) {
  Tree t;
  put(t.dir / "proc", "4:memory:/job7\n0::/\n");
  cgroup(t.dir / "cg/memory/job7", "memory.limit_in_bytes", 8, "memory.usage_in_bytes", 7,
         "cache 1000\ntotal_cache " + std::to_string(long(5 * GiB)) + "\nrss 5\n");
  // 8 GiB limit, 7 GiB used of which 5 GiB page cache: 6 GiB left (exact arithmetic)
  EXPECT_EQ(cgroup_memory_left((t.dir / "proc").string(), (t.dir / "cg").string()), 6 * GiB);
}

TEST(MemoryCheck, CgroupV2LeastOfOwnPathAndRoot) {
  Tree t;
  put(t.dir / "proc", "0::/slurm/job9\n");
  cgroup(t.dir / "cg/slurm/job9", "memory.max", 4, "memory.current", 3, "anon 7\nfile " + std::to_string(long(1 * GiB)) + "\n");
  put(t.dir / "cg/memory.max", "max\n");  // the root: no limit, not counted
  put(t.dir / "cg/memory.current", "123\n");
  EXPECT_EQ(cgroup_memory_left((t.dir / "proc").string(), (t.dir / "cg").string()), 2 * GiB);
}

TEST(MemoryCheck, NoLimitGivesMinusOne) {
  Tree t;
  put(t.dir / "proc", "4:memory:/\n0::/\n");
  put(t.dir / "cg/memory/memory.limit_in_bytes", "9223372036854771712\n");  // v1's "unlimited"
  put(t.dir / "cg/memory/memory.usage_in_bytes", "664256512\n");
  EXPECT_EQ(cgroup_memory_left((t.dir / "proc").string(), (t.dir / "cg").string()), -1.0);
  EXPECT_EQ(cgroup_memory_left((t.dir / "missing").string(), (t.dir / "none").string()), -1.0);
}

// The shared-core warning's counters (core/channel_run.hpp, read_cpu_sample and
// other_cpu_cores) on made-up /proc files: busy time is user + nice + system + irq +
// softirq of the listed CPUs only (idle, iowait and steal are not busy); the process's
// time is utime + stime (fields 14 and 15), read after its command name, which may
// hold spaces and parentheses; other processes' share is (busy - own) over the window.
TEST(CpuShare, CountersOfListedCpusAndOwnTime) {
  Tree t;
  put(t.dir / "stat", "cpu  999 999 999 999 999 999 999 0 0 0\n"
                      "cpu0 10 1 5 1000 7 2 3 50 0 0\n"
                      "cpu1 20 2 6 2000 8 4 5 60 0 0\n"
                      "cpu2 400 0 0 0 0 0 0 0 0 0\n"
                      "intr 12345\n");
  put(t.dir / "self", "4242 (lb dem) x) R 1 2 3 4 5 6 7 8 9 10 31 17 0 0 20 0 3\n");
  const lbdem::CpuSample c = lbdem::read_cpu_sample((t.dir / "stat").string(), (t.dir / "self").string(), {0, 1});
  EXPECT_EQ(c.busy, (10 + 1 + 5 + 2 + 3) + (20 + 2 + 6 + 4 + 5));  // cpu2 and the total line left out
  EXPECT_EQ(c.self, 31 + 17);
  const lbdem::CpuSample all = lbdem::read_cpu_sample((t.dir / "stat").string(), (t.dir / "self").string(), {});
  EXPECT_EQ(all.busy, c.busy + 400);
  const lbdem::CpuSample none = lbdem::read_cpu_sample((t.dir / "nothing").string(), (t.dir / "none").string(), {});
  EXPECT_LT(none.busy, 0);
  EXPECT_LT(none.self, 0);
}

TEST(CpuShare, OtherProcessesShareOverTheWindow) {
  const double hz = 100;
  lbdem::CpuSample a{1000, 300, 10.0}, b{1000 + 300, 300 + 100, 11.0};
  // 300 busy ticks in 1 s on the CPUs, 100 of them this process's: 2 cores' worth of others
  EXPECT_DOUBLE_EQ(lbdem::other_cpu_cores(a, b, hz), 2.0);
  lbdem::CpuSample alone{1000 + 100, 300 + 100, 11.0};  // all the busy time was ours
  EXPECT_EQ(lbdem::other_cpu_cores(a, alone, hz), 0.0);
  lbdem::CpuSample short_window = b;
  short_window.wall = 10.04;  // under 50 ms: no judgement
  EXPECT_EQ(lbdem::other_cpu_cores(a, short_window, hz), -1.0);
  lbdem::CpuSample unreadable = b;
  unreadable.busy = -1;
  EXPECT_EQ(lbdem::other_cpu_cores(a, unreadable, hz), -1.0);
}
