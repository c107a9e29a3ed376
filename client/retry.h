// Trying a call again: after a refusal for load, and (smoothctl batch) after UNAVAILABLE.
//
// A busy server refuses a call RESOURCE_EXHAUSTED with a google.rpc.RetryInfo in the status's
// binary details (the grpc-status-details-bin trailer, a serialized google.rpc.Status): "come
// back in retry_delay". Without a RetryInfo, RESOURCE_EXHAUSTED means the call will never fit
// (a clip over a hard limit) and is final. The wait is the hint times a factor drawn uniformly
// between kMinJitter and kMaxJitter, so that clients refused together do not come back together;
// the retries are bounded by a count (--retries) and by the call's deadline (--timeout).
#ifndef SMOOTHD_CLIENT_RETRY_H_
#define SMOOTHD_CLIENT_RETRY_H_

#include <functional>
#include <optional>
#include <random>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "client/args.h"
#include "grpcpp/grpcpp.h"

namespace smoothd::client {

// --retries' default: retries after the first attempt.
inline constexpr int kDefaultRetries = 5;
// The hinted delay is multiplied by a factor uniform between kMinJitter and kMaxJitter: never
// less than the server asked for, and spread over half the hint again.
inline constexpr double kMinJitter = 1.0;
inline constexpr double kMaxJitter = 1.5;
// UNAVAILABLE (a replica going away) is retried after this, doubling at each retry (0.2 s,
// 0.4 s, ...): long enough for round_robin to see the replica gone.
inline constexpr absl::Duration kUnavailableBackoff = absl::Milliseconds(200);

// gRPC's own refusal of a new stream when the server's transport is short of memory (its
// grpc::ResourceQuota nearly spent: HTTP/2 RST_STREAM ENHANCE_YOUR_CALM, which the client's gRPC
// reports as RESOURCE_EXHAUSTED with this message and no details). The call never started on the
// server: it is retried after kTransportRetryDelay.
inline constexpr absl::string_view kTransportRefusal = "Received RST_STREAM with error code 11";
inline constexpr absl::Duration kTransportRetryDelay = absl::Seconds(1);

// The retry_delay of the google.rpc.RetryInfo in a RESOURCE_EXHAUSTED status's details, or
// kTransportRetryDelay for kTransportRefusal. nullopt for any other code, for details that are
// absent or do not parse, and for details without a RetryInfo: a refusal not to retry. A
// negative delay is zero.
std::optional<absl::Duration> RetryDelay(const grpc::Status& status);

// Time as the retries see it: the real clock, or a test's.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual absl::Time Now() = 0;
  virtual void Sleep(absl::Duration duration) = 0;
  // absl::Now() and absl::SleepFor().
  static Clock& Real();
};

// A retry about to be made, told to RetryPolicy::on_retry before its wait.
struct RetryNotice {
  grpc::StatusCode code = grpc::StatusCode::OK;  // RESOURCE_EXHAUSTED or UNAVAILABLE.
  std::string message;                           // The server's (or gRPC's).
  absl::Duration wait;                           // Before the next attempt.
  int attempt = 0;                               // The attempt about to be made: 2, 3, ...
  int max_attempts = 0;                          // RetryPolicy::retries + 1.
};

// "server busy (RESOURCE_EXHAUSTED: MESSAGE); retrying in 1.2 s (attempt 2 of 6)", and
// "server unavailable (UNAVAILABLE: ...); ..." for UNAVAILABLE.
std::string RetryLine(const RetryNotice& notice);

struct RetryPolicy {
  int retries = 0;  // Attempts after the first; 0 never retries.
  // Also retry UNAVAILABLE, after kUnavailableBackoff doubling, whatever the failed attempt had
  // received (its partial answer is dropped): smoothctl batch, whose other replicas may be up.
  bool unavailable = false;
  Clock* clock = &Clock::Real();
  // Uniform in [0, 1), for the jitter; empty: a generator seeded from std::random_device.
  std::function<double()> uniform;
  // Told before each wait (the line a command prints).
  std::function<void(const RetryNotice&)> on_retry;
};

// --retries N, as smooth (`unavailable` false) and batch (true) document it.
FlagSpec RetriesFlag(bool unavailable);
// The policy --retries asks for; INVALID_ARGUMENT naming the flag for a value below 0.
absl::StatusOr<RetryPolicy> RetryPolicyFromFlags(const Args& args, bool unavailable);

// The retries of one call: after each failed attempt, whether to make another, and the wait.
class Retrier {
 public:
  // `timeout` from now (on policy.clock) is the deadline of every attempt, the retries
  // included; zero or infinite: none.
  Retrier(const RetryPolicy& policy, absl::Duration timeout);

  // When every attempt must end (absl::InfiniteFuture(): never).
  absl::Time deadline() const { return deadline_; }
  // The attempt under way: 1, then 2, ... after each Retry() that returned true.
  int attempt() const { return attempt_; }

  // After the attempt under way failed with `status`, having received `answered` responses
  // (any: a refusal comes before the first, so a RESOURCE_EXHAUSTED after one is not retried):
  // when it may be made again (a retryable status, attempts left, and the wait ending before
  // the deadline), tells on_retry, waits and returns true; else returns false at once.
  bool Retry(const grpc::Status& status, bool answered);

 private:
  std::optional<absl::Duration> Wait(const grpc::Status& status, bool answered);

  const RetryPolicy& policy_;
  absl::Time deadline_;
  int attempt_ = 1;
  std::mt19937_64 random_;  // Used when policy_.uniform is empty.
};

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_RETRY_H_
