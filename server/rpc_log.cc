#include "server/rpc_log.h"
#include "absl/strings/string_view.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "absl/random/random.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "grpc/support/log.h"
#include "server/code_name.h"

namespace smoothd::server {
namespace {

std::mutex& LogMutex() {
  static std::mutex* mu = new std::mutex;
  return *mu;
}

void WriteLine(const std::string& line) {
  std::lock_guard<std::mutex> lock(LogMutex());
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

std::string Now() {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(), absl::UTCTimeZone());
}

}  // namespace

std::string JsonString(absl::string_view s) {
  std::string out = "\"";
  for (char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          out += absl::StrFormat("\\u%04x", static_cast<int>(ch));
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

namespace {

// An RPC's level: "error" for what the server got wrong, "warning" for what an operator should
// watch (refusals, deadlines), "info" for the rest (the client's own mistakes among them).
const char* RpcLevel(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::DATA_LOSS:
    case grpc::StatusCode::UNIMPLEMENTED:
      return "error";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "warning";
    default:
      return "info";
  }
}

bool UsableRequestId(absl::string_view id) {
  if (id.empty() || id.size() > 128) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ||
           c == ':' || c == '/';
  });
}

void LogGrpcLine(gpr_log_func_args* args) {
  const char* level = args->severity == GPR_LOG_SEVERITY_ERROR  ? "error"
                      : args->severity == GPR_LOG_SEVERITY_INFO ? "info"
                                                                : "debug";
  const char* file = args->file != nullptr ? args->file : "";
  if (const char* slash = std::strrchr(file, '/'); slash != nullptr) file = slash + 1;
  WriteLine(absl::StrFormat(
      "{\"ts\":\"%s\",\"level\":\"%s\",\"event\":\"grpc\",\"message\":%s,\"file\":%s,"
      "\"line\":%d}",
      Now(), level, JsonString(args->message != nullptr ? args->message : ""), JsonString(file),
      args->line));
}

}  // namespace

std::string RequestId(const grpc::ServerContextBase& context) {
  const auto& metadata = context.client_metadata();
  if (auto it = metadata.find(std::string(kRequestIdKey)); it != metadata.end()) {
    const absl::string_view id(it->second.data(), it->second.size());
    if (UsableRequestId(id)) return std::string(id);
  }
  thread_local absl::BitGen bits;
  return absl::StrFormat("%016x%016x", absl::Uniform<uint64_t>(bits),
                         absl::Uniform<uint64_t>(bits));
}

void RouteGrpcLogs() { gpr_set_log_function(LogGrpcLine); }

void LogRpc(const RpcLogEntry& e) {
  std::string line = absl::StrFormat(
      "{\"ts\":\"%s\",\"level\":\"%s\",\"event\":\"rpc\",\"method\":%s,"
      "\"request_id\":%s,\"peer\":%s,\"frames\":%d,\"channels\":%d,\"filter\":%s,"
      "\"duration_ms\":%.3f,\"status\":\"%s\"",
      Now(), RpcLevel(e.status.error_code()), JsonString(e.method), JsonString(e.request_id),
      JsonString(e.peer), e.frames, e.channels, JsonString(e.filter),
      absl::ToDoubleMilliseconds(e.duration), CodeName(e.status.error_code()));
  if (!e.status.ok()) absl::StrAppend(&line, ",\"message\":", JsonString(e.status.error_message()));
  WriteLine(line + "}");
}

void LogEvent(absl::string_view event, absl::string_view fields_json, absl::string_view level) {
  std::string line = absl::StrFormat("{\"ts\":\"%s\",\"level\":%s,\"event\":%s", Now(),
                                     JsonString(level), JsonString(event));
  if (!fields_json.empty()) absl::StrAppend(&line, ",", fields_json);
  WriteLine(line + "}");
}

}  // namespace smoothd::server
