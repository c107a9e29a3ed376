// The memory budget's number (server/memory_budget.h). Expected values: the unit definitions
// (SI powers of 1000, IEC of 1024), and cgroup files written here in the layouts the kernel's
// documentation gives (v2: memory.max, "max" for none; v1: memory.limit_in_bytes, the largest
// page-aligned int64 for none, as these machines' own cgroup shows).
#include "server/memory_budget.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "gtest/gtest.h"

namespace smoothd::server {
namespace {

namespace fs = std::filesystem;

class CgroupTree {
 public:
  CgroupTree() {
    root_ = fs::temp_directory_path() /
            ("smoothd_memory_budget_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  ~CgroupTree() { fs::remove_all(root_); }

  void Write(const std::string& relative, const std::string& text) {
    const fs::path path = root_ / relative;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
  }
  MemorySources Sources(int64_t physical = int64_t{16} << 30) const {
    MemorySources s;
    s.proc_self_cgroup = (root_ / "proc_self_cgroup").string();
    s.cgroup_root = (root_ / "sys").string();
    s.physical = physical;
    return s;
  }

 private:
  fs::path root_;
};

TEST(MemoryBudgetTest, ByteSizesTakeSiAndIecUnits) {
  EXPECT_EQ(ParseByteSize("1048576").value(), 1048576);
  EXPECT_EQ(ParseByteSize("800Mi").value(), 800 * 1048576LL);
  EXPECT_EQ(ParseByteSize("800MiB").value(), 800 * 1048576LL);
  EXPECT_EQ(ParseByteSize("2G").value(), 2000000000LL);
  EXPECT_EQ(ParseByteSize("1.5GiB").value(), 1610612736LL);
  EXPECT_EQ(ParseByteSize("1536kB").value(), 1536000);
  EXPECT_EQ(ParseByteSize("2Ki").status().message(),
            "--memory_budget = \"2Ki\": below 1 MiB: no call would fit (expected bytes with an "
            "optional unit: 800Mi, 2G, 1.5GiB, or a share: 70%)");
  EXPECT_EQ(ParseByteSize("12 parsecs").status().message(),
            "--memory_budget = \"12 parsecs\": unknown unit \" parsecs\" (expected bytes with an "
            "optional unit: 800Mi, 2G, 1.5GiB, or a share: 70%)");
  EXPECT_EQ(ParseByteSize("lots").status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MemoryBudgetTest, CgroupV2MemoryMaxIsTheLimitAndMaxIsNone) {
  CgroupTree t;
  t.Write("proc_self_cgroup", "0::/kubepods/pod1/c1\n");
  t.Write("sys/kubepods/pod1/c1/memory.max", "1073741824\n");
  EXPECT_EQ(CgroupMemoryLimit(t.Sources()), 1073741824);
  t.Write("sys/kubepods/pod1/c1/memory.max", "max\n");
  EXPECT_EQ(CgroupMemoryLimit(t.Sources()), std::nullopt);
}

TEST(MemoryBudgetTest, CgroupV1MemoryControllerIsReadAndItsUnlimitedIsNone) {
  CgroupTree t;
  t.Write("proc_self_cgroup", "9:systemd:/\n4:memory:/process_api/76e2\n1:cpu,cpuacct:/\n0::/\n");
  t.Write("sys/memory/process_api/76e2/memory.limit_in_bytes", "536870912\n");
  EXPECT_EQ(CgroupMemoryLimit(t.Sources()), 536870912);
  t.Write("sys/memory/process_api/76e2/memory.limit_in_bytes", "9223372036854771712\n");
  EXPECT_EQ(CgroupMemoryLimit(t.Sources()), std::nullopt);
}

TEST(MemoryBudgetTest, TheDefaultIs70PercentOfTheLimitElseOfPhysicalMemory) {
  CgroupTree t;
  t.Write("proc_self_cgroup", "0::/app\n");
  t.Write("sys/app/memory.max", "1073741824\n");  // The Kubernetes manifest's 1 Gi.
  absl::StatusOr<MemoryBudget> budget = ResolveMemoryBudget("", t.Sources());
  ASSERT_TRUE(budget.ok()) << budget.status();
  EXPECT_EQ(budget->bytes, 751619276);  // floor(0.7 x 2^30).
  EXPECT_EQ(budget->source, "70% of the cgroup limit 1073741824");
  budget = ResolveMemoryBudget("50%", t.Sources());
  ASSERT_TRUE(budget.ok()) << budget.status();
  EXPECT_EQ(budget->bytes, 536870912);
  t.Write("sys/app/memory.max", "max\n");
  budget = ResolveMemoryBudget("", t.Sources(int64_t{24} << 30));
  ASSERT_TRUE(budget.ok()) << budget.status();
  EXPECT_EQ(budget->bytes, static_cast<int64_t>(0.7 * (int64_t{24} << 30)));
  EXPECT_EQ(budget->source, "70% of physical memory 25769803776");
  budget = ResolveMemoryBudget("800Mi", t.Sources());
  ASSERT_TRUE(budget.ok()) << budget.status();
  EXPECT_EQ(budget->bytes, 800 * 1048576LL);
  EXPECT_EQ(budget->source, "--memory_budget");
  EXPECT_EQ(ResolveMemoryBudget("150%", t.Sources()).status().message(),
            "--memory_budget = \"150%\": a share must be above 0% and at most 100%");
}

}  // namespace
}  // namespace smoothd::server
