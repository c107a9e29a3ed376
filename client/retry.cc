#include "client/retry.h"

#include "absl/strings/match.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace smoothd::client {

std::optional<absl::Duration> RetryDelay(const grpc::Status& status) {
  if (status.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) return std::nullopt;
  if (absl::StartsWith(status.error_message(), kTransportRefusal)) return kTransportRetryDelay;
  google::rpc::Status details;
  if (status.error_details().empty() || !details.ParseFromString(status.error_details())) {
    return std::nullopt;
  }
  for (const google::protobuf::Any& any : details.details()) {
    google::rpc::RetryInfo info;
    if (!any.Is<google::rpc::RetryInfo>() || !any.UnpackTo(&info)) continue;
    const absl::Duration delay =
        absl::Seconds(info.retry_delay().seconds()) + absl::Nanoseconds(info.retry_delay().nanos());
    return std::max(delay, absl::ZeroDuration());
  }
  return std::nullopt;
}

namespace {

class RealClock : public Clock {
 public:
  absl::Time Now() override { return absl::Now(); }
  void Sleep(absl::Duration duration) override { absl::SleepFor(duration); }
};

}  // namespace

Clock& Clock::Real() {
  static RealClock* clock = new RealClock;
  return *clock;
}

std::string RetryLine(const RetryNotice& notice) {
  const bool busy = notice.code == grpc::StatusCode::RESOURCE_EXHAUSTED;
  return absl::StrFormat(
      "server %s (%s: %s); retrying in %.1f s (attempt %d of %d)", busy ? "busy" : "unavailable",
      absl::StatusCodeToString(static_cast<absl::StatusCode>(notice.code)), notice.message,
      absl::ToDoubleSeconds(notice.wait), notice.attempt, notice.max_attempts);
}

FlagSpec RetriesFlag(bool unavailable) {
  std::string help = absl::StrFormat(
      "Retries of a call the server refused for load (RESOURCE_EXHAUSTED with a retry hint), "
      "after the hinted delay times %g to %g",
      kMinJitter, kMaxJitter);
  if (unavailable) {
    const double backoff = absl::ToDoubleSeconds(kUnavailableBackoff);
    absl::StrAppendFormat(&help, ", or of one that failed with UNAVAILABLE, after %g s, %g s, ...",
                          backoff, 2 * backoff);
  }
  absl::StrAppend(&help, "; all within --timeout. 0: never.");
  return {"retries", "N", help, absl::StrCat(kDefaultRetries)};
}

absl::StatusOr<RetryPolicy> RetryPolicyFromFlags(const Args& args, bool unavailable) {
  absl::StatusOr<long long> retries = args.GetInt("retries");
  if (!retries.ok()) return retries.status();
  if (*retries < 0) {
    return absl::InvalidArgumentError(absl::StrCat("--retries = ", *retries, ": must be >= 0"));
  }
  RetryPolicy policy;
  // Bounded so that retries + 1, the most attempts, is an int.
  policy.retries =
      static_cast<int>(std::min<long long>(*retries, std::numeric_limits<int>::max() - 1));
  policy.unavailable = unavailable;
  return policy;
}

Retrier::Retrier(const RetryPolicy& policy, absl::Duration timeout)
    : policy_(policy),
      deadline_(timeout > absl::ZeroDuration() && timeout != absl::InfiniteDuration()
                    ? policy.clock->Now() + timeout
                    : absl::InfiniteFuture()),
      random_(std::random_device{}()) {}

std::optional<absl::Duration> Retrier::Wait(const grpc::Status& status, bool answered) {
  if (attempt_ > policy_.retries) return std::nullopt;
  // A replica going away mid-answer: the whole clip is sent again, what came of it dropped.
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE && policy_.unavailable) {
    return kUnavailableBackoff * std::ldexp(1.0, attempt_ - 1);
  }
  // The server refuses before it answers: a RESOURCE_EXHAUSTED after frames is a call that
  // failed midway, not a refusal to come back from.
  if (answered) return std::nullopt;
  const std::optional<absl::Duration> hint = RetryDelay(status);
  if (!hint) return std::nullopt;
  const double u =
      policy_.uniform ? policy_.uniform() : std::uniform_real_distribution<double>()(random_);
  return *hint * (kMinJitter + (kMaxJitter - kMinJitter) * u);
}

bool Retrier::Retry(const grpc::Status& status, bool answered) {
  const std::optional<absl::Duration> wait = Wait(status, answered);
  if (!wait || policy_.clock->Now() + *wait >= deadline_) return false;
  ++attempt_;
  if (policy_.on_retry) {
    policy_.on_retry({.code = status.error_code(),
                      .message = status.error_message(),
                      .wait = *wait,
                      .attempt = attempt_,
                      .max_attempts = policy_.retries + 1});
  }
  policy_.clock->Sleep(*wait);
  return true;
}

}  // namespace smoothd::client
