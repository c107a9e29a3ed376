// The memory pool (server/memory_pool.h): what fits is granted, what does not waits its bounded
// time and is refused with a retry hint, what never fits is refused without one. Expected
// values: byte counts chosen here, and google.rpc's RetryInfo as the pool writes it.
#include "server/memory_pool.h"

#include <atomic>
#include <chrono>
#include <thread>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server {
namespace {

constexpr int64_t kMiB = 1 << 20;

TEST(MemoryPoolTest, GrantsWhatFitsAndGivesItBack) {
  int64_t last_seen = -1;
  MemoryPool pool(10 * kMiB, [&](int64_t reserved) { last_seen = reserved; });
  {
    MemoryPool::Reservation a(pool), b(pool);
    ASSERT_TRUE(a.GrowTo(4 * kMiB, "a").ok());
    ASSERT_TRUE(b.GrowTo(6 * kMiB, "b").ok());
    EXPECT_EQ(pool.reserved(), 10 * kMiB);
    EXPECT_EQ(last_seen, 10 * kMiB);
    EXPECT_TRUE(a.GrowTo(3 * kMiB, "a").ok());  // Smaller than held: nothing changes.
    EXPECT_EQ(a.bytes(), 4 * kMiB);
    a.Release();
    EXPECT_EQ(pool.reserved(), 6 * kMiB);
    EXPECT_EQ(a.bytes(), 0);
  }
  EXPECT_EQ(pool.reserved(), 0);
  EXPECT_EQ(last_seen, 0);
}

TEST(MemoryPoolTest, RefusesWhatDoesNotFitWithARetryHint) {
  MemoryPool pool(10 * kMiB);
  MemoryPool::Reservation a(pool), b(pool);
  ASSERT_TRUE(a.GrowTo(8 * kMiB, "a").ok());
  const grpc::Status s = b.GrowTo(3 * kMiB, "this clip (1 frames x 1 channels)");
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(s.error_message(),
            "server busy: this clip (1 frames x 1 channels) needs 3.0 MiB of memory and 2.0 MiB "
            "of 10.0 MiB is free; retry later");
  EXPECT_EQ(testing::RetryDelayMs(s), absl::ToInt64Milliseconds(kMemoryRetryDelay));
  EXPECT_EQ(b.bytes(), 0);  // Unchanged by the refusal.
  EXPECT_EQ(pool.reserved(), 8 * kMiB);
  // Growing one's own reservation counts what it already holds as its own.
  ASSERT_TRUE(b.GrowTo(2 * kMiB, "b").ok());
  const grpc::Status more = b.GrowTo(3 * kMiB, "b");
  EXPECT_EQ(more.error_message(),
            "server busy: b needs 3.0 MiB of memory and 2.0 MiB of 10.0 MiB is free; retry later");
}

TEST(MemoryPoolTest, WhatCanNeverFitIsRefusedAtOnceWithoutAHint) {
  MemoryPool pool(10 * kMiB);
  MemoryPool::Reservation a(pool);
  const absl::Time start = absl::Now();
  const grpc::Status s = a.GrowTo(11 * kMiB, "this clip", absl::Seconds(30));
  EXPECT_LT(absl::Now() - start, absl::Seconds(10));  // Not the 30 s wait: it cannot help.
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(s.error_message(),
            "this clip needs 11.0 MiB, more than the server's whole memory budget (10.0 MiB, "
            "--memory_budget); send a smaller clip, or in parts");
  EXPECT_EQ(testing::RetryDelayMs(s), -1);
}

TEST(MemoryPoolTest, AWaitingGrowthGoesOnWhenAnotherReleases) {
  MemoryPool pool(10 * kMiB);
  auto a = std::make_unique<MemoryPool::Reservation>(pool);
  ASSERT_TRUE(a->GrowTo(8 * kMiB, "a").ok());
  std::atomic<bool> granted{false};
  std::thread waiter([&] {
    MemoryPool::Reservation b(pool);
    granted = b.GrowTo(5 * kMiB, "b", absl::Seconds(60)).ok();
  });
  // The waiter cannot have its 5 MiB while a holds 8: release a, and it must be granted.
  absl::SleepFor(absl::Milliseconds(50));
  EXPECT_FALSE(granted.load());
  a.reset();
  waiter.join();
  EXPECT_TRUE(granted.load());
  EXPECT_EQ(pool.reserved(), 0);
}

TEST(MemoryPoolTest, AWaitEndsWhenTheCallIsCancelled) {
  MemoryPool pool(10 * kMiB);
  MemoryPool::Reservation a(pool), b(pool);
  ASSERT_TRUE(a.GrowTo(8 * kMiB, "a").ok());
  std::atomic<bool> cancelled{false};
  std::thread canceller([&] {
    absl::SleepFor(absl::Milliseconds(50));
    cancelled = true;
  });
  const absl::Time start = absl::Now();
  const grpc::Status s =
      b.GrowTo(5 * kMiB, "b", absl::Seconds(60), [&] { return cancelled.load(); });
  canceller.join();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(absl::Now() - start, absl::Seconds(30));
  EXPECT_EQ(b.bytes(), 0);
}

TEST(MemoryPoolTest, NoCapacityMeansNoLimitButStillCounts) {
  MemoryPool pool(0);
  MemoryPool::Reservation a(pool);
  ASSERT_TRUE(a.GrowTo(int64_t{1} << 40, "a").ok());
  EXPECT_EQ(pool.reserved(), int64_t{1} << 40);
}

}  // namespace
}  // namespace smoothd::server
