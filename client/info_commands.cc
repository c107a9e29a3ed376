// smoothctl health and smoothctl capabilities.
#include <cstdio>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/time.h"
#include "client/command_line.h"
#include "client/commands.h"
#include "client/connection.h"
#include "client/exit_codes.h"
#include "client/results_table.h"
#include "client/table.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace smoothd::client {
namespace {}  // namespace

std::vector<FlagSpec> ConnectionFlags() {
  return {{"server", "HOST:PORT", "The smoothd server.",
           absl::StrCat("$SMOOTHD_SERVER, else ", kDefaultServer), false},
          {"timeout", "DURATION", "Deadline of each call (e.g. 30s, 5m).", "60s"},
          {"tls-ca", "FILE", "Use TLS; verify the server against this PEM CA bundle.", "plaintext",
           false},
          {"tls-cert", "FILE", "Mutual TLS: the client's PEM certificate (with --tls-key).", ""},
          {"tls-key", "FILE", "Mutual TLS: the client's PEM private key.", ""},
          {"token-file", "FILE", "Send the bearer token in FILE with every call.", ""}};
}

int RunHealth(const Words& words) {
  std::vector<FlagSpec> specs = ConnectionFlags();
  specs.push_back({"service", "NAME", "The service to ask about (\"\" = the whole server).", ""});
  ParsedCommand cmd;
  int code = 0;
  if (!ParseCommand(words, specs,
                    "Usage: smoothctl health [flags]\n\nAsks the server's grpc.health.v1 service. "
                    "Prints SERVING and exits 0 when it serves; exits 3 otherwise.\n",
                    0, 0, cmd, code)) {
    return code;
  }
  const Args& args = cmd.args;
  const absl::Duration timeout = cmd.timeout;
  absl::StatusOr<Connection> connection = ConnectFromFlags(args);
  if (!connection.ok()) {
    std::fprintf(stderr, "smoothctl health: %s\n",
                 std::string(connection.status().message()).c_str());
    return kExitUsage;
  }
  const std::string address = connection->address;
  auto stub = grpc::health::v1::Health::NewStub(connection->channel);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(args.Get("service"));
  grpc::health::v1::HealthCheckResponse response;
  auto context = connection->Context(timeout);
  const grpc::Status status = stub->Check(context.get(), request, &response);
  if (!status.ok()) {
    std::fprintf(stderr, "smoothctl health: %s: %s\n", address.c_str(),
                 status.error_message().c_str());
    std::printf("UNREACHABLE\n");
    return kExitServer;
  }
  const std::string name =
      grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
  std::printf("%s\n", name.c_str());
  return response.status() == grpc::health::v1::HealthCheckResponse::SERVING ? kExitOk
                                                                             : kExitServer;
}

int RunCapabilities(const Words& words) {
  std::vector<FlagSpec> specs = ConnectionFlags();
  specs.push_back({"json", "", "Print the Capabilities message as JSON.", ""});
  ParsedCommand cmd;
  int code = 0;
  if (!ParseCommand(words, specs,
                    "Usage: smoothctl capabilities [flags]\n\nThe server's filters, their "
                    "parameters (ranges, defaults), its limits and version.\n",
                    0, 0, cmd, code)) {
    return code;
  }
  const Args& args = cmd.args;
  const absl::Duration timeout = cmd.timeout;
  absl::StatusOr<Connection> connection = ConnectFromFlags(args);
  if (!connection.ok()) {
    std::fprintf(stderr, "smoothctl capabilities: %s\n",
                 std::string(connection.status().message()).c_str());
    return kExitUsage;
  }
  const std::string address = connection->address;
  auto stub = v1::Smoothd::NewStub(connection->channel);
  v1::Capabilities caps;
  auto context = connection->Context(timeout);
  const grpc::Status status = stub->GetCapabilities(context.get(), {}, &caps);
  if (!status.ok()) {
    std::fprintf(stderr, "smoothctl capabilities: %s: %s\n", address.c_str(),
                 status.error_message().c_str());
    return kExitServer;
  }
  if (args.Has("json")) {
    std::printf("%s", ToJson(caps).c_str());
    return kExitOk;
  }
  std::printf("smoothd %s at %s\n", caps.version().c_str(), address.c_str());
  for (const v1::FilterInfo& f : caps.filters()) {
    std::printf("\n%s (%s%s%s): %s\n", f.name().c_str(), f.offline() ? "SmoothClip" : "",
                f.offline() && f.streaming() ? ", " : "", f.streaming() ? "StreamFilter" : "",
                f.description().c_str());
    if (f.parameters().empty()) continue;
    TextTable table({"  parameter", "type", "range", "default"});
    for (const v1::ParameterInfo& p : f.parameters()) {
      std::string range;
      if (p.has_min() || p.has_max()) {
        range =
            absl::StrCat(p.has_min() ? absl::StrCat(p.min_exclusive() ? "> " : ">= ", p.min()) : "",
                         p.has_min() && p.has_max() ? ", " : "",
                         p.has_max() ? absl::StrCat("<= ", p.max()) : "");
      } else if (!p.choices().empty()) {
        range = absl::StrJoin(p.choices(), " | ");
      }
      table.AddRow({absl::StrCat("  ", p.name()), p.type(), range, p.default_value()});
    }
    std::printf("%s", table.Render().c_str());
  }
  const v1::Limits& l = caps.limits();
  std::printf(
      "\nlimits: max_clip_samples %lld, max_channels %lld, max_message_bytes %lld, "
      "max_concurrent_streams %lld\n",
      static_cast<long long>(l.max_clip_samples()), static_cast<long long>(l.max_channels()),
      static_cast<long long>(l.max_message_bytes()),
      static_cast<long long>(l.max_concurrent_streams()));
  return kExitOk;
}

}  // namespace smoothd::client
