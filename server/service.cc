#include "server/service.h"

#include <chrono>

#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "server/auth.h"
#include "server/capabilities.h"
#include "server/clip_session.h"
#include "server/rpc_log.h"
#include "server/status.h"
#include "server/stream_session.h"

namespace smoothd::server {

namespace {

// Read() returns false both when the client half-closes and when the call ends under it; the
// call has ended if it was cancelled or its deadline has passed (the cancellation can lag the
// failed Read by a moment).
bool Ended(const grpc::ServerContext& context) {
  return context.IsCancelled() || std::chrono::system_clock::now() >= context.deadline();
}

}  // namespace

class SmoothdService::StreamSlot {
 public:
  explicit StreamSlot(SmoothdService& service) : service_(service) {
    if (service_.draining_.load()) {
      status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                             "server is shutting down; retry on another replica");
      return;
    }
    if (service_.active_.fetch_add(1) >= service_.limits_.max_concurrent_streams) {
      service_.active_.fetch_sub(1);
      status_ = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                             absl::StrFormat("server busy: max_concurrent_streams = %d calls "
                                             "are under way; retry later",
                                             service_.limits_.max_concurrent_streams));
      return;
    }
    held_ = true;
  }
  ~StreamSlot() {
    if (held_) service_.active_.fetch_sub(1);
  }
  bool held() const { return held_; }
  const grpc::Status& status() const { return status_; }

 private:
  SmoothdService& service_;
  bool held_ = false;
  grpc::Status status_;
};

grpc::Status SmoothdService::SmoothClip(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::SmoothClipResponse, v1::SmoothClipRequest>* stream) {
  const absl::Time start = absl::Now();
  ClipSession session(limits_);
  auto finish = [&](grpc::Status status) {
    if (log_rpcs_) {
      LogRpc({"SmoothClip", context->peer(), session.frames(), session.channels(),
              session.filters(), absl::Now() - start, status});
    }
    return status;
  };
  if (grpc::Status auth = Authorize(*context, tokens_); !auth.ok()) return finish(auth);
  StreamSlot slot(*this);
  if (!slot.held()) return finish(slot.status());

  Watchdog::Watch watch(watchdog_, context);
  // Header, then chunks, until the client half-closes.
  v1::SmoothClipRequest request;
  while (stream->Read(&request)) {
    watch.Progress();
    if (absl::Status s = session.OnRequest(request); !s.ok()) return finish(ToGrpcStatus(s));
  }
  if (watch.timed_out()) return finish(IdleStatus());
  if (Ended(*context)) return finish(grpc::Status::CANCELLED);
  // Then the smoothed frames and the summary.
  absl::Status s = session.Finish(
      [&](const v1::SmoothClipResponse& response) {
        const bool written = !context->IsCancelled() && stream->Write(response);
        watch.Progress();
        return written;
      },
      [&] { return context->IsCancelled(); });
  if (watch.timed_out()) return finish(IdleStatus());
  return finish(ToGrpcStatus(s));
}

grpc::Status SmoothdService::StreamFilter(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::StreamFilterResponse, v1::StreamFilterRequest>* stream) {
  const absl::Time start = absl::Now();
  StreamSession session(limits_);
  auto finish = [&](grpc::Status status) {
    if (log_rpcs_) {
      LogRpc({"StreamFilter", context->peer(), session.frames(), session.channels(),
              session.filters(), absl::Now() - start, status});
    }
    return status;
  };
  if (grpc::Status auth = Authorize(*context, tokens_); !auth.ok()) return finish(auth);
  StreamSlot slot(*this);
  if (!slot.held()) return finish(slot.status());

  Watchdog::Watch watch(watchdog_, context);
  v1::StreamFilterRequest request;
  v1::StreamFilterResponse response;
  while (stream->Read(&request)) {
    watch.Progress();
    bool answered = false;
    if (absl::Status s = session.OnRequest(request, response, answered); !s.ok()) {
      return finish(ToGrpcStatus(s));
    }
    if (answered && !stream->Write(response)) {
      if (watch.timed_out()) return finish(IdleStatus());
      return finish(grpc::Status(grpc::StatusCode::CANCELLED, "client went away"));
    }
    watch.Progress();
  }
  if (watch.timed_out()) return finish(IdleStatus());
  if (Ended(*context)) return finish(grpc::Status::CANCELLED);
  absl::StatusOr<v1::StreamSummary> summary = session.Finish();
  if (!summary.ok()) return finish(ToGrpcStatus(summary.status()));
  v1::StreamFilterResponse last;
  *last.mutable_summary() = *std::move(summary);
  stream->Write(last);
  return finish(grpc::Status::OK);
}

grpc::Status SmoothdService::IdleStatus() const {
  return grpc::Status(grpc::StatusCode::CANCELLED,
                      absl::StrFormat("idle for over %s: no request received and no response "
                                      "taken (--idle_timeout)",
                                      absl::FormatDuration(watchdog_.idle_timeout())));
}

grpc::Status SmoothdService::GetCapabilities(grpc::ServerContext* context,
                                             const v1::GetCapabilitiesRequest* /*request*/,
                                             v1::Capabilities* response) {
  const absl::Time start = absl::Now();
  grpc::Status status = Authorize(*context, tokens_);
  if (status.ok()) *response = MakeCapabilities(limits_);
  if (log_rpcs_) {
    LogRpc({"GetCapabilities", context->peer(), 0, 0, "", absl::Now() - start, status});
  }
  return status;
}

}  // namespace smoothd::server
