// Hard memory limits around the real smoothd binary, in force from its first instruction: an
// address-space rlimit (`prlimit --as`) and a cgroup v1 memory controller's limit. What an
// operator's container or unit puts around the server, so that a test can see whether the
// server's own budget keeps it alive under one.
//
// Both are wrappers that exec the server in their place: SmoothdChild::Start runs the server
// through /usr/bin/env when it is given an environment, and env runs its first word that is not
// NAME=value as the command, the words after it (the server's path and flags) as that command's
// arguments. prlimit sets the limit on itself and execs its arguments; `sh -c` writes its own
// pid into the cgroup and execs its arguments. Same pid throughout, so SmoothdChild's pid, VmRSS
// and log are the server's.
#ifndef SMOOTHD_TESTS_RELIABILITY_MEMORY_LIMITS_H_
#define SMOOTHD_TESTS_RELIABILITY_MEMORY_LIMITS_H_

#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

namespace smoothd::reliability {

// A field of /proc/PID/status in KiB ("VmRSS", "VmSize", "VmPeak", "VmHWM"); -1 if it cannot
// be read (the process has gone).
inline int64_t ReadProcStatusKb(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  const std::string prefix = field + ":";
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(prefix, 0) == 0) return std::strtoll(line.c_str() + prefix.size(), nullptr, 10);
  }
  return -1;
}

// The words to give SmoothdChild::Start as its `environment` (after any NAME=value) to run the
// server under RLIMIT_AS = `bytes`, soft and hard.
inline std::vector<std::string> AddressSpaceLimitPrefix(int64_t bytes) {
  return {"/usr/bin/prlimit", absl::StrCat("--as=", bytes), "--"};
}

// A memory cgroup of its own (cgroup v1, /sys/fs/cgroup/memory/NAME) with a limit; removed
// when destroyed (after the processes in it have gone: destroy it after the SmoothdChild).
class MemoryCgroup {
 public:
  static constexpr const char* kRoot = "/sys/fs/cgroup/memory";

  // Creates it and sets memory.limit_in_bytes; an error saying why when the machine does not
  // allow it (no v1 memory controller, not writable, the limit refused).
  static absl::StatusOr<std::unique_ptr<MemoryCgroup>> Create(const std::string& name,
                                                              int64_t limit_bytes) {
    struct stat root;
    if (stat((std::string(kRoot) + "/memory.limit_in_bytes").c_str(), &root) != 0) {
      return absl::UnavailableError(
          absl::StrCat(kRoot, " holds no cgroup v1 memory controller (memory.limit_in_bytes)"));
    }
    const std::string path = absl::StrCat(kRoot, "/", name);
    if (mkdir(path.c_str(), 0755) != 0 && errno != EEXIST) {
      return absl::UnavailableError(
          absl::StrCat("cannot create ", path, ": ", std::strerror(errno)));
    }
    std::unique_ptr<MemoryCgroup> group(new MemoryCgroup(path));
    if (!group->Write("memory.limit_in_bytes", std::to_string(limit_bytes))) {
      return absl::UnavailableError(absl::StrCat("cannot write ", path, "/memory.limit_in_bytes"));
    }
    // The kernel rounds the limit down to pages; anything else means it was not taken.
    if (group->ReadInt("memory.limit_in_bytes") > limit_bytes ||
        group->ReadInt("memory.limit_in_bytes") < limit_bytes - 4096) {
      return absl::UnavailableError(absl::StrCat(path, "/memory.limit_in_bytes reads ",
                                                 group->ReadInt("memory.limit_in_bytes"),
                                                 " after writing ", limit_bytes));
    }
    return group;
  }

  ~MemoryCgroup() {
    // rmdir fails while a process is still in it: the one killed just before may take a
    // moment to leave.
    for (int attempt = 0; attempt < 100 && rmdir(path_.c_str()) != 0 && errno == EBUSY; ++attempt) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  const std::string& path() const { return path_; }

  // The words to give SmoothdChild::Start as its `environment` (after any NAME=value, before
  // another prefix) to run the server in this cgroup from its first allocation on. (Moving it
  // in after it started would leave what it holds charged outside: cgroup v1 moves no charges
  // on kernels that deprecate memory.move_charge_at_immigrate.)
  std::vector<std::string> JoinPrefix() const {
    return {"/bin/sh", "-c",
            absl::StrCat("echo $$ > ", path_, "/cgroup.procs && exec \"$0\" \"$@\"")};
  }

  int64_t limit_bytes() const { return ReadInt("memory.limit_in_bytes"); }
  // The most the processes in it held at once (memory and kernel memory charged to it).
  int64_t max_usage_bytes() const { return ReadInt("memory.max_usage_in_bytes"); }
  // How many times the limit was hit (reclaim was needed), and the OOM kills it caused.
  int64_t failcnt() const { return ReadInt("memory.failcnt"); }
  int64_t oom_kills() const {
    std::istringstream control(Read("memory.oom_control"));
    std::string key;
    int64_t value = 0;
    while (control >> key >> value) {
      if (key == "oom_kill") return value;
    }
    return -1;
  }

 private:
  explicit MemoryCgroup(std::string path) : path_(std::move(path)) {}

  std::string Read(const std::string& file) const {
    std::ifstream in(path_ + "/" + file);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  int64_t ReadInt(const std::string& file) const {
    const std::string text = Read(file);
    return text.empty() ? -1 : std::strtoll(text.c_str(), nullptr, 10);
  }
  bool Write(const std::string& file, const std::string& value) const {
    std::ofstream out(path_ + "/" + file);
    out << value;
    out.flush();
    return static_cast<bool>(out);
  }

  const std::string path_;
};

}  // namespace smoothd::reliability

#endif  // SMOOTHD_TESTS_RELIABILITY_MEMORY_LIMITS_H_
