// The memory check's cgroup reading (core/channel_run.hpp, cgroup_memory_left) on
// made-up cgroup trees: what a limit still allows is the limit less the usage
// without its page cache, the least over the places looked at; no limit, -1.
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
