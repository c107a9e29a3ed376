#include "server/service.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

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

// SmoothClip, top to bottom: the header and the chunks, each handed to the worker pool as it
// is read while the next is read (no thread held while the client uploads, and gRPC's own
// threads never do a clip's work); a clip answered as it arrives (ClipSession) has its
// responses written meanwhile, however many wait, so that a client that reads only after its
// last write cannot deadlock against flow control. After the half-close the fit runs on a
// thread of its own (it may take seconds, and must not hold the pool), then the rest of the
// responses are made on the pool, at most kQueued ahead of the writes, so that a client that
// does not read holds the call where it is; then the summary and the status. One task of a
// call at a time, so its session needs no lock; the reactor's state is under mu_, and what it
// decides (read, write, work, finish) is started outside it.
class SmoothdService::ClipReactor final
    : public grpc::ServerBidiReactor<v1::SmoothClipRequest, v1::SmoothClipResponse> {
 public:
  ClipReactor(SmoothdService& service, grpc::CallbackServerContext* context)
      : service_(service),
        context_(context),
        session_(service.limits_),
        call_(service, context, "SmoothClip", session_) {
    if (!call_.refusal().ok()) {
      finished_ = true;
      Finish(call_.End(call_.refusal()));
      return;
    }
    reading_ = true;
    StartRead(&incoming_);
  }

  void OnReadDone(bool ok) override {
    std::unique_lock<std::mutex> lock(mu_);
    reading_ = false;
    if (ok) {
      call_.watch().Progress();
      read_ready_ = true;
    } else {  // The client half-closed, or the call ended under it.
      uploaded_ = true;
    }
    Advance(lock);
  }

  void OnWriteDone(bool ok) override {
    std::unique_lock<std::mutex> lock(mu_);
    writing_ = false;
    call_.watch().Progress();
    if (ok) {
      if (spare_.size() < kQueued) spare_.push_back(std::move(queue_.front()));
      queue_.pop_front();
    } else {
      gone_ = true;
    }
    Advance(lock);
  }

  void OnCancel() override {
    std::unique_lock<std::mutex> lock(mu_);
    gone_ = true;
    Advance(lock);
  }

  void OnDone() override { delete this; }

 private:
  static constexpr size_t kQueued = 2;  // Responses of about 1 MiB made ahead of the writes.

  enum class Work { kNone, kRequest, kComplete, kResponses };

  // Decides, under the lock, what comes next; starts it after. Finish comes last: the reactor
  // may be gone once it is called.
  void Advance(std::unique_lock<std::mutex>& lock) {
    if (finished_) return;
    Work work = Work::kNone;
    bool read = false;
    const v1::SmoothClipResponse* write = nullptr;
    std::optional<grpc::Status> finish;
    const bool failed = gone_ || error_.has_value();
    if (!working_ && !failed) {
      if (read_ready_) {  // The next request to the pool, and the one after it read meanwhile.
        read_ready_ = false;
        std::swap(incoming_, request_);
        work = Work::kRequest;
        read = !uploaded_;
      } else if (uploaded_ && !completing_) {
        if (call_.watch().timed_out() || Ended(*context_)) {
          error_ = grpc::Status::CANCELLED;
        } else {
          completing_ = true;
          work = Work::kComplete;
        }
      } else if (completed_ && !session_done_ && queue_.size() < kQueued) {
        work = Work::kResponses;
      }
    }
    if (work != Work::kNone) working_ = true;
    if (read) reading_ = true;
    if (!writing_ && !queue_.empty() && !gone_ && !error_.has_value()) {
      writing_ = true;
      write = &queue_.front();  // A deque keeps its elements where they are.
    }
    if (!working_ && !writing_) {
      if (gone_ || error_.has_value()) {
        finish = error_.value_or(grpc::Status(grpc::StatusCode::CANCELLED, "client went away"));
      } else if (session_done_ && queue_.empty()) {
        finish = grpc::Status::OK;
      }
    }
    if (finish.has_value()) finished_ = true;
    lock.unlock();
    if (read) StartRead(&incoming_);
    if (write != nullptr) StartWrite(write);
    switch (work) {
      case Work::kNone:
        break;
      case Work::kRequest:
        service_.workers_.Post([this] { TakeRequest(); });
        break;
      case Work::kComplete:
        // The fit holds a thread while it computes (never while it waits for the client).
        std::thread([this] { CompleteClip(); }).detach();
        break;
      case Work::kResponses:
        service_.workers_.Post([this] { MakeResponses(); });
        break;
    }
    if (finish.has_value()) Finish(call_.End(*std::move(finish)));
  }

  // The work, one task at a time. Each ends under the lock, handing over what it made.
  void TakeRequest() {
    const absl::Status s = session_.OnRequest(request_);
    std::deque<v1::SmoothClipResponse> made;
    for (v1::SmoothClipResponse r; s.ok() && session_.Next(r);) made.push_back(std::move(r));
    Done(s, made);
  }
  void CompleteClip() {
    const absl::Status s = session_.Complete([this] { return context_->IsCancelled(); });
    std::deque<v1::SmoothClipResponse> none;
    Done(s, none, /*completed=*/s.ok());
  }
  void MakeResponses() {
    std::deque<v1::SmoothClipResponse> made;  // Into the responses written before, if any.
    {
      std::lock_guard<std::mutex> lock(mu_);
      made.swap(spare_);
      made.resize(std::max<size_t>(1, kQueued - std::min(kQueued, queue_.size())));
    }
    size_t count = 0;
    while (count < made.size() && session_.Next(made[count])) ++count;
    made.resize(count);
    Done(absl::OkStatus(), made);
  }
  void Done(const absl::Status& s, std::deque<v1::SmoothClipResponse>& made,
            bool completed = false) {
    std::unique_lock<std::mutex> lock(mu_);
    working_ = false;
    if (!s.ok() && !error_.has_value()) error_ = ToGrpcStatus(s);
    if (completed) completed_ = true;
    session_done_ = session_.done();
    for (v1::SmoothClipResponse& r : made) queue_.push_back(std::move(r));
    Advance(lock);
  }

  SmoothdService& service_;
  grpc::CallbackServerContext* const context_;
  ClipSession session_;
  Call call_;                       // After the session, whose sizes it logs.
  v1::SmoothClipRequest incoming_;  // Being read.
  v1::SmoothClipRequest request_;   // Being taken by the session.

  std::mutex mu_;
  bool reading_ = false, read_ready_ = false, uploaded_ = false;
  bool working_ = false, completing_ = false, completed_ = false, session_done_ = false;
  bool writing_ = false, gone_ = false, finished_ = false;
  std::optional<grpc::Status> error_;
  std::deque<v1::SmoothClipResponse> queue_;  // The front is being written when writing_.
  std::deque<v1::SmoothClipResponse> spare_;  // Written, kept to be filled again.
};

grpc::ServerBidiReactor<v1::SmoothClipRequest, v1::SmoothClipResponse>* SmoothdService::SmoothClip(
    grpc::CallbackServerContext* context) {
  return new ClipReactor(*this, context);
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
