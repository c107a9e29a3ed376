#include "server/service.h"

#include <chrono>
#include <functional>
#include <optional>
#include <string>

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
bool Ended(const grpc::ServerContextBase& context) {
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

// What every streaming call does around its work, written once: the bearer token checked, one
// of max_concurrent_streams held (or the call refused, busy or draining), the idle watchdog on
// it, and its line in the RPC log with the session's sizes when it ends.
class SmoothdService::Call {
 public:
  template <typename Session>
  Call(SmoothdService& service, grpc::ServerContextBase* context, absl::string_view method,
       const Session& session)
      : service_(service),
        context_(context),
        method_(method),
        sizes_([&session] {
          return Sizes{session.frames(), session.channels(), session.filters()};
        }),
        start_(absl::Now()) {
    refusal_ = Authorize(*context, service.tokens_);
    if (!refusal_.ok()) return;
    slot_.emplace(service);
    if (!slot_->held()) {
      refusal_ = slot_->status();
      return;
    }
    watch_.emplace(service.watchdog_, context);
  }

  // Not OK when the call may not run: UNAUTHENTICATED, RESOURCE_EXHAUSTED, UNAVAILABLE.
  const grpc::Status& refusal() const { return refusal_; }
  Watchdog::Watch& watch() { return *watch_; }

  // Ends the call with `status` (or, when the watchdog ended it, the idle timeout's), logged.
  grpc::Status End(grpc::Status status) {
    if (watch_.has_value() && watch_->timed_out()) status = service_.IdleStatus();
    if (service_.log_rpcs_) {
      const Sizes sizes = sizes_();
      LogRpc({method_, context_->peer(), sizes.frames, sizes.channels, sizes.filters,
              absl::Now() - start_, status});
    }
    // The slot is free before the client has the status (a reactor lives on until gRPC has
    // sent it), so that a client that saw its call end can count on the room it left.
    slot_.reset();
    return status;
  }

 private:
  struct Sizes {
    int64_t frames, channels;
    std::string filters;
  };
  SmoothdService& service_;
  grpc::ServerContextBase* context_;
  absl::string_view method_;
  std::function<Sizes()> sizes_;
  absl::Time start_;
  grpc::Status refusal_;
  std::optional<StreamSlot> slot_;
  std::optional<Watchdog::Watch> watch_;
};

grpc::Status SmoothdService::SmoothClip(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::SmoothClipResponse, v1::SmoothClipRequest>* stream) {
  ClipSession session(limits_);
  Call call(*this, context, "SmoothClip", session);
  if (!call.refusal().ok()) return call.End(call.refusal());
  // Header, then chunks, until the client half-closes.
  v1::SmoothClipRequest request;
  while (stream->Read(&request)) {
    call.watch().Progress();
    if (absl::Status s = session.OnRequest(request); !s.ok()) return call.End(ToGrpcStatus(s));
  }
  if (call.watch().timed_out() || Ended(*context)) return call.End(grpc::Status::CANCELLED);
  // Then the smoothed frames and the summary.
  absl::Status s = session.Finish(
      [&](const v1::SmoothClipResponse& response) {
        const bool written = !context->IsCancelled() && stream->Write(response);
        call.watch().Progress();
        return written;
      },
      [&] { return context->IsCancelled(); });
  return call.End(ToGrpcStatus(s));
}

// StreamFilter, top to bottom: the config, then each request answered before the next is read
// (one response in flight, so a client that never reads holds the stream to one response and
// HTTP/2 flow control does the rest), then on half-close the summary and the status.
class SmoothdService::StreamReactor final
    : public grpc::ServerBidiReactor<v1::StreamFilterRequest, v1::StreamFilterResponse> {
 public:
  StreamReactor(SmoothdService& service, grpc::CallbackServerContext* context)
      : context_(context),
        session_(service.limits_),
        call_(service, context, "StreamFilter", session_) {
    if (!call_.refusal().ok()) {
      End(call_.refusal());
      return;
    }
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // The client half-closed, or the call ended under it.
      Close();
      return;
    }
    call_.watch().Progress();
    bool answered = false;
    if (absl::Status s = session_.OnRequest(request_, response_, answered); !s.ok()) {
      End(ToGrpcStatus(s));
      return;
    }
    if (answered) {
      StartWrite(&response_);
    } else {
      StartRead(&request_);
    }
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      End(grpc::Status(grpc::StatusCode::CANCELLED, "client went away"));
      return;
    }
    call_.watch().Progress();
    StartRead(&request_);
  }

  void OnDone() override { delete this; }

 private:
  void Close() {
    if (call_.watch().timed_out() || Ended(*context_)) {
      End(grpc::Status::CANCELLED);
      return;
    }
    absl::StatusOr<v1::StreamSummary> summary = session_.Finish();
    if (!summary.ok()) {
      End(ToGrpcStatus(summary.status()));
      return;
    }
    *last_.mutable_summary() = *std::move(summary);
    StartWriteAndFinish(&last_, grpc::WriteOptions(), call_.End(grpc::Status::OK));
  }

  void End(grpc::Status status) { Finish(call_.End(std::move(status))); }

  grpc::CallbackServerContext* const context_;
  StreamSession session_;
  Call call_;  // After the session, whose sizes it logs.
  v1::StreamFilterRequest request_;
  v1::StreamFilterResponse response_;  // Filled in place, request after request.
  v1::StreamFilterResponse last_;      // The summary.
};

grpc::ServerBidiReactor<v1::StreamFilterRequest, v1::StreamFilterResponse>*
SmoothdService::StreamFilter(grpc::CallbackServerContext* context) {
  return new StreamReactor(*this, context);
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
