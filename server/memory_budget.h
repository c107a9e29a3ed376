// The server's memory budget (issue 15): how many bytes the calls in flight may hold together.
// Given by --memory_budget as bytes with a unit suffix ("800Mi", "2G", "1.5GiB") or as a share
// of the memory the process may use ("70%"); by default 70 % of that memory: the cgroup's
// limit when the process runs under one (a container, a systemd unit with MemoryMax), else
// the machine's physical memory.
//
// This file only works the number out; reserving against it is the service's.
#ifndef SMOOTHD_SERVER_MEMORY_BUDGET_H_
#define SMOOTHD_SERVER_MEMORY_BUDGET_H_

#include <algorithm>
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

// How the budget is split: a quarter is gRPC's own buffers (reads, writes, HPACK tables), the
// rest is what the calls reserve (server/memory_pool.h).
inline int64_t TransportShare(int64_t budget) { return budget / 4; }
inline int64_t CallShare(int64_t budget) { return budget - TransportShare(budget); }
// The grpc::ResourceQuota that bounds the transport's buffers: its share, but room for at least
// four of the largest messages. gRPC meets an exhausted quota by closing connections (and every
// call on them), so a quota smaller than the messages it must carry would kill calls the
// budget admitted.
inline int64_t TransportQuota(int64_t budget, int64_t max_message_bytes) {
  return std::max(TransportShare(budget), 4 * max_message_bytes);
}

// The budget from --memory_budget's value (`flag`, empty = the default share).
absl::StatusOr<MemoryBudget> ResolveMemoryBudget(absl::string_view flag,
                                                 const MemorySources& sources = {});

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_MEMORY_BUDGET_H_
