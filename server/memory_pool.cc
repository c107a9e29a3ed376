#include "server/memory_pool.h"

#include <algorithm>
#include <chrono>

#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "google/protobuf/duration.pb.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpcpp/support/error_details.h"

namespace smoothd::server {
namespace {

// How often a waiting growth asks whether its call has ended.
constexpr absl::Duration kWaitSlice = absl::Milliseconds(20);

std::string Mib(int64_t bytes) { return absl::StrFormat("%.1f MiB", bytes / 1048576.0); }

}  // namespace

grpc::Status RetryableExhausted(const std::string& message, absl::Duration delay) {
  google::rpc::RetryInfo retry;
  const int64_t nanos = absl::ToInt64Nanoseconds(delay);
  retry.mutable_retry_delay()->set_seconds(nanos / 1'000'000'000);
  retry.mutable_retry_delay()->set_nanos(static_cast<int32_t>(nanos % 1'000'000'000));
  google::rpc::Status details;
  details.set_code(grpc::StatusCode::RESOURCE_EXHAUSTED);
  details.set_message(message);
  details.add_details()->PackFrom(retry);
  grpc::Status status;
  grpc::SetErrorDetails(details, &status);
  return status;
}

grpc::Status MemoryRefusal(const std::string& what, int64_t needed, int64_t reserved,
                           int64_t capacity, absl::Duration retry_delay) {
  if (needed > capacity) {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrFormat("%s needs %s, more than the server's whole memory budget (%s, "
                        "--memory_budget); send a smaller clip, or in parts",
                        what, Mib(needed), Mib(capacity)));
  }
  return RetryableExhausted(
      absl::StrFormat("server busy: %s needs %s of memory and %s of %s is free; retry later", what,
                      Mib(needed), Mib(std::max<int64_t>(0, capacity - reserved)), Mib(capacity)),
      retry_delay);
}

int64_t MemoryPool::reserved() const {
  std::lock_guard<std::mutex> lock(mu_);
  return reserved_;
}

bool MemoryPool::TryTake(int64_t bytes) {
  if (capacity_ > 0 && reserved_ + bytes > capacity_) return false;
  reserved_ += bytes;
  if (on_change_) on_change_(reserved_);
  return true;
}

void MemoryPool::Release(int64_t bytes) {
  if (bytes == 0) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    reserved_ -= bytes;
    if (on_change_) on_change_(reserved_);
  }
  released_.notify_all();
}

grpc::Status MemoryPool::Reservation::GrowTo(int64_t total, const std::string& what,
                                             absl::Duration wait,
                                             const std::function<bool()>& cancelled,
                                             absl::Duration retry_delay) {
  const int64_t more = total - bytes_;
  if (more <= 0) return grpc::Status::OK;
  MemoryPool& pool = pool_;
  std::unique_lock<std::mutex> lock(pool.mu_);
  // More than the whole pool can never fit: no wait.
  if (pool.capacity_ > 0 && total > pool.capacity_) {
    return MemoryRefusal(what, total, pool.reserved_ - bytes_, pool.capacity_, retry_delay);
  }
  const absl::Time until = absl::Now() + wait;
  while (!pool.TryTake(more)) {
    if (cancelled && cancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "");
    const absl::Duration left = until - absl::Now();
    if (left <= absl::ZeroDuration()) {
      return MemoryRefusal(what, total, pool.reserved_ - bytes_, pool.capacity_, retry_delay);
    }
    pool.released_.wait_for(lock, absl::ToChronoNanoseconds(std::min(left, kWaitSlice)));
  }
  bytes_ = total;
  return grpc::Status::OK;
}

}  // namespace smoothd::server
