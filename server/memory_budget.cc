#include "server/memory_budget.h"

#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace smoothd::server {
namespace {

constexpr int64_t kMinBudget = 1 << 20;
// cgroup v1 writes "no limit" as the largest page-aligned int64 (9223372036854771712).
constexpr int64_t kUnlimitedV1 = int64_t{1} << 62;

std::optional<std::string> ReadFirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  return std::string(absl::StripAsciiWhitespace(line));
}

// The cgroup paths /proc/self/cgroup names: v2's ("0::/path") and v1's memory controller's
// ("N:...,memory,...:/path").
struct CgroupPaths {
  std::optional<std::string> v2;
  std::optional<std::string> v1_memory;
};

CgroupPaths ReadCgroupPaths(const std::string& proc_self_cgroup) {
  CgroupPaths paths;
  std::ifstream in(proc_self_cgroup);
  std::string line;
  while (std::getline(in, line)) {
    const std::vector<std::string> fields = absl::StrSplit(line, absl::MaxSplits(':', 2));
    if (fields.size() != 3) continue;
    if (fields[0] == "0" && fields[1].empty()) paths.v2 = fields[2];
    for (absl::string_view controller : absl::StrSplit(fields[1], ',')) {
      if (controller == "memory") paths.v1_memory = fields[2];
    }
  }
  return paths;
}

int64_t PhysicalMemory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<int64_t>(pages) * page : 0;
}

}  // namespace

absl::StatusOr<int64_t> ParseByteSize(absl::string_view text) {
  const auto bad = [&](absl::string_view why) {
    return absl::InvalidArgumentError(
        absl::StrCat("--memory_budget = \"", text, "\": ", why,
                     " (expected bytes with an optional unit: 800Mi, 2G, 1.5GiB, or a share: "
                     "70%)"));
  };
  absl::string_view rest = absl::StripAsciiWhitespace(text);
  size_t digits = 0;
  while (digits < rest.size() &&
         (absl::ascii_isdigit(static_cast<unsigned char>(rest[digits])) || rest[digits] == '.')) {
    ++digits;
  }
  double number = 0;
  if (digits == 0 || !absl::SimpleAtod(rest.substr(0, digits), &number)) {
    return bad("not a number");
  }
  absl::string_view unit = rest.substr(digits);
  absl::ConsumeSuffix(&unit, "B");
  struct Unit {
    const char* name;
    double factor;
  };
  static constexpr Unit kUnits[] = {{"", 1},
                                    {"k", 1e3},
                                    {"K", 1e3},
                                    {"M", 1e6},
                                    {"G", 1e9},
                                    {"T", 1e12},
                                    {"Ki", 1024.0},
                                    {"Mi", 1048576.0},
                                    {"Gi", 1073741824.0},
                                    {"Ti", 1099511627776.0}};
  for (const Unit& u : kUnits) {
    if (unit != u.name) continue;
    const double bytes = std::floor(number * u.factor);
    if (!(bytes < 9.2e18)) return bad("too large");
    if (bytes < kMinBudget) return bad("below 1 MiB: no call would fit");
    return static_cast<int64_t>(bytes);
  }
  return bad(absl::StrCat("unknown unit \"", unit, "\""));
}

std::optional<int64_t> CgroupMemoryLimit(const MemorySources& sources) {
  const CgroupPaths paths = ReadCgroupPaths(sources.proc_self_cgroup);
  if (paths.v2) {
    if (std::optional<std::string> max =
            ReadFirstLine(absl::StrCat(sources.cgroup_root, *paths.v2, "/memory.max"))) {
      int64_t bytes = 0;
      if (*max != "max" && absl::SimpleAtoi(*max, &bytes) && bytes > 0) return bytes;
      if (*max == "max") return std::nullopt;
    }
  }
  if (paths.v1_memory) {
    if (std::optional<std::string> limit = ReadFirstLine(absl::StrCat(
            sources.cgroup_root, "/memory", *paths.v1_memory, "/memory.limit_in_bytes"))) {
      int64_t bytes = 0;
      if (absl::SimpleAtoi(*limit, &bytes) && bytes > 0 && bytes < kUnlimitedV1) return bytes;
    }
  }
  return std::nullopt;
}

absl::StatusOr<MemoryBudget> ResolveMemoryBudget(absl::string_view flag,
                                                 const MemorySources& sources) {
  absl::string_view text = absl::StripAsciiWhitespace(flag);
  double share = kDefaultMemoryShare;
  if (!text.empty() && !absl::EndsWith(text, "%")) {
    absl::StatusOr<int64_t> bytes = ParseByteSize(text);
    if (!bytes.ok()) return bytes.status();
    return MemoryBudget{*bytes, "--memory_budget"};
  }
  if (!text.empty()) {
    double percent = 0;
    if (!absl::SimpleAtod(text.substr(0, text.size() - 1), &percent) || !(percent > 0) ||
        percent > 100) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--memory_budget = \"", flag, "\": a share must be above 0% and at most 100%"));
    }
    share = percent / 100;
  }
  std::string of;
  int64_t available = 0;
  if (std::optional<int64_t> limit = CgroupMemoryLimit(sources)) {
    available = *limit;
    of = "the cgroup limit";
  } else {
    available = sources.physical.value_or(PhysicalMemory());
    of = "physical memory";
  }
  const int64_t bytes = static_cast<int64_t>(std::floor(share * static_cast<double>(available)));
  if (bytes < kMinBudget) {
    return absl::InvalidArgumentError(absl::StrCat("--memory_budget: ", share * 100, "% of ", of,
                                                   " (", available, " bytes) is below 1 MiB"));
  }
  return MemoryBudget{bytes, absl::StrCat(share * 100, "% of ", of, " ", available)};
}

}  // namespace smoothd::server
