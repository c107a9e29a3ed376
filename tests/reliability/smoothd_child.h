// The real smoothd binary as a child of a reliability test, seen from outside the way an
// operator sees it: its port (from the JSON "listening" line), its resident memory
// (/proc/PID/status VmRSS) and its RPC log lines, parsed. Built on tests/e2e/smoothd_process.h,
// which bounds every wait and kills the child when the test ends, whatever it did.
#ifndef SMOOTHD_TESTS_RELIABILITY_SMOOTHD_CHILD_H_
#define SMOOTHD_TESTS_RELIABILITY_SMOOTHD_CHILD_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "grpcpp/grpcpp.h"
#include "tests/e2e/smoothd_process.h"

namespace smoothd::reliability {

// One {"event":"rpc",...} line of the server's log.
struct RpcLine {
  std::string method;
  std::string status;   // "OK", "CANCELLED", ...
  std::string message;  // The error message, when not OK.
  int64_t frames = 0;
  int64_t channels = 0;
  double duration_ms = 0;
};

// Parses an rpc line; nullopt for any other line (events, non-JSON).
std::optional<RpcLine> ParseRpcLine(const std::string& line);

class SmoothdChild {
 public:
  // Starts SMOOTHD_BINARY --listen=127.0.0.1:0 `flags`... and waits (10 s at most) for its
  // "listening" line. Returns nullptr, having said why with ADD_FAILURE, if it did not start.
  // `environment` ("NAME=value") is added to the server's environment (through /usr/bin/env,
  // which execs the server in its place: same pid).
  static std::unique_ptr<SmoothdChild> Start(const std::vector<std::string>& flags = {},
                                             const std::vector<std::string>& environment = {});

  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  e2e::SmoothdProcess& process() { return *process_; }

  // A channel of its own (a separate TCP connection when `connection` differs), with no
  // client-side message size limit: the server's limits are what is tested.
  std::shared_ptr<grpc::Channel> NewChannel(int connection = 0) const;

  // VmRSS of the server in KiB; -1 once it has gone.
  int64_t RssKb() const;

  // Every rpc line logged so far, in order.
  std::vector<RpcLine> RpcLines() const;
  // The rpc lines once there are at least `count` (or, after `timeout`, the ones there are). A
  // call's line is written after its client has the status, so a test that counts lines right
  // after its last call must wait for them.
  std::vector<RpcLine> RpcLinesOnceThereAre(size_t count, std::chrono::milliseconds timeout) const;
  // The first rpc line (from the start) matching `match`, waiting up to `timeout`.
  std::optional<RpcLine> WaitForRpc(const std::function<bool(const RpcLine&)>& match,
                                    std::chrono::milliseconds timeout);
  // The last lines of stderr, for failure messages.
  std::string Tail(size_t lines = 20) const;

 private:
  SmoothdChild() = default;

  std::unique_ptr<e2e::SmoothdProcess> process_;
  pid_t pid_ = 0;
  int port_ = 0;
};

// For tests that read small differences of VmRSS: glibc's malloc with its mmap threshold pinned
// at 64 KiB, so that every large transient buffer (a request, a clip) goes back to the kernel
// when freed. With the default, dynamic threshold, the arenas keep a varying amount of freed
// memory: measured here, an idle server's VmRSS wanders over 30-47 MB between bursts of calls
// with no trend, which would hide a leak of a few MB.
inline const std::vector<std::string> kPinnedMallocEnvironment = {
    "GLIBC_TUNABLES=glibc.malloc.mmap_threshold=65536"};

// VmRSS of `pid` in KiB, from /proc/PID/status; -1 if it cannot be read.
int64_t ReadRssKb(pid_t pid);

// Samples a process's VmRSS every `period` on a thread of its own, from construction to Stop().
class RssSampler {
 public:
  struct Sample {
    double seconds;  // Since the sampler started.
    int64_t rss_kb;
  };
  RssSampler(pid_t pid, std::chrono::milliseconds period);
  ~RssSampler() { Stop(); }
  void Stop();
  std::vector<Sample> samples() const;

 private:
  const pid_t pid_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mu_;
  std::vector<Sample> samples_;  // Guarded by mu_.
  std::thread thread_;
};

// The median rss_kb of the samples taken in [from, to) seconds (the upper one of an even
// count); -1 when there is none.
int64_t MedianRssKb(const std::vector<RssSampler::Sample>& samples, double from, double to);

// Polls VmRSS every 20 ms until `done(rss_kb)` holds or `timeout` passes; the last value read.
int64_t WaitForRss(pid_t pid, const std::function<bool(int64_t)>& done,
                   std::chrono::milliseconds timeout);

}  // namespace smoothd::reliability

#endif  // SMOOTHD_TESTS_RELIABILITY_SMOOTHD_CHILD_H_
