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
  put(t.dir / "cg/memory/job7/memory.limit_in_bytes", std::to_string(long(8 * GiB)) + "\n");
  put(t.dir / "cg/memory/job7/memory.usage_in_bytes", std::to_string(long(7 * GiB)) + "\n");
  put(t.dir / "cg/memory/job7/memory.stat", "cache 1000\ntotal_cache " + std::to_string(long(5 * GiB)) + "\nrss 5\n");
  // 8 GiB limit, 7 GiB used of which 5 GiB page cache: 6 GiB left (exact arithmetic)
  EXPECT_EQ(cgroup_memory_left((t.dir / "proc").string(), (t.dir / "cg").string()), 6 * GiB);
}

TEST(MemoryCheck, CgroupV2LeastOfOwnPathAndRoot) {
  Tree t;
  put(t.dir / "proc", "0::/slurm/job9\n");
  put(t.dir / "cg/slurm/job9/memory.max", std::to_string(long(4 * GiB)) + "\n");
  put(t.dir / "cg/slurm/job9/memory.current", std::to_string(long(3 * GiB)) + "\n");
  put(t.dir / "cg/slurm/job9/memory.stat", "anon 7\nfile " + std::to_string(long(1 * GiB)) + "\n");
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
