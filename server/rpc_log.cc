#include "server/rpc_log.h"
#include "absl/strings/string_view.h"

#include <cstdio>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"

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

constexpr const char* kCodeNames[] = {
    "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
    "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
    "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
    "DATA_LOSS", "UNAUTHENTICATED"};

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

void LogRpc(const RpcLogEntry& e) {
  const int code = static_cast<int>(e.status.error_code());
  const char* name = code >= 0 && code <= 16 ? kCodeNames[code] : "UNKNOWN";
  std::string line = absl::StrFormat(
      "{\"ts\":\"%s\",\"event\":\"rpc\",\"method\":%s,\"peer\":%s,\"frames\":%d,"
      "\"channels\":%d,\"filter\":%s,\"duration_ms\":%.3f,\"status\":\"%s\"",
      Now(), JsonString(e.method), JsonString(e.peer), e.frames, e.channels, JsonString(e.filter),
      absl::ToDoubleMilliseconds(e.duration), name);
  if (!e.status.ok()) absl::StrAppend(&line, ",\"message\":", JsonString(e.status.error_message()));
  WriteLine(line + "}");
}

void LogEvent(absl::string_view event, absl::string_view fields_json) {
  std::string line = absl::StrFormat("{\"ts\":\"%s\",\"event\":%s", Now(), JsonString(event));
  if (!fields_json.empty()) absl::StrAppend(&line, ",", fields_json);
  WriteLine(line + "}");
}

}  // namespace smoothd::server
