// client/retry.h through SmoothClip: a fake smoothd in this process refuses the first calls
// RESOURCE_EXHAUSTED (with or without a google.rpc.RetryInfo in the status details, as the
// server's memory budget does), then echoes the clip back. The waits are read from a fake
// clock, never from wall time, so every expected number is exact.
#include "client/retry.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "client/args.h"
#include "client/connection.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::client {
namespace {

constexpr char kBusy[] = "memory budget: the call needs 48000000 bytes, 1000 are free";
constexpr char kTooLarge[] = "header: 200000000 samples exceed --max_clip_samples = 100000000";

google::protobuf::Duration ProtoDuration(absl::Duration d) {
  google::protobuf::Duration out;
  const int64_t nanos = absl::ToInt64Nanoseconds(d);
  out.set_seconds(nanos / 1000000000);
  out.set_nanos(static_cast<int32_t>(nanos % 1000000000));
  return out;
}

// A RESOURCE_EXHAUSTED as the server sends it: a google.rpc.Status {code 8, message, details}
// in the binary details, a RetryInfo among them when `delay` is given. `before` is packed ahead
// of the RetryInfo (a client must look through the list, not at its first entry).
grpc::Status Refusal(const std::string& message, std::optional<absl::Duration> delay,
                     const google::protobuf::Message* before = nullptr) {
  google::rpc::Status details;
  details.set_code(static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
  details.set_message(message);
  if (before != nullptr) details.add_details()->PackFrom(*before);
  if (delay) {
    google::rpc::RetryInfo info;
    *info.mutable_retry_delay() = ProtoDuration(*delay);
    details.add_details()->PackFrom(info);
  }
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, message, details.SerializeAsString());
}

// A fake smoothd.v1.Smoothd: its first `refusals` SmoothClip calls end with `refusal` (after
// one frame of answer when `answer_first`), the others echo the clip's raw float64 samples
// back with a summary.
class FakeSmoothd final : public v1::Smoothd::Service {
 public:
  int refusals = 0;
  grpc::Status refusal;
  bool answer_first = false;
  std::atomic<int> calls{0};

  grpc::Status SmoothClip(
      grpc::ServerContext*,
      grpc::ServerReaderWriter<v1::SmoothClipResponse, v1::SmoothClipRequest>* stream) override {
    const int call = calls.fetch_add(1);
    v1::SmoothClipRequest request;
    if (!stream->Read(&request) || !request.has_header()) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "no header");
    }
    const int width = request.header().channels_size();
    if (call < refusals) {
      if (answer_first) {
        v1::SmoothClipResponse response;
        response.mutable_frames()->set_frame_count(1);
        response.mutable_frames()->set_raw_encoding(v1::SAMPLE_ENCODING_FLOAT64_LE);
        response.mutable_frames()->set_raw_samples(std::string(8 * width, '\0'));
        stream->Write(response);
      }
      return refusal;
    }
    std::string raw;
    while (stream->Read(&request)) raw += request.frames().raw_samples();
    const int64_t frame_count = static_cast<int64_t>(raw.size() / 8 / width);
    v1::SmoothClipResponse response;
    v1::ClipFrames* frames = response.mutable_frames();
    frames->set_frame_count(frame_count);
    frames->set_raw_encoding(v1::SAMPLE_ENCODING_FLOAT64_LE);
    frames->set_raw_samples(raw);
    stream->Write(response);
    response.Clear();  // `frames` is gone with it.
    response.mutable_summary()->set_frames(frame_count);
    stream->Write(response);
    return grpc::Status::OK;
  }
};

// Time that passes only when slept; every sleep recorded.
class FakeClock : public Clock {
 public:
  absl::Time Now() override { return now_; }
  void Sleep(absl::Duration duration) override {
    sleeps.push_back(duration);
    now_ += duration;
  }
  std::vector<absl::Duration> sleeps;

 private:
  absl::Time now_ = absl::Now();  // Real at the start: gRPC's deadlines are taken from it.
};

class RetryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&fake_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    connection_.address = "127.0.0.1:" + std::to_string(port);
    connection_.channel = Connect(connection_.address);
    header_.set_frame_rate(120);
    header_.add_channels()->set_name("a.rx");
    header_.add_channels()->set_name("a.ry");
    header_.set_frame_count(3);
    policy_.clock = &clock_;
    policy_.on_retry = [this](const RetryNotice& notice) { notices_.push_back(notice); };
  }
  void TearDown() override { server_->Shutdown(); }

  absl::StatusOr<ClipResult> Smooth(absl::Duration timeout = absl::Seconds(30)) {
    return SmoothClip(connection_, header_, samples_, timeout, {}, nullptr, policy_);
  }

  FakeSmoothd fake_;
  std::unique_ptr<grpc::Server> server_;
  Connection connection_;
  v1::ClipHeader header_;
  const std::vector<double> samples_ = {1, 2, 3, 4, 5, 6};  // 3 frames x 2 channels.
  FakeClock clock_;
  RetryPolicy policy_;
  std::vector<RetryNotice> notices_;
};

TEST(RetryDelayTest, ReadsTheRetryInfoOfAResourceExhausted) {
  // 1 s + 250,000,000 ns, as google.protobuf.Duration carries 1.25 s.
  EXPECT_EQ(RetryDelay(Refusal(kBusy, absl::Milliseconds(1250))), absl::Milliseconds(1250));
  // Behind another detail in the list.
  google::rpc::ErrorInfo info;
  info.set_reason("MEMORY_BUDGET");
  EXPECT_EQ(RetryDelay(Refusal(kBusy, absl::Seconds(2), &info)), absl::Seconds(2));
  // A negative hint is no wait at all.
  EXPECT_EQ(RetryDelay(Refusal(kBusy, absl::Seconds(-3))), absl::ZeroDuration());
}

TEST(RetryDelayTest, TheTransportsRefusalOfANewStreamIsRetriedAfterASecond) {
  // gRPC's client reports the server transport's RST_STREAM ENHANCE_YOUR_CALM (its resource
  // quota nearly spent) as RESOURCE_EXHAUSTED with this message and no details.
  EXPECT_EQ(RetryDelay(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                    "Received RST_STREAM with error code 11")),
            kTransportRetryDelay);
  EXPECT_EQ(kTransportRetryDelay, absl::Seconds(1));
  // The same words under another code are not it.
  EXPECT_EQ(RetryDelay(grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                    "Received RST_STREAM with error code 11")),
            std::nullopt);
}

TEST(RetryDelayTest, IsNoneWithoutARetryInfoOrForAnotherCode) {
  EXPECT_EQ(RetryDelay(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, kTooLarge)),
            std::nullopt);
  google::rpc::QuotaFailure quota;
  quota.add_violations()->set_subject("max_clip_samples");
  EXPECT_EQ(RetryDelay(Refusal(kTooLarge, std::nullopt, &quota)), std::nullopt);
  EXPECT_EQ(RetryDelay(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, kBusy, "\xff\xff\xff")),
            std::nullopt);
  const grpc::Status busy = Refusal(kBusy, absl::Seconds(1));
  EXPECT_EQ(
      RetryDelay(grpc::Status(grpc::StatusCode::UNAVAILABLE, "draining", busy.error_details())),
      std::nullopt);
  EXPECT_EQ(RetryDelay(grpc::Status::OK), std::nullopt);
}

TEST(RetryLineTest, SaysWhyHowLongAndWhichAttempt) {
  EXPECT_EQ(RetryLine({.code = grpc::StatusCode::RESOURCE_EXHAUSTED,
                       .message = kBusy,
                       .wait = absl::Milliseconds(1240),
                       .attempt = 2,
                       .max_attempts = 6}),
            "server busy (RESOURCE_EXHAUSTED: memory budget: the call needs 48000000 bytes, "
            "1000 are free); retrying in 1.2 s (attempt 2 of 6)");
  EXPECT_EQ(RetryLine({.code = grpc::StatusCode::UNAVAILABLE,
                       .message = "draining",
                       .wait = absl::Milliseconds(400),
                       .attempt = 3,
                       .max_attempts = 4}),
            "server unavailable (UNAVAILABLE: draining); retrying in 0.4 s (attempt 3 of 4)");
}

TEST(RetryFlagsTest, DefaultsToFiveAndRefusesANegativeCount) {
  const std::vector<FlagSpec> specs = {RetriesFlag(false)};
  EXPECT_EQ(specs[0].default_value, "5");
  absl::StatusOr<Args> none = Args::Parse({}, specs);
  ASSERT_TRUE(none.ok()) << none.status();
  absl::StatusOr<RetryPolicy> policy = RetryPolicyFromFlags(*none, /*unavailable=*/true);
  ASSERT_TRUE(policy.ok()) << policy.status();
  EXPECT_EQ(policy->retries, 5);
  EXPECT_TRUE(policy->unavailable);
  absl::StatusOr<Args> negative = Args::Parse({"--retries", "-1"}, specs);
  ASSERT_TRUE(negative.ok()) << negative.status();
  EXPECT_EQ(RetryPolicyFromFlags(*negative, false).status().message(),
            "--retries = -1: must be >= 0");
}

TEST_F(RetryTest, ARefusedClipIsSentAgainAfterTheHintTimesTheJitter) {
  fake_.refusals = 2;
  fake_.refusal = Refusal(kBusy, absl::Milliseconds(800));
  policy_.retries = 5;
  policy_.uniform = [] { return 0.5; };  // Factor 1 + 0.5 x (1.5 - 1) = 1.25: waits of 1 s.
  absl::StatusOr<ClipResult> result = Smooth();
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->samples, samples_);  // The fake's echo of the third call.
  EXPECT_EQ(fake_.calls.load(), 3);
  EXPECT_EQ(clock_.sleeps, (std::vector<absl::Duration>{absl::Seconds(1), absl::Seconds(1)}));
  ASSERT_EQ(notices_.size(), 2u);
  EXPECT_EQ(RetryLine(notices_[0]),
            "server busy (RESOURCE_EXHAUSTED: memory budget: the call needs 48000000 bytes, "
            "1000 are free); retrying in 1.0 s (attempt 2 of 6)");
  EXPECT_EQ(notices_[1].attempt, 3);
  EXPECT_EQ(notices_[1].max_attempts, 6);
}

TEST_F(RetryTest, TheWaitIsNeverBelowTheHintNorHalfAgainAbove) {
  // The jitter's ends: uniform 0, and the largest draw below 1, for which 1 + 0.5 x draw rounds
  // to 1.5 (the range is closed in floating point). Real draws: the next test.
  fake_.refusals = 2;
  fake_.refusal = Refusal(kBusy, absl::Seconds(2));
  policy_.retries = 2;
  std::vector<double> draws = {0.0, std::nextafter(1.0, 0.0)};
  policy_.uniform = [&draws, k = 0]() mutable { return draws[k++]; };
  ASSERT_TRUE(Smooth().ok());
  ASSERT_EQ(clock_.sleeps.size(), 2u);
  EXPECT_EQ(clock_.sleeps[0], absl::Seconds(2));
  EXPECT_LE(clock_.sleeps[1], absl::Seconds(3));
  EXPECT_GT(clock_.sleeps[1], absl::Milliseconds(2999));
}

TEST_F(RetryTest, RandomJitterSpreadsTheWaitsWithinTheBounds) {
  fake_.refusals = 20;
  fake_.refusal = Refusal(kBusy, absl::Seconds(2));
  policy_.retries = 20;  // policy_.uniform empty: std::random_device-seeded draws.
  // No deadline: 20 waits of 2-3 s would pass Smooth()'s default 30 s.
  absl::StatusOr<ClipResult> result = Smooth(absl::InfiniteDuration());
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(clock_.sleeps.size(), 20u);
  absl::Duration shortest = absl::InfiniteDuration(), longest = absl::ZeroDuration();
  for (absl::Duration wait : clock_.sleeps) {
    EXPECT_GE(wait, absl::Seconds(2));  // The hint times kMinJitter = 1.
    EXPECT_LE(wait, absl::Seconds(3));  // The hint times kMaxJitter = 1.5.
    shortest = std::min(shortest, wait);
    longest = std::max(longest, wait);
  }
  // 20 uniform draws all within 0.1 of one another: probability about 20 x 0.1^19.
  EXPECT_GT(longest - shortest, absl::Milliseconds(200));
}

TEST_F(RetryTest, ARefusalWithoutRetryInfoIsFinal) {
  fake_.refusals = 1;
  fake_.refusal = Refusal(kTooLarge, std::nullopt);
  policy_.retries = 5;
  absl::StatusOr<ClipResult> result = Smooth();
  EXPECT_EQ(result.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(result.status().message(), std::string("SmoothClip: ") + kTooLarge);
  EXPECT_EQ(fake_.calls.load(), 1);
  EXPECT_TRUE(clock_.sleeps.empty());
  EXPECT_TRUE(notices_.empty());
}

TEST_F(RetryTest, NoMoreAttemptsThanRetriesAllow) {
  fake_.refusals = 100;
  fake_.refusal = Refusal(kBusy, absl::Milliseconds(100));
  policy_.retries = 3;
  policy_.uniform = [] { return 0.0; };
  absl::StatusOr<ClipResult> result = Smooth();
  EXPECT_EQ(result.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(result.status().message(), std::string("SmoothClip: ") + kBusy);
  EXPECT_EQ(fake_.calls.load(), 4);  // The first attempt and 3 retries.
  EXPECT_EQ(clock_.sleeps, std::vector<absl::Duration>(3, absl::Milliseconds(100)));
  ASSERT_EQ(notices_.size(), 3u);
  EXPECT_EQ(notices_.back().attempt, 4);
  EXPECT_EQ(notices_.back().max_attempts, 4);
}

TEST_F(RetryTest, ZeroRetriesNeverRetries) {
  fake_.refusals = 1;
  fake_.refusal = Refusal(kBusy, absl::Milliseconds(100));
  policy_.retries = 0;
  EXPECT_EQ(Smooth().status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(fake_.calls.load(), 1);
  EXPECT_TRUE(clock_.sleeps.empty());
}

TEST_F(RetryTest, NoWaitEndsPastTheDeadline) {
  // Timeout 10 s, waits of exactly 4 s (uniform 0): attempts at 0, 4 and 8 s; a third wait
  // would end at 12 s, past the deadline, so the refusal is returned after three attempts.
  fake_.refusals = 100;
  fake_.refusal = Refusal(kBusy, absl::Seconds(4));
  policy_.retries = 5;
  policy_.uniform = [] { return 0.0; };
  EXPECT_EQ(Smooth(absl::Seconds(10)).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(fake_.calls.load(), 3);
  EXPECT_EQ(clock_.sleeps, std::vector<absl::Duration>(2, absl::Seconds(4)));
}

TEST_F(RetryTest, ARefusalAfterPartOfTheAnswerIsNotRetried) {
  fake_.refusals = 1;
  fake_.refusal = Refusal(kBusy, absl::Milliseconds(100));
  fake_.answer_first = true;
  policy_.retries = 5;
  EXPECT_EQ(Smooth().status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(fake_.calls.load(), 1);
  EXPECT_TRUE(clock_.sleeps.empty());
}

TEST_F(RetryTest, UnavailableIsRetriedOnlyWhenThePolicySaysSo) {
  fake_.refusals = 2;
  fake_.refusal = grpc::Status(grpc::StatusCode::UNAVAILABLE, "draining");
  policy_.retries = 5;
  EXPECT_EQ(Smooth().status().code(), absl::StatusCode::kUnavailable);  // smoothctl smooth.
  EXPECT_EQ(fake_.calls.load(), 1);
  policy_.unavailable = true;  // smoothctl batch: kUnavailableBackoff = 0.2 s, doubling.
  fake_.calls = 0;
  ASSERT_TRUE(Smooth().ok());
  EXPECT_EQ(fake_.calls.load(), 3);
  EXPECT_EQ(clock_.sleeps,
            (std::vector<absl::Duration>{absl::Milliseconds(200), absl::Milliseconds(400)}));
  ASSERT_EQ(notices_.size(), 2u);
  EXPECT_EQ(RetryLine(notices_[1]),
            "server unavailable (UNAVAILABLE: draining); retrying in 0.4 s (attempt 3 of 6)");
}

}  // namespace
}  // namespace smoothd::client
