// The memory the calls in flight may hold together, reserved before it is held (issue 15).
// A call takes a Reservation and grows it to what it will hold next (the samples it buffers,
// its outputs, its state, its messages); a growth that does not fit waits, a bounded time, for
// other calls to release theirs, and is otherwise refused: RESOURCE_EXHAUSTED with a
// google.rpc.RetryInfo hint, before the memory is held, so that the process is never taken past
// its budget (and killed, with every call in flight on it).
#ifndef SMOOTHD_SERVER_MEMORY_POOL_H_
#define SMOOTHD_SERVER_MEMORY_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

// How long a refused client is told to wait before it retries (RetryInfo.retry_delay) when the
// caller knows no better: about the time a large clip takes to be smoothed and leave
// (docs/operations.md). The service tells it the time its clips take.
inline constexpr absl::Duration kMemoryRetryDelay = absl::Seconds(1);

// The RESOURCE_EXHAUSTED a call gets when `needed` bytes do not fit: the message names what
// `what` needs and what is free, and the status carries a RetryInfo of `retry_delay` when
// waiting can help (`needed` fits the whole budget), none when it cannot.
grpc::Status MemoryRefusal(const std::string& what, int64_t needed, int64_t reserved,
                           int64_t capacity, absl::Duration retry_delay = kMemoryRetryDelay);

// A RESOURCE_EXHAUSTED with `message` and a RetryInfo of `delay` in its details.
grpc::Status RetryableExhausted(const std::string& message, absl::Duration delay);

class MemoryPool {
 public:
  // `capacity` bytes; 0 = unbounded (every growth fits; still counted). `on_change`, when
  // given, is told the bytes reserved after every change (the metrics' gauge), under the lock.
  explicit MemoryPool(int64_t capacity, std::function<void(int64_t)> on_change = nullptr)
      : capacity_(capacity), on_change_(std::move(on_change)) {}

  int64_t capacity() const { return capacity_; }
  int64_t reserved() const;

  // What one call holds; released when destroyed. Not thread-safe itself: one call's work
  // runs one task at a time.
  class Reservation {
   public:
    explicit Reservation(MemoryPool& pool) : pool_(pool) {}
    ~Reservation() { Release(); }
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;

    int64_t bytes() const { return bytes_; }

    // Grows the reservation to `total` bytes (nothing when it holds that already), waiting up
    // to `wait` for room (`cancelled`, when given, is asked every few milliseconds: a call that
    // ends stops waiting). OK, or RESOURCE_EXHAUSTED from MemoryRefusal (CANCELLED when
    // cancelled); the reservation is unchanged when it fails.
    grpc::Status GrowTo(int64_t total, const std::string& what,
                        absl::Duration wait = absl::ZeroDuration(),
                        const std::function<bool()>& cancelled = nullptr,
                        absl::Duration retry_delay = kMemoryRetryDelay);

    // Gives it all back.
    void Release() {
      pool_.Release(bytes_);
      bytes_ = 0;
    }

   private:
    MemoryPool& pool_;
    int64_t bytes_ = 0;
  };

 private:
  bool TryTake(int64_t bytes);  // Under mu_.
  void Release(int64_t bytes);

  const int64_t capacity_;
  const std::function<void(int64_t)> on_change_;
  mutable std::mutex mu_;
  std::condition_variable released_;
  int64_t reserved_ = 0;
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_MEMORY_POOL_H_
