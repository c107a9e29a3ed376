// The server's log: one JSON line per RPC and per event on stderr, each with its time and level
// ("debug", "info", "warning", "error"), gRPC's own lines among them. An RPC's line has its
// method, request id, peer, sizes, filter, duration and status. Never samples, never
// credentials.
#ifndef SMOOTHD_SERVER_RPC_LOG_H_
#define SMOOTHD_SERVER_RPC_LOG_H_

#include <cstdint>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/time/time.h"
#include "grpcpp/server_context.h"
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
  std::string request_id;
};

// The metadata key of a call's request id, in the client's request and in the server's
// response (initial metadata).
inline constexpr absl::string_view kRequestIdKey = "x-request-id";

// The call's request id: the client's x-request-id when it sent a usable one (1 to 128
// characters of letters, digits and - _ . : /), else a new one (32 hex digits, random).
std::string RequestId(const grpc::ServerContextBase& context);

void LogRpc(const RpcLogEntry& entry);

// A server event ({"level": "info", "event": "listening", ...}): free-form key/value pairs
// already quoted.
void LogEvent(absl::string_view event, absl::string_view fields_json = "",
              absl::string_view level = "info");

// Routes gRPC's own log lines (gpr_log) into the same stream, one JSON line each:
// {"level": "error", "event": "grpc", "message": ..., "file": ..., "line": ...}.
void RouteGrpcLogs();

// JSON string literal of s (quotes and escapes).
std::string JsonString(absl::string_view s);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_RPC_LOG_H_
