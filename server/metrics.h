// The server's Prometheus metrics (prometheus-cpp): what the calls did, counted as they end, and
// what the server holds now. Served as the text format at http://<--metrics_listen>/metrics when
// Serve() is called; counted either way (the service always has one). Thread-safe.
//
// Every metric is listed, with what it means and the alerts worth setting, in
// docs/operations.md.
#ifndef SMOOTHD_SERVER_METRICS_H_
#define SMOOTHD_SERVER_METRICS_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

class ServerMetrics {
 public:
  ServerMetrics();
  ~ServerMetrics();
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  // Serves GET /metrics on `listen` (host:port; port 0 picks a free one). INVALID_ARGUMENT
  // naming --metrics_listen when it is not host:port, UNAVAILABLE when it cannot listen there.
  // At most once.
  absl::Status Serve(const std::string& listen);
  int port() const;  // The port served on; 0 before Serve.

  // A call of `method` ("SmoothClip", "StreamFilter", "GetCapabilities") began: in flight.
  void CallStarted(absl::string_view method);
  // It ended with `code` after `latency`: no longer in flight, counted, its latency observed.
  void CallEnded(absl::string_view method, grpc::StatusCode code, absl::Duration latency);
  // A call smoothed `frames` frames of `samples` samples (frames x channels) with `filter`.
  void Smoothed(absl::string_view filter, int64_t frames, int64_t samples);
  // A call was refused before it ran: "memory" (the budget), "concurrency"
  // (max_concurrent_streams), "draining" (shutting down), "unauthenticated".
  void Refused(absl::string_view reason);
  // The memory the calls in flight have reserved, and the budget they reserve from.
  void SetMemory(int64_t reserved_bytes, int64_t budget_bytes);

  // The text format, as a scrape would return it (for tests and a --metrics_listen-less look).
  std::string Text() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_METRICS_H_
