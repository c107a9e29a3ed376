// One structured line per RPC on stderr (JSON): method, peer, sizes, filter, duration, status.
// Never samples, never credentials.
#ifndef SMOOTHD_SERVER_RPC_LOG_H_
#define SMOOTHD_SERVER_RPC_LOG_H_

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/time/time.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

struct RpcLogEntry {
  absl::string_view method;
  std::string peer;
  int64_t frames = 0;
  int64_t channels = 0;
  std::string filter;
  absl::Duration duration;
  grpc::Status status;
};

void LogRpc(const RpcLogEntry& entry);

// A server event ({"event": "listening", ...}): free-form key/value pairs already quoted.
void LogEvent(absl::string_view event, absl::string_view fields_json = "");

// JSON string literal of s (quotes and escapes).
std::string JsonString(absl::string_view s);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_RPC_LOG_H_
