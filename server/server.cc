#include "server/server.h"

#include <algorithm>
#include <chrono>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "grpcpp/ext/channelz_service_plugin.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/resource_quota.h"
#include "server/memory_budget.h"

namespace smoothd::server {

namespace {
constexpr char kServiceName[] = "smoothd.v1.Smoothd";

int ClampedMilliseconds(absl::Duration d) {
  return static_cast<int>(std::clamp<int64_t>(absl::ToInt64Milliseconds(d), 1, INT32_MAX));
}
}  // namespace

absl::StatusOr<std::unique_ptr<SmoothdServer>> SmoothdServer::Start(const ServerOptions& options) {
  const size_t colon = options.listen.rfind(':');
  if (colon == std::string::npos) {
    return absl::InvalidArgumentError(
        absl::StrFormat("--listen = \"%s\": expected host:port", options.listen));
  }
  std::unique_ptr<SmoothdServer> s(new SmoothdServer);
  s->host_ = options.listen.substr(0, colon);
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options.tls);
  if (!credentials.ok()) return credentials.status();
  s->service_ = std::make_unique<SmoothdService>(options.limits, options.log_rpcs, options.tokens);

  if (!options.metrics_listen.empty()) {
    if (absl::Status m = s->service_->metrics().Serve(options.metrics_listen); !m.ok()) return m;
  }

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  // Plugins are taken when the builder is made: channelz's first.
  if (options.channelz) grpc::channelz::experimental::InitChannelzService();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, *credentials, &s->port_);
  builder.RegisterService(s->service_.get());
  const int max_bytes =
      static_cast<int>(std::min<int64_t>(options.limits.max_message_bytes, INT32_MAX));
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  // Each SmoothClip holds a thread of the synchronous server while it runs (StreamFilter's
  // reactors hold none): leave room for every allowed call plus the unary calls and the
  // pollers.
  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(options.limits.max_concurrent_streams) + 16;
  // Keepalive: the server pings an idle connection every 60 s (20 s to answer); a client may
  // ping at most every 10 s without data, and is disconnected (GOAWAY too_many_pings) after two
  // pings faster than that: keepalive abuse is refused.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 60'000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
  if (options.max_connection_age != absl::InfiniteDuration()) {
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                               ClampedMilliseconds(options.max_connection_age));
    if (options.max_connection_age_grace != absl::InfiniteDuration()) {
      builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                                 ClampedMilliseconds(options.max_connection_age_grace));
    }
  }
  if (options.channelz) builder.AddChannelArgument(GRPC_ARG_ENABLE_CHANNELZ, 1);
  grpc::ResourceQuota quota("smoothd");
  quota.SetMaxThreads(threads);
  // With a budget, what gRPC buffers of a call is bounded (a fixed receive window) and reserved
  // by the call; the quota is the last resort (server/memory_budget.h).
  if (options.limits.memory_budget > 0) {
    builder.AddChannelArgument(GRPC_ARG_HTTP2_BDP_PROBE, 0);
    builder.AddChannelArgument(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES,
                               static_cast<int>(kStreamWindowBytes));
    quota.Resize(static_cast<size_t>(options.limits.memory_budget));
  }
  builder.SetResourceQuota(quota);
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || s->port_ == 0) {
    return absl::UnavailableError(
        absl::StrFormat("--listen = \"%s\": could not listen there (in use, or not a local "
                        "address?)",
                        options.listen));
  }
  grpc::HealthCheckServiceInterface* health = s->server_->GetHealthCheckService();
  health->SetServingStatus(true);
  health->SetServingStatus(kServiceName, true);
  return s;
}

std::string SmoothdServer::address() const { return absl::StrCat(host_, ":", port_); }

void SmoothdServer::Shutdown(absl::Duration drain_timeout,
                             const std::function<void()>& on_draining) {
  // NOT_SERVING first, while the port still answers, so that health checks see it.
  grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService();
  health->SetServingStatus(false);
  health->SetServingStatus(kServiceName, false);
  service_->BeginDrain();
  if (on_draining) on_draining();
  // Our calls get until the deadline. Streams that never end by themselves (a health Watch)
  // must not hold the process: once ours are done, the rest is cancelled at once.
  const absl::Time deadline = absl::Now() + drain_timeout;
  while (service_->active_streams() > 0 && absl::Now() < deadline) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  server_->Shutdown(std::chrono::system_clock::now());
  server_->Wait();
}

}  // namespace smoothd::server
