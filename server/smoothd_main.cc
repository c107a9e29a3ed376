// smoothd: the motion-capture smoothing service.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "absl/flags/flag.h"
#include "absl/flags/internal/program_name.h"
#include "absl/flags/internal/usage.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "server/memory_budget.h"
#include "server/rpc_log.h"
#include "server/server.h"
#include "smoothd_version.h"

ABSL_FLAG(std::string, listen, "127.0.0.1:50051",
          "host:port to listen on. The default is loopback only; use 0.0.0.0:50051 (or [::]:50051) "
          "to serve other machines, e.g. in a container. Port 0 picks a free port (logged).");
ABSL_FLAG(int, threads, 0,
          "Most threads serving calls; each open SmoothClip or StreamFilter holds one. "
          "0 = max_concurrent_streams + 16.");
ABSL_FLAG(int64_t, max_clip_samples, smoothd::server::ServerLimits{}.max_clip_samples,
          "Most frames x channels in one SmoothClip (RESOURCE_EXHAUSTED above).");
ABSL_FLAG(int64_t, max_channels, smoothd::server::ServerLimits{}.max_channels,
          "Most channels in one clip or stream (RESOURCE_EXHAUSTED above).");
ABSL_FLAG(int64_t, max_message_bytes, smoothd::server::ServerLimits{}.max_message_bytes,
          "Largest request message in bytes; also the largest response.");
ABSL_FLAG(int64_t, max_concurrent_streams, smoothd::server::ServerLimits{}.max_concurrent_streams,
          "Most SmoothClip and StreamFilter calls at once (RESOURCE_EXHAUSTED above).");
ABSL_FLAG(absl::Duration, drain_timeout, absl::Seconds(30),
          "On SIGTERM or SIGINT: how long calls under way may take to finish before they are "
          "cancelled. Health turns NOT_SERVING and new calls are refused at once.");
ABSL_FLAG(bool, log_rpcs, true, "One JSON line per RPC on stderr.");
ABSL_FLAG(absl::Duration, idle_timeout, smoothd::server::ServerLimits{}.idle_timeout,
          "A stream that neither sends a request nor takes a response for this long is "
          "cancelled (0 = never).");
ABSL_FLAG(std::string, memory_budget, "",
          "Memory the calls in flight may hold together: bytes with a unit (800Mi, 2G, 1.5GiB) "
          "or a share (70%) of the memory the process may use (its cgroup's limit, else the "
          "machine's). Empty = 70%. Calls reserve from it, gRPC's buffers of them included; a "
          "call that does not fit waits --memory_wait, then is refused RESOURCE_EXHAUSTED with a "
          "retry hint.");
ABSL_FLAG(absl::Duration, memory_wait, smoothd::server::ServerLimits{}.memory_wait,
          "How long a SmoothClip that does not fit the memory budget waits for room before it "
          "is refused.");
ABSL_FLAG(std::string, metrics_listen, "",
          "host:port to serve Prometheus metrics on (GET /metrics); empty = none. "
          "E.g. 0.0.0.0:9090 in a container.");
ABSL_FLAG(absl::Duration, max_connection_age, absl::InfiniteDuration(),
          "Send GOAWAY to a connection this old, so that its client reconnects (and reaches "
          "replicas added since); inf = never.");
ABSL_FLAG(absl::Duration, max_connection_age_grace, absl::InfiniteDuration(),
          "After --max_connection_age, how long the connection's calls under way may take "
          "before they are cancelled; inf = as long as they need.");
ABSL_FLAG(bool, channelz, false,
          "Serve grpc.channelz.v1 (connection and call statistics, for grpcdebug) on --listen.");
ABSL_FLAG(std::string, tls_cert, "",
          "PEM certificate chain: serve TLS (with --tls_key); plaintext otherwise.");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert.");
ABSL_FLAG(std::string, tls_client_ca, "",
          "PEM CA bundle: require mutual TLS, clients presenting a certificate it signed.");
ABSL_FLAG(std::string, auth_token_file, "",
          "File of bearer tokens (one a line): smoothd.v1 calls must send metadata "
          "\"authorization: Bearer <token>\" (UNAUTHENTICATED otherwise); health stays open.");

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "smooths motion-capture signals over gRPC (smoothd.v1.Smoothd, health, "
      "reflection).\nUsage: smoothd [--listen=127.0.0.1:50051] [flags]");
  // The help's first line names the program: abseil learns its name only in ParseCommandLine,
  // which exits 1 after --help (asking for help is not a failure) and would say "UNKNOWN".
  absl::flags_internal::SetProgramInvocationName("smoothd");
  absl::FlagsUsageConfig config;
  config.normalize_filename = [](absl::string_view) -> std::string { return "smoothd"; };
  absl::SetFlagsUsageConfig(config);
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-help") == 0 ||
        std::strcmp(argv[i], "-h") == 0) {
      absl::flags_internal::FlagsHelp(std::cout, "smoothd",
                                      absl::flags_internal::HelpFormat::kHumanReadable,
                                      absl::ProgramUsageMessage());
      return 0;
    }
    if (std::strcmp(argv[i], "--version") == 0 || std::strcmp(argv[i], "-version") == 0) {
      std::printf("smoothd %s\n", SMOOTHD_VERSION);
      return 0;
    }
  }
  absl::ParseCommandLine(argc, argv);
  smoothd::server::RouteGrpcLogs();

  // Block the stop signals before any thread starts, then wait for them on this thread.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  smoothd::server::ServerOptions options;
  options.listen = absl::GetFlag(FLAGS_listen);
  options.threads = absl::GetFlag(FLAGS_threads);
  options.limits.max_clip_samples = absl::GetFlag(FLAGS_max_clip_samples);
  options.limits.max_channels = absl::GetFlag(FLAGS_max_channels);
  options.limits.max_message_bytes = absl::GetFlag(FLAGS_max_message_bytes);
  options.limits.max_concurrent_streams = absl::GetFlag(FLAGS_max_concurrent_streams);
  options.log_rpcs = absl::GetFlag(FLAGS_log_rpcs);
  options.limits.idle_timeout = absl::GetFlag(FLAGS_idle_timeout);
  options.tls = {absl::GetFlag(FLAGS_tls_cert), absl::GetFlag(FLAGS_tls_key),
                 absl::GetFlag(FLAGS_tls_client_ca)};
  if (const std::string path = absl::GetFlag(FLAGS_auth_token_file); !path.empty()) {
    absl::StatusOr<std::vector<std::string>> tokens = smoothd::server::ReadTokenFile(path);
    if (!tokens.ok()) {
      std::fprintf(stderr, "smoothd: %s\n", std::string(tokens.status().message()).c_str());
      return 2;
    }
    options.tokens = *std::move(tokens);
  }
  absl::StatusOr<smoothd::server::MemoryBudget> budget =
      smoothd::server::ResolveMemoryBudget(absl::GetFlag(FLAGS_memory_budget));
  if (!budget.ok()) {
    std::fprintf(stderr, "smoothd: %s\n", std::string(budget.status().message()).c_str());
    return 2;
  }
  options.limits.memory_budget = budget->bytes;
  options.limits.memory_budget_source = budget->source;
  options.limits.memory_wait = absl::GetFlag(FLAGS_memory_wait);
  options.metrics_listen = absl::GetFlag(FLAGS_metrics_listen);
  options.max_connection_age = absl::GetFlag(FLAGS_max_connection_age);
  options.max_connection_age_grace = absl::GetFlag(FLAGS_max_connection_age_grace);
  options.channelz = absl::GetFlag(FLAGS_channelz);
  if (options.limits.memory_wait < absl::ZeroDuration() ||
      options.max_connection_age <= absl::ZeroDuration() ||
      options.max_connection_age_grace < absl::ZeroDuration()) {
    std::fprintf(stderr,
                 "smoothd: --memory_wait and --max_connection_age_grace must be >= 0, "
                 "--max_connection_age > 0\n");
    return 2;
  }
  const absl::Duration drain = absl::GetFlag(FLAGS_drain_timeout);
  for (auto [name, value] :
       {std::pair{"max_clip_samples", options.limits.max_clip_samples},
        std::pair{"max_channels", options.limits.max_channels},
        std::pair{"max_message_bytes", options.limits.max_message_bytes},
        std::pair{"max_concurrent_streams", options.limits.max_concurrent_streams}}) {
    if (value <= 0) {
      std::fprintf(stderr, "smoothd: --%s = %lld: must be > 0\n", name,
                   static_cast<long long>(value));
      return 2;
    }
  }
  if (options.threads < 0 || drain < absl::ZeroDuration() ||
      options.limits.idle_timeout < absl::ZeroDuration()) {
    std::fprintf(stderr, "smoothd: --threads, --drain_timeout and --idle_timeout must be >= 0\n");
    return 2;
  }

  auto server = smoothd::server::SmoothdServer::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "smoothd: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  smoothd::server::LogEvent(
      "listening",
      absl::StrFormat("\"address\":%s,\"port\":%d,\"tls\":%s,\"mutual_tls\":%s,\"tokens\":%s,"
                      "\"memory_budget\":%d,\"memory_budget_source\":%s,\"metrics_port\":%d",
                      smoothd::server::JsonString((*server)->address()), (*server)->port(),
                      options.tls.enabled() ? "true" : "false",
                      options.tls.client_ca.empty() ? "false" : "true",
                      options.tokens.empty() ? "false" : "true", options.limits.memory_budget,
                      smoothd::server::JsonString(options.limits.memory_budget_source),
                      (*server)->metrics_port()));
  int signal = 0;
  sigwait(&stop_signals, &signal);
  // Logged once health says NOT_SERVING and new streams are refused, so that what a reader of
  // the log sees next is the drain.
  (*server)->Shutdown(drain, [&] {
    smoothd::server::LogEvent(
        "draining",
        absl::StrFormat("\"signal\":%s,\"active_streams\":%d,\"drain_timeout_s\":%.3f",
                        smoothd::server::JsonString(signal == SIGTERM ? "SIGTERM" : "SIGINT"),
                        (*server)->service().active_streams(), absl::ToDoubleSeconds(drain)));
  });
  smoothd::server::LogEvent("stopped");
  // Every call has ended and the port is closed: nothing is left to flush. Leave now, rather
  // than through gRPC's library shutdown, which after large calls was seen to wait ~10 s for
  // its internal deadline (tests/reliability/sigterm_under_load_test.cc) and would spend a
  // container's grace period.
  std::fflush(nullptr);
  std::_Exit(0);
}
