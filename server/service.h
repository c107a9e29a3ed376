// The smoothd.v1.Smoothd service: one thin handler per RPC over ClipSession and
// StreamSession, with the concurrency limit, the memory budget, draining, the request id, the
// metrics and the RPC log.
#ifndef SMOOTHD_SERVER_SERVICE_H_
#define SMOOTHD_SERVER_SERVICE_H_

#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "grpcpp/grpcpp.h"
#include "server/limits.h"
#include "server/memory_budget.h"
#include "server/memory_pool.h"
#include "server/metrics.h"
#include "server/watchdog.h"
#include "server/worker_pool.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::server {

// SmoothClip and StreamFilter run on gRPC's callback API (a reactor a call, no thread held
// while it waits for its client); GetCapabilities on the synchronous one.
class SmoothdService final
    : public v1::Smoothd::WithCallbackMethod_SmoothClip<
          v1::Smoothd::WithCallbackMethod_StreamFilter<v1::Smoothd::Service>> {
 public:
  explicit SmoothdService(const ServerLimits& limits, bool log_rpcs = true,
                          std::vector<std::string> tokens = {})
      : limits_(limits),
        log_rpcs_(log_rpcs),
        tokens_(std::move(tokens)),
        watchdog_(limits.idle_timeout),
        memory_(limits.memory_budget,
                [this](int64_t reserved) { metrics_.SetMemory(reserved, limits_.memory_budget); }) {
    metrics_.SetMemory(0, limits_.memory_budget);
  }

  grpc::ServerBidiReactor<v1::SmoothClipRequest, v1::SmoothClipResponse>* SmoothClip(
      grpc::CallbackServerContext* context) override;
  grpc::ServerBidiReactor<v1::StreamFilterRequest, v1::StreamFilterResponse>* StreamFilter(
      grpc::CallbackServerContext* context) override;
  grpc::Status GetCapabilities(grpc::ServerContext* context,
                               const v1::GetCapabilitiesRequest* request,
                               v1::Capabilities* response) override;

  // From now on new SmoothClip and StreamFilter calls get UNAVAILABLE; those under way go on.
  // GetCapabilities still answers (it is cheap, and tells a client which limits to expect).
  void BeginDrain() { draining_.store(true); }
  int64_t active_streams() const { return active_.load(); }

  ServerMetrics& metrics() { return metrics_; }
  const MemoryPool& memory() const { return memory_; }
  // What a client refused for memory is told to wait: about the time this server's clips take
  // (a running mean of the last ones that succeeded, from 250 ms to 30 s; 1 s before the first).
  absl::Duration MemoryRetryDelay() const;

 private:
  class StreamSlot;                 // Holds one of max_concurrent_streams while a call runs.
  class Call;                       // What every streaming call does around its work.
  class StreamReactor;              // One StreamFilter call.
  class ClipReactor;                // One SmoothClip call.
  grpc::Status IdleStatus() const;  // What the log says of a call the watchdog ended.

  const ServerLimits limits_;
  const bool log_rpcs_;
  const std::vector<std::string> tokens_;  // Never logged.
  Watchdog watchdog_;
  ServerMetrics metrics_;
  MemoryPool memory_;  // The budget: what the calls in flight reserve.
  std::atomic<int64_t> clip_ms_{absl::ToInt64Milliseconds(kMemoryRetryDelay)};  // Running mean.
  std::atomic<bool> draining_{false};
  std::atomic<int64_t> active_{0};
  WorkerPool workers_{0};  // SmoothClip's work on its chunks and responses; one thread a core.
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_SERVICE_H_
