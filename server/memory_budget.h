// The server's memory budget (issue 15): how many bytes the calls in flight may hold together.
// Given by --memory_budget as bytes with a unit suffix ("800Mi", "2G", "1.5GiB") or as a share
// of the memory the process may use ("70%"); by default 70 % of that memory: the cgroup's
// limit when the process runs under one (a container, a systemd unit with MemoryMax), else
// the machine's physical memory.
//
// This file only works the number out; reserving against it is the service's.
#ifndef SMOOTHD_SERVER_MEMORY_BUDGET_H_
#define SMOOTHD_SERVER_MEMORY_BUDGET_H_

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace smoothd::server {

// The default share of the available memory.
inline constexpr double kDefaultMemoryShare = 0.70;

// "1048576", "800Mi", "2G", "1.5GiB", "512kB" as bytes: SI suffixes (k, M, G, T) are powers of
// 1000, IEC ones (Ki, Mi, Gi, Ti) of 1024, a trailing "B" optional, case as written (k or K).
// INVALID_ARGUMENT naming the text and what was expected; a result below 1 MiB is refused (a
// budget that admits no call is a typo).
absl::StatusOr<int64_t> ParseByteSize(absl::string_view text);

// Where the limits are read from; tests point these at folders of their own.
struct MemorySources {
  std::string proc_self_cgroup = "/proc/self/cgroup";
  std::string cgroup_root = "/sys/fs/cgroup";
  std::optional<int64_t> physical;  // Unset: sysconf(_SC_PHYS_PAGES) x the page size.
};

// The memory limit of the process's cgroup: cgroup v2's memory.max ("max" is none), else cgroup
// v1's memory controller's memory.limit_in_bytes (a value at or above 2^62 is none: v1 writes
// "unlimited" as the largest page-aligned int64). nullopt when there is none or it cannot be
// read.
std::optional<int64_t> CgroupMemoryLimit(const MemorySources& sources = {});

struct MemoryBudget {
  int64_t bytes = 0;
  std::string
      source;  // How it was chosen: "--memory_budget", "70% of the cgroup limit 1073741824".
};

// How the budget is spent. Calls reserve from all of it (server/memory_pool.h), their
// transport buffers included: with a budget, a stream's HTTP/2 receive window is fixed at
// kStreamWindowBytes (no BDP probing growing it), so that what gRPC holds of a call is bounded
// and counted in its reservation (the window and the response being sent). gRPC's own
// grpc::ResourceQuota is set to the budget too, as a last resort the reservations keep it from
// reaching: gRPC meets an exhausted quota by cancelling streams ("Buffers full") and refusing
// new ones, calls the budget had admitted among them.
inline constexpr int64_t kStreamWindowBytes = 1 << 20;

// The budget from --memory_budget's value (`flag`, empty = the default share).
absl::StatusOr<MemoryBudget> ResolveMemoryBudget(absl::string_view flag,
                                                 const MemorySources& sources = {});

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_MEMORY_BUDGET_H_
