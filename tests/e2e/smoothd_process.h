// The real smoothd binary as a child process of a test: started with flags, its stderr read
// line by line (the JSON event log), signalled, and waited for; every wait is bounded, and the
// child is killed when the object goes away, whatever the test did.
#ifndef SMOOTHD_TESTS_E2E_SMOOTHD_PROCESS_H_
#define SMOOTHD_TESTS_E2E_SMOOTHD_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace smoothd::e2e {

// What a short-lived run of the binary (--help, a bad flag) printed and returned.
struct RunResult {
  std::optional<int> exit_code;  // Unset if it was killed (by a signal, or at the timeout).
  std::string output;            // stdout and stderr, interleaved.
};

// Runs `binary args...` to completion, killing it after `timeout`.
RunResult RunToCompletion(const std::string& binary, const std::vector<std::string>& args,
                          std::chrono::milliseconds timeout);

class SmoothdProcess {
 public:
  // Starts `binary args...` with stderr piped to this object (stdout goes to /dev/null).
  // Returns nullptr (and says why on stderr) if the process could not be started.
  static std::unique_ptr<SmoothdProcess> Start(const std::string& binary,
                                               const std::vector<std::string>& args);
  ~SmoothdProcess();  // SIGKILL if still running, then reaped.

  SmoothdProcess(const SmoothdProcess&) = delete;
  SmoothdProcess& operator=(const SmoothdProcess&) = delete;

  // The first stderr line (from the start) for which `match` holds, waiting up to `timeout`
  // for it; nullopt at the timeout, or when stderr closed without one.
  std::optional<std::string> WaitForLine(const std::function<bool(const std::string&)>& match,
                                         std::chrono::milliseconds timeout);
  // Every stderr line so far.
  std::vector<std::string> Lines() const;

  void Signal(int signal) const;
  // The exit code once the process has exited within `timeout`; nullopt if it is still running
  // (or was killed by a signal).
  std::optional<int> WaitForExit(std::chrono::milliseconds timeout);
  bool exited() const { return reaped_; }

 private:
  SmoothdProcess(pid_t pid, int stderr_fd);
  void ReadStderr();

  const pid_t pid_;
  const int stderr_fd_;
  bool reaped_ = false;
  int wait_status_ = 0;
  std::thread reader_;
  mutable std::mutex mu_;
  std::condition_variable changed_;
  std::vector<std::string> lines_;  // Guarded by mu_.
  bool eof_ = false;                // Guarded by mu_.
};

}  // namespace smoothd::e2e

#endif  // SMOOTHD_TESTS_E2E_SMOOTHD_PROCESS_H_
