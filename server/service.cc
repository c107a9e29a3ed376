#include "server/service.h"

#include <malloc.h>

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

// What a client refused for max_concurrent_streams is told to wait before it retries.
constexpr absl::Duration kBusyRetryDelay = absl::Milliseconds(500);

// A call's fixed share of the memory budget besides its session's: the reactor, its contexts,
// the parsing of a small message, and what gRPC's transport holds of it: its receive window
// (kStreamWindowBytes) and the response being sent (at most a ClipSession chunk, 1 MiB).
constexpr int64_t kCallBytes = (64 << 10) + kStreamWindowBytes + (1 << 20);

// The messages a call holds at once, as multiples of the largest request it has sent: the one
// being read, the one being taken, a raw chunk decoded (up to twice its bytes, from float32),
// and the response made of it.
constexpr int64_t kMessageCopies = 5;

// A call that reserved this much gives its freed memory back to the system when it ends.
constexpr int64_t kTrimAfterBytes = 16 << 20;

// Per RESOURCE_EXHAUSTED or UNAVAILABLE, the refusal reason the metrics count.
void CountRefusal(ServerMetrics& metrics, const grpc::Status& status) {
  if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) metrics.Refused("memory");
}

}  // namespace

class SmoothdService::StreamSlot {
 public:
  explicit StreamSlot(SmoothdService& service) : service_(service) {
    if (service_.draining_.load()) {
      status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                             "server is shutting down; retry on another replica");
      reason_ = "draining";
      return;
    }
    if (service_.active_.fetch_add(1) >= service_.limits_.max_concurrent_streams) {
      service_.active_.fetch_sub(1);
      status_ = RetryableExhausted(absl::StrFormat("server busy: max_concurrent_streams = %d calls "
                                                   "are under way; retry later",
                                                   service_.limits_.max_concurrent_streams),
                                   kBusyRetryDelay);
      reason_ = "concurrency";
      return;
    }
    held_ = true;
  }
  ~StreamSlot() {
    if (held_) service_.active_.fetch_sub(1);
  }
  bool held() const { return held_; }
  const grpc::Status& status() const { return status_; }
  const char* reason() const { return reason_; }  // The metrics' refusal reason.

 private:
  SmoothdService& service_;
  bool held_ = false;
  grpc::Status status_;
  const char* reason_ = "";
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
          return Sizes{session.frames(), session.channels(), session.filters(),
                       session.channels_by_filter()};
        }),
        request_id_(RequestId(*context)),
        start_(absl::Now()) {
    context->AddInitialMetadata(std::string(kRequestIdKey), request_id_);
    service.metrics_.CallStarted(method_);
    refusal_ = Authorize(*context, service.tokens_);
    if (!refusal_.ok()) {
      service.metrics_.Refused("unauthenticated");
      return;
    }
    slot_.emplace(service);
    if (!slot_->held()) {
      refusal_ = slot_->status();
      service.metrics_.Refused(slot_->reason());
      return;
    }
    watch_.emplace(service.watchdog_, context);
  }

  // What a large call freed goes back to the system once its client has the status (the
  // reactor ends after it is sent), rather than staying in malloc's arenas, whose dynamic mmap
  // threshold keeps buffers of up to 32 MiB: the budget bounds what calls reserve, and the
  // process's RSS must follow it down.
  ~Call() {
    if (trim_) malloc_trim(0);
  }

  // Not OK when the call may not run: UNAUTHENTICATED, RESOURCE_EXHAUSTED, UNAVAILABLE.
  const grpc::Status& refusal() const { return refusal_; }
  Watchdog::Watch& watch() { return *watch_; }
  MemoryPool::Reservation& memory() { return memory_; }

  // Ends the call with `status` (or, when the watchdog ended it, the idle timeout's), logged
  // and counted.
  grpc::Status End(grpc::Status status) {
    if (watch_.has_value() && watch_->timed_out()) status = service_.IdleStatus();
    const absl::Duration took = absl::Now() - start_;
    const Sizes sizes = sizes_();
    if (status.ok()) {
      for (const auto& [filter, channels] : sizes.by_filter) {
        service_.metrics_.Smoothed(filter, sizes.frames, sizes.frames * channels);
      }
    }
    if (service_.log_rpcs_) {
      LogRpc({method_, context_->peer(), sizes.frames, sizes.channels, sizes.filters, took, status,
              request_id_});
    }
    service_.metrics_.CallEnded(method_, status.error_code(), took);
    if (status.ok() && method_ == "SmoothClip") {  // The running mean: 1/8 of the newest.
      const int64_t ms = absl::ToInt64Milliseconds(took);
      int64_t mean = service_.clip_ms_.load();
      while (!service_.clip_ms_.compare_exchange_weak(mean, mean + (ms - mean) / 8)) {
      }
    }
    // The slot and the memory are free before the client has the status (a reactor lives on
    // until gRPC has sent it), so that a client that saw its call end can count on the room it
    // left.
    slot_.reset();
    trim_ = memory_.bytes() >= kTrimAfterBytes;
    memory_.Release();
    return status;
  }

 private:
  struct Sizes {
    int64_t frames, channels;
    std::string filters;
    ChannelsByFilter by_filter;
  };
  SmoothdService& service_;
  grpc::ServerContextBase* context_;
  absl::string_view method_;
  std::function<Sizes()> sizes_;
  std::string request_id_;
  absl::Time start_;
  grpc::Status refusal_;
  std::optional<StreamSlot> slot_;
  std::optional<Watchdog::Watch> watch_;
  MemoryPool::Reservation memory_{service_.memory_};
  bool trim_ = false;  // The call was large: give the freed memory back when it is gone.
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
  // A request is taken once what the call will then hold is reserved: after the header (whose
  // declared frame count reserves the whole clip at once), before a chunk.
  void TakeRequest() {
    largest_request_ = std::max(largest_request_, static_cast<int64_t>(request_.ByteSizeLong()));
    if (request_.has_header()) {
      const absl::Status s = session_.OnRequest(request_);
      if (!s.ok()) {
        std::deque<v1::SmoothClipResponse> none;
        Done(s, none);
        return;
      }
      Reserve(session_.declared_frames(), [this] { Took(absl::OkStatus()); });
      return;
    }
    const int64_t frames =
        request_.has_frames() ? session_.frames() + session_.FramesIn(request_.frames()) : 0;
    Reserve(frames, [this] { Took(session_.OnRequest(request_)); });
  }
  void Took(const absl::Status& s) {
    std::deque<v1::SmoothClipResponse> made;
    for (v1::SmoothClipResponse r; s.ok() && session_.Next(r);) made.push_back(std::move(r));
    Done(s, made);
  }
  // Grows the call's reservation to what it holds with `frames` frames in, then `next`. What
  // does not fit at once waits, up to --memory_wait, on a thread of its own (never one of the
  // pool's); what does not fit then is refused.
  template <typename Next>
  void Reserve(int64_t frames, Next next) {
    int64_t waiting = 0;  // Responses beyond the kQueued made ahead (a client not reading).
    {
      std::lock_guard<std::mutex> lock(mu_);
      waiting = static_cast<int64_t>(queue_.size()) - static_cast<int64_t>(kQueued);
    }
    const int64_t bytes = kCallBytes + kMessageCopies * largest_request_ +
                          session_.HeldBytes(frames) +
                          std::max<int64_t>(0, waiting) * session_.ResponseBytes();
    const std::string what =
        absl::StrFormat("this clip (%d frames x %d channels)", frames, session_.channels());
    const absl::Duration hint = service_.MemoryRetryDelay();
    grpc::Status s = call_.memory().GrowTo(bytes, what, absl::ZeroDuration(), nullptr, hint);
    if (s.ok()) {
      next();
      return;
    }
    if (s.error_details().empty() || service_.limits_.memory_wait <= absl::ZeroDuration()) {
      Refuse(s);
      return;
    }
    std::thread([this, bytes, what, hint, next] {
      grpc::Status s = call_.memory().GrowTo(
          bytes, what, service_.limits_.memory_wait, [this] { return context_->IsCancelled(); },
          hint);
      if (s.ok()) {
        next();
      } else {
        Refuse(s);
      }
    }).detach();
  }
  void Refuse(const grpc::Status& s) {
    CountRefusal(service_.metrics_, s);
    std::unique_lock<std::mutex> lock(mu_);
    working_ = false;
    if (!error_.has_value()) error_ = s;
    Advance(lock);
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
  int64_t largest_request_ = 0;     // Bytes, of the requests taken so far.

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
      : service_(service),
        context_(context),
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
    if (grpc::Status s = Reserve(); !s.ok()) {
      CountRefusal(service_.metrics_, s);
      End(s);
      return;
    }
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

  // Before a request is taken, what the stream will then hold: its channels' state (from the
  // configuration on) and its messages. A stream that does not fit is refused at once: it
  // would hold a gRPC thread while it waited.
  grpc::Status Reserve() {
    const int64_t size = static_cast<int64_t>(request_.ByteSizeLong());
    if (request_.has_config()) channels_ = request_.config().channels_size();
    if (size <= largest_request_ && !request_.has_config()) return grpc::Status::OK;
    largest_request_ = std::max(largest_request_, size);
    return call_.memory().GrowTo(
        kCallBytes + kMessageCopies * largest_request_ + StreamSession::HeldBytes(channels_),
        absl::StrFormat("this stream (%d channels)", channels_), absl::ZeroDuration(), nullptr,
        service_.MemoryRetryDelay());
  }

  SmoothdService& service_;
  grpc::CallbackServerContext* const context_;
  StreamSession session_;
  Call call_;  // After the session, whose sizes it logs.
  v1::StreamFilterRequest request_;
  v1::StreamFilterResponse response_;  // Filled in place, request after request.
  v1::StreamFilterResponse last_;      // The summary.
  int64_t largest_request_ = 0;        // Bytes, of the requests taken so far.
  int64_t channels_ = 0;               // Configured.
};

grpc::ServerBidiReactor<v1::StreamFilterRequest, v1::StreamFilterResponse>*
SmoothdService::StreamFilter(grpc::CallbackServerContext* context) {
  return new StreamReactor(*this, context);
}

absl::Duration SmoothdService::MemoryRetryDelay() const {
  return std::clamp(absl::Milliseconds(clip_ms_.load()), absl::Milliseconds(250),
                    absl::Seconds(30));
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
  const std::string request_id = RequestId(*context);
  context->AddInitialMetadata(std::string(kRequestIdKey), request_id);
  metrics_.CallStarted("GetCapabilities");
  grpc::Status status = Authorize(*context, tokens_);
  if (status.ok()) {
    *response = MakeCapabilities(limits_);
    response->mutable_limits()->set_memory_reserved_bytes(memory_.reserved());
  } else {
    metrics_.Refused("unauthenticated");
  }
  const absl::Duration took = absl::Now() - start;
  if (log_rpcs_) {
    LogRpc({"GetCapabilities", context->peer(), 0, 0, "", took, status, request_id});
  }
  metrics_.CallEnded("GetCapabilities", status.error_code(), took);
  return status;
}

}  // namespace smoothd::server
