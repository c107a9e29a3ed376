// The memory budget and the request id through a real in-process server: a call that does not
// fit is refused RESOURCE_EXHAUSTED with a google.rpc.RetryInfo (or waits, and goes on once
// room is made), one that never fits is refused without a hint, GetCapabilities reports the
// budget, the metrics count the refusals, and every call's x-request-id comes back. Expected
// numbers: the none filter's identity (its output is its input), the budget set here, and
// kMemoryRetryDelay.
#include <atomic>
#include <chrono>
#include <thread>

#include "absl/strings/match.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/memory_budget.h"
#include "server/memory_pool.h"
#include "tests/server/test_server.h"

namespace smoothd::server {
namespace {

using testing::BitwiseEqual;
using testing::ClipRequests;

constexpr int64_t kMiB = 1 << 20;
// A budget (8 MiB) that holds one clip of kFrames x kChannels (its samples, its responses, its
// transport buffers: about 5.5 MiB) but not two.
constexpr int64_t kBudget = 8 * kMiB;
constexpr int64_t kFrames = 20000;
constexpr int64_t kChannels = 4;

ServerLimits BudgetLimits(absl::Duration wait) {
  ServerLimits limits;
  limits.memory_budget = kBudget;
  limits.memory_budget_source = "--memory_budget";
  limits.memory_wait = wait;
  return limits;
}

int64_t Reserved(v1::Smoothd::Stub& stub) {
  grpc::ClientContext context;
  testing::SetDeadline(context);
  v1::Capabilities caps;
  const grpc::Status s = stub.GetCapabilities(&context, v1::GetCapabilitiesRequest(), &caps);
  EXPECT_TRUE(s.ok()) << testing::StatusText(s);
  return caps.limits().memory_reserved_bytes();
}

// A SmoothClip that has sent its header (declaring kFrames, so the whole clip is reserved at
// once) and holds the call open until Finish().
class HeldClip {
 public:
  HeldClip(v1::Smoothd::Stub& stub, const FrameMatrix& clip)
      : requests_(ClipRequests(testing::SimpleHeader(kChannels, testing::NoneSpec(), kFrames),
                               testing::Samples(clip), 1000)) {
    testing::SetDeadline(context_);
    stream_ = stub.SmoothClip(&context_);
    EXPECT_TRUE(stream_->Write(requests_[0]));
  }
  // Sends the frames, half-closes, reads the answer.
  testing::ClipCall Finish() {
    for (size_t i = 1; i < requests_.size(); ++i) {
      if (!stream_->Write(requests_[i])) break;
    }
    stream_->WritesDone();
    testing::ClipCall call;
    for (v1::SmoothClipResponse r; stream_->Read(&r);) call.responses.push_back(r);
    call.status = stream_->Finish();
    return call;
  }

 private:
  std::vector<v1::SmoothClipRequest> requests_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SmoothClipRequest, v1::SmoothClipResponse>> stream_;
};

// Polls GetCapabilities until the calls in flight have reserved at least `bytes`.
bool WaitForReserved(v1::Smoothd::Stub& stub, int64_t bytes) {
  const absl::Time until = absl::Now() + absl::Seconds(20);
  while (absl::Now() < until) {
    if (Reserved(stub) >= bytes) return true;
    absl::SleepFor(absl::Milliseconds(5));
  }
  return false;
}

TEST(OverloadServiceTest, GetCapabilitiesReportsTheBudget) {
  testing::TestServer server(BudgetLimits(absl::Milliseconds(250)));
  grpc::ClientContext context;
  testing::SetDeadline(context);
  v1::Capabilities caps;
  ASSERT_TRUE(server.stub().GetCapabilities(&context, v1::GetCapabilitiesRequest(), &caps).ok());
  EXPECT_EQ(caps.limits().memory_budget_bytes(), kBudget);
  EXPECT_EQ(caps.limits().memory_budget_source(), "--memory_budget");
  EXPECT_DOUBLE_EQ(caps.limits().memory_wait_seconds(), 0.25);
  EXPECT_EQ(caps.limits().memory_reserved_bytes(), 0);
}

TEST(OverloadServiceTest, AClipThatDoesNotFitIsRefusedWithARetryHintAndFitsOnceRoomIsMade) {
  testing::TestServer server(BudgetLimits(absl::Milliseconds(100)));
  const FrameMatrix clip = testing::NoisyClip(kFrames, kChannels);
  HeldClip first(server.stub(), clip);
  ASSERT_TRUE(WaitForReserved(server.stub(), 1));
  const int64_t one_clip = Reserved(server.stub());
  // One clip's reservation covers its samples, the none filter's output and its responses; two
  // are more than the calls' share.
  EXPECT_GT(one_clip, kFrames * kChannels * 16);
  EXPECT_LE(one_clip, kBudget);
  EXPECT_GT(2 * one_clip, kBudget);

  const testing::ClipCall refused = testing::RunClip(
      server.stub(), testing::SimpleHeader(kChannels, testing::NoneSpec(), kFrames), clip);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << testing::StatusText(refused.status);
  EXPECT_TRUE(absl::StartsWith(refused.status.error_message(),
                               "server busy: this clip (20000 frames x 4 channels) needs "))
      << refused.status.error_message();
  EXPECT_TRUE(absl::EndsWith(refused.status.error_message(), " of 8.0 MiB is free; retry later"))
      << refused.status.error_message();
  EXPECT_EQ(testing::RetryDelayMs(refused.status), absl::ToInt64Milliseconds(kMemoryRetryDelay));
  EXPECT_TRUE(refused.responses.empty());  // Refused before any frame came back.

  const testing::ClipCall held = first.Finish();
  ASSERT_TRUE(held.status.ok()) << testing::StatusText(held.status);
  EXPECT_TRUE(BitwiseEqual(held.samples(), testing::Samples(clip)));
  EXPECT_EQ(Reserved(server.stub()), 0);  // Given back as the call ended.
  // The retry fits.
  const testing::ClipCall again = testing::RunClip(
      server.stub(), testing::SimpleHeader(kChannels, testing::NoneSpec(), kFrames), clip);
  ASSERT_TRUE(again.status.ok()) << testing::StatusText(again.status);
  EXPECT_TRUE(BitwiseEqual(again.samples(), testing::Samples(clip)));

  const std::string metrics = server.server().service().metrics().Text();
  EXPECT_TRUE(absl::StrContains(metrics, "smoothd_refusals_total{reason=\"memory\"} 1\n"))
      << metrics;
  EXPECT_TRUE(absl::StrContains(
      metrics, "smoothd_calls_total{code=\"RESOURCE_EXHAUSTED\",method=\"SmoothClip\"} 1\n"));
  EXPECT_TRUE(
      absl::StrContains(metrics, "smoothd_calls_total{code=\"OK\",method=\"SmoothClip\"} 2\n"));
  EXPECT_TRUE(absl::StrContains(metrics, "smoothd_samples_total{filter=\"none\"} 160000\n"));
  EXPECT_TRUE(absl::StrContains(metrics, "smoothd_memory_reserved_bytes 0\n"));
}

TEST(OverloadServiceTest, AWaitingClipGoesOnOnceTheOtherEnds) {
  testing::TestServer server(BudgetLimits(absl::Seconds(25)));
  const FrameMatrix clip = testing::NoisyClip(kFrames, kChannels);
  auto first = std::make_unique<HeldClip>(server.stub(), clip);
  ASSERT_TRUE(WaitForReserved(server.stub(), 1));
  const int64_t one_clip = Reserved(server.stub());
  testing::ClipCall second;
  std::thread waiter([&] {
    second = testing::RunClip(server.stub(),
                              testing::SimpleHeader(kChannels, testing::NoneSpec(), kFrames), clip);
  });
  // The second clip is waiting for room: the first's reservation is all there is.
  absl::SleepFor(absl::Milliseconds(200));
  EXPECT_EQ(Reserved(server.stub()), one_clip);
  const testing::ClipCall done = first->Finish();
  waiter.join();
  ASSERT_TRUE(done.status.ok()) << testing::StatusText(done.status);
  ASSERT_TRUE(second.status.ok()) << testing::StatusText(second.status);
  EXPECT_TRUE(BitwiseEqual(second.samples(), testing::Samples(clip)));
}

TEST(OverloadServiceTest, AClipLargerThanTheWholeBudgetIsRefusedWithoutAHint) {
  testing::TestServer server(BudgetLimits(absl::Seconds(25)));
  const absl::Time start = absl::Now();
  const testing::ClipCall call = testing::RunClipRequests(
      server.stub(),
      {testing::HeaderRequest(testing::SimpleHeader(100, testing::NoneSpec(), 60000))});
  EXPECT_LT(absl::Now() - start, absl::Seconds(20));  // Not made to wait: waiting cannot help.
  EXPECT_EQ(call.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StartsWith(call.status.error_message(),
                               "this clip (60000 frames x 100 channels) needs "))
      << call.status.error_message();
  EXPECT_TRUE(absl::EndsWith(call.status.error_message(),
                             ", more than the server's whole memory budget (8.0 MiB, "
                             "--memory_budget); send a smaller clip, or in parts"))
      << call.status.error_message();
  EXPECT_EQ(testing::RetryDelayMs(call.status), -1);
}

TEST(OverloadServiceTest, AClipWithoutADeclaredCountReservesAsItsChunksArrive) {
  testing::TestServer server(BudgetLimits(absl::Milliseconds(100)));
  // Undeclared, the clip is reserved chunk by chunk: 5x the frames that fit declared is refused
  // part-way, before its samples are held, once its reservation would be more than the whole
  // budget (so without a retry hint). A centered moving average answers only at the end, so
  // nothing has come back.
  const v1::FilterSpec centered = testing::MovingAverageSpec(5, v1::WINDOW_TYPE_CENTERED);
  const FrameMatrix clip = testing::NoisyClip(5 * kFrames, kChannels);
  const testing::ClipCall call =
      testing::RunClip(server.stub(), testing::SimpleHeader(kChannels, centered), clip);
  EXPECT_EQ(call.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << testing::StatusText(call.status);
  EXPECT_TRUE(
      absl::StrContains(call.status.error_message(), "more than the server's whole memory budget"))
      << call.status.error_message();
  EXPECT_EQ(testing::RetryDelayMs(call.status), -1);
  EXPECT_TRUE(call.responses.empty());
  EXPECT_EQ(Reserved(server.stub()), 0);
  // One that fits goes through, with the same answer as a server without a budget gives.
  const FrameMatrix fits = testing::NoisyClip(kFrames, kChannels);
  const testing::ClipCall ok =
      testing::RunClip(server.stub(), testing::SimpleHeader(kChannels, centered), fits);
  ASSERT_TRUE(ok.status.ok()) << testing::StatusText(ok.status);
  testing::TestServer unbudgeted;
  const testing::ClipCall reference =
      testing::RunClip(unbudgeted.stub(), testing::SimpleHeader(kChannels, centered), fits);
  ASSERT_TRUE(reference.status.ok()) << testing::StatusText(reference.status);
  EXPECT_TRUE(BitwiseEqual(ok.samples(), reference.samples()));
}

TEST(OverloadServiceTest, AStreamThatDoesNotFitIsRefusedWithARetryHint) {
  testing::TestServer server(BudgetLimits(absl::Milliseconds(100)));
  const FrameMatrix clip = testing::NoisyClip(kFrames, kChannels);
  HeldClip first(server.stub(), clip);
  ASSERT_TRUE(WaitForReserved(server.stub(), 1));
  // 1000 channels of stream state (4 KiB each) do not fit beside the clip.
  testing::StreamCall stream(server.stub());
  stream.Config(testing::SimpleConfig(1000, testing::KalmanSpec()));
  const grpc::Status s = stream.Close();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << testing::StatusText(s);
  EXPECT_TRUE(
      absl::StartsWith(s.error_message(), "server busy: this stream (1000 channels) needs "))
      << s.error_message();
  EXPECT_EQ(testing::RetryDelayMs(s), absl::ToInt64Milliseconds(kMemoryRetryDelay));
  ASSERT_TRUE(first.Finish().status.ok());
  // A small stream fits beside nothing at all.
  testing::StreamCall small(server.stub());
  small.Config(testing::SimpleConfig(3, testing::KalmanSpec()));
  EXPECT_TRUE(small.Close().ok());
}

TEST(OverloadServiceTest, TheConcurrencyLimitsRefusalCarriesAHintToo) {
  ServerLimits limits;
  limits.max_concurrent_streams = 1;
  testing::TestServer server(limits);
  testing::StreamCall holder(server.stub());
  holder.Config(testing::SimpleConfig(1, testing::KalmanSpec()));
  testing::StreamCall refused(server.stub());
  refused.Config(testing::SimpleConfig(1, testing::KalmanSpec()));
  const grpc::Status s = refused.Close();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(s.error_message(),
            "server busy: max_concurrent_streams = 1 calls are under way; retry later");
  EXPECT_EQ(testing::RetryDelayMs(s), 500);
  EXPECT_TRUE(holder.Close().ok());
  EXPECT_TRUE(absl::StrContains(server.server().service().metrics().Text(),
                                "smoothd_refusals_total{reason=\"concurrency\"} 1\n"));
}

std::string ReturnedRequestId(v1::Smoothd::Stub& stub, const std::string& sent) {
  grpc::ClientContext context;
  testing::SetDeadline(context);
  if (!sent.empty()) context.AddMetadata("x-request-id", sent);
  v1::Capabilities caps;
  EXPECT_TRUE(stub.GetCapabilities(&context, v1::GetCapabilitiesRequest(), &caps).ok());
  auto it = context.GetServerInitialMetadata().find("x-request-id");
  if (it == context.GetServerInitialMetadata().end()) return "<none>";
  return std::string(it->second.data(), it->second.size());
}

TEST(OverloadServiceTest, TheRequestIdComesBack) {
  testing::TestServer server;
  EXPECT_EQ(ReturnedRequestId(server.stub(), "job-17/clip:3.c3d_A"), "job-17/clip:3.c3d_A");
  // None sent, or one unusable in a log (a space, or too long): a new one of 32 hex digits.
  for (const std::string& sent : {std::string(), std::string("has space"), std::string(129, 'a')}) {
    const std::string id = ReturnedRequestId(server.stub(), sent);
    EXPECT_EQ(id.size(), 32u) << id;
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos) << id;
  }
  EXPECT_NE(ReturnedRequestId(server.stub(), ""), ReturnedRequestId(server.stub(), ""));
  // A streaming call's too, on a refusal as on success.
  grpc::ClientContext context;
  testing::SetDeadline(context);
  context.AddMetadata("x-request-id", "stream-1");
  auto stream = server.stub().SmoothClip(&context);
  stream->WritesDone();
  v1::SmoothClipResponse r;
  while (stream->Read(&r)) {
  }
  EXPECT_FALSE(stream->Finish().ok());  // No header: FAILED_PRECONDITION or INVALID_ARGUMENT.
  auto it = context.GetServerInitialMetadata().find("x-request-id");
  ASSERT_NE(it, context.GetServerInitialMetadata().end());
  EXPECT_EQ(std::string(it->second.data(), it->second.size()), "stream-1");
}

}  // namespace
}  // namespace smoothd::server
