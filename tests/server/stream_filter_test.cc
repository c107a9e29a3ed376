// StreamFilter through a real in-process server: every request answered in order with its
// sequence number, timestamp and frame count, the samples equal to core's streaming filters
// (ScalarKalman, TrailingMovingAverage) fed the same samples, and the final StreamSummary.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/filters/kalman.h"
#include "core/filters/moving_average.h"
#include "core/signal/metrics.h"
#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

class StreamFilterTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new TestServer(); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  v1::Smoothd::Stub& stub() { return server_->stub(); }

  static TestServer* server_;
};
TestServer* StreamFilterTest::server_ = nullptr;

// Request sizes in frames: single frames and several a request, sequence numbers that are
// the client's own (not 0, 1, 2 ...), and timestamps to be echoed.
struct Plan {
  std::vector<int64_t> frames_per_request = {1, 3, 1, 5, 2, 8};
  uint64_t Sequence(size_t i) const { return 1000 + 7 * i; }
  double Timestamp(size_t i) const { return 12.5 + 0.125 * static_cast<double>(i); }
  int64_t total() const {
    int64_t n = 0;
    for (int64_t k : frames_per_request) n += k;
    return n;
  }
};

// Runs the plan ping-pong: each request is written and its response read before the next,
// which is what "answered as soon as it is processed" allows a client to do.
struct PingPong {
  std::vector<v1::StreamFrames> answers;
  std::vector<v1::StreamFilterResponse> rest;
  grpc::Status status;
};
PingPong RunPlan(v1::Smoothd::Stub& stub, const v1::StreamConfig& config, const FrameMatrix& in,
                 const Plan& plan, bool declare_frame_count = false) {
  PingPong out;
  StreamCall call(stub);
  EXPECT_TRUE(call.Config(config));
  const int64_t channels = in.cols();
  int64_t first = 0;
  for (size_t i = 0; i < plan.frames_per_request.size(); ++i) {
    const int64_t k = plan.frames_per_request[i];
    const absl::Span<const double> samples = Samples(in).subspan(
        static_cast<size_t>(first * channels), static_cast<size_t>(k * channels));
    EXPECT_TRUE(
        call.Frames(plan.Sequence(i), plan.Timestamp(i), samples, declare_frame_count ? k : 0));
    v1::StreamFilterResponse response;
    if (!call.Read(response)) {
      ADD_FAILURE() << "no response to request " << i;
      break;
    }
    EXPECT_TRUE(response.has_frames()) << "response " << i << " is not frames";
    out.answers.push_back(response.frames());
    first += k;
  }
  out.status = call.Close(&out.rest);
  return out;
}

// The sequence, timestamp and frame count of every answer are the request's.
void ExpectBookkeeping(const PingPong& run, const Plan& plan, int64_t channels) {
  ASSERT_EQ(run.answers.size(), plan.frames_per_request.size());
  for (size_t i = 0; i < run.answers.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("response ", i));
    EXPECT_EQ(run.answers[i].sequence(), plan.Sequence(i));
    EXPECT_EQ(run.answers[i].timestamp(), plan.Timestamp(i));
    EXPECT_EQ(run.answers[i].frame_count(), plan.frames_per_request[i]);
    EXPECT_EQ(run.answers[i].samples_size(), plan.frames_per_request[i] * channels);
  }
}

std::vector<double> Joined(const PingPong& run) {
  std::vector<double> out;
  for (const v1::StreamFrames& f : run.answers)
    out.insert(out.end(), f.samples().begin(), f.samples().end());
  return out;
}

// Core's streaming filter of each channel, fed the channel's samples one at a time.
template <typename MakeFilter>
FrameMatrix CoreStream(const FrameMatrix& in, MakeFilter make) {
  FrameMatrix out(in.rows(), in.cols());
  for (int64_t c = 0; c < in.cols(); ++c) {
    auto filter = make();
    for (int64_t f = 0; f < in.rows(); ++f) out(f, c) = filter.Filter(in(f, c));
  }
  return out;
}

void ExpectSummary(const PingPong& run, const FrameMatrix& in, const FrameMatrix& out,
                   const std::string& filter, int64_t requests,
                   const ReviewThresholds& thresholds = {}) {
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  ASSERT_EQ(run.rest.size(), 1u) << "after half-close: exactly one StreamSummary";
  ASSERT_TRUE(run.rest[0].has_summary());
  const v1::StreamSummary& s = run.rest[0].summary();
  EXPECT_EQ(s.frames(), in.rows());
  EXPECT_EQ(s.requests(), requests);
  absl::StatusOr<std::vector<ChannelMetrics>> m =
      ComputeMetrics(ClipView::Of(in, 120.0), ClipView::Of(out, 120.0), thresholds);
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(s.results_size(), in.cols());
  int64_t flagged = 0;
  for (int c = 0; c < s.results_size(); ++c) {
    SCOPED_TRACE(absl::StrCat("channel ", c));
    const v1::ChannelResult& r = s.results(c);
    const ChannelMetrics& want = (*m)[static_cast<size_t>(c)];
    EXPECT_EQ(r.name(), absl::StrCat("c", c));
    EXPECT_EQ(r.filter(), filter);
    EXPECT_EQ(r.metrics().sm1_before(), want.sm1_before);
    EXPECT_EQ(r.metrics().sm2_before(), want.sm2_before);
    EXPECT_EQ(r.metrics().sm1_after(), want.sm1_after);
    EXPECT_EQ(r.metrics().sm2_after(), want.sm2_after);
    EXPECT_EQ(r.metrics().pct_sm1(), want.pct_sm1);
    EXPECT_EQ(r.metrics().pct_sm2(), want.pct_sm2);
    EXPECT_EQ(r.metrics().rms_deviation(), want.rms_deviation);
    EXPECT_EQ(r.metrics().max_abs_deviation(), want.max_abs_deviation);
    EXPECT_EQ(r.metrics().valid_samples(), want.valid_samples);
    EXPECT_EQ(r.metrics().needs_review(), want.needs_review);
    flagged += want.needs_review ? 1 : 0;
  }
  EXPECT_EQ(s.channels_needing_review(), flagged);
}

TEST_F(StreamFilterTest, KalmanAnswersEveryRequestInOrderEqualToScalarKalman) {
  const Plan plan;
  FrameMatrix in = NoisyClip(plan.total(), 3);
  in(4, 1) = NAN;  // Missing: the estimate is held (core's rule), and the stream says so.
  for (bool declare : {false, true}) {
    SCOPED_TRACE(declare ? "frame_count set in requests" : "frame_count left 0");
    const PingPong run = RunPlan(stub(), SimpleConfig(3, KalmanSpec()), in, plan, declare);
    ExpectBookkeeping(run, plan, 3);
    const FrameMatrix want = CoreStream(in, [] { return *ScalarKalman::Create(KalmanParams{}); });
    EXPECT_TRUE(BitwiseEqual(Joined(run), Samples(want)));
    ExpectSummary(run, in, want, "kalman", static_cast<int64_t>(plan.frames_per_request.size()));
  }
}

TEST_F(StreamFilterTest, PaperKalmanWithParametersEqualsScalarKalman) {
  const Plan plan;
  const FrameMatrix in = NoisyClip(plan.total(), 2);
  v1::FilterSpec spec = KalmanSpec(v1::CONVENTION_PAPER);
  spec.mutable_kalman()->set_measurement_error(0.02);
  spec.mutable_kalman()->set_initial_estimate(-0.5);
  KalmanParams params;
  params.convention = KalmanConvention::kPaper;
  params.measurement_error = 0.02;
  params.initial_estimate = -0.5;
  const PingPong run = RunPlan(stub(), SimpleConfig(2, spec), in, plan);
  ExpectBookkeeping(run, plan, 2);
  const FrameMatrix want = CoreStream(in, [&] { return *ScalarKalman::Create(params); });
  EXPECT_TRUE(BitwiseEqual(Joined(run), Samples(want)));
  ExpectSummary(run, in, want, "kalman", 6);
}

TEST_F(StreamFilterTest, TrailingMovingAverageEqualsCoreSampleForSample) {
  const Plan plan;
  FrameMatrix in = NoisyClip(plan.total(), 2);
  in(0, 0) = NAN;
  struct Case {
    const char* name;
    v1::FilterSpec spec;
    int window;
  };
  v1::FilterSpec defaults;
  defaults.mutable_moving_average();  // Unset type: TRAILING in a stream; window 3.
  for (const Case& c :
       {Case{"trailing 4", MovingAverageSpec(4, v1::WINDOW_TYPE_TRAILING, v1::CONVENTION_TEXTBOOK),
             4},
        Case{"defaults", defaults, MovingAverageParams{}.window}}) {
    SCOPED_TRACE(c.name);
    const PingPong run = RunPlan(stub(), SimpleConfig(2, c.spec), in, plan);
    ExpectBookkeeping(run, plan, 2);
    const FrameMatrix want =
        CoreStream(in, [&] { return *TrailingMovingAverage::Create(c.window); });
    EXPECT_TRUE(BitwiseEqual(Joined(run), Samples(want)));
    // And equal to the offline trailing textbook filter, which core computes with it.
    absl::StatusOr<FrameMatrix> offline = FilterMovingAverage(
        ClipView::Of(in, 120.0),
        {c.window, MovingAverageWindow::kTrailing, MovingAverageConvention::kTextbook});
    ASSERT_TRUE(offline.ok());
    EXPECT_TRUE(BitwiseEqual(Joined(run), Samples(*offline)));
    ExpectSummary(run, in, want, "moving_average", 6);
  }
}

TEST_F(StreamFilterTest, NoneEchoesTheSamplesAndOverridesApplyPerChannel) {
  // c0 none (default), c1 kalman by name, c2 (POSITION) trailing average by kind.
  v1::StreamConfig config = SimpleConfig(3, NoneSpec());
  config.mutable_channels(2)->set_kind(v1::CHANNEL_KIND_POSITION);
  v1::ChannelOverride* by_name = config.add_overrides();
  by_name->add_channels("c1");
  *by_name->mutable_filter() = KalmanSpec();
  v1::ChannelOverride* by_kind = config.add_overrides();
  by_kind->set_kind(v1::CHANNEL_KIND_POSITION);
  *by_kind->mutable_filter() = MovingAverageSpec(2, v1::WINDOW_TYPE_TRAILING);
  const Plan plan;
  const FrameMatrix in = NoisyClip(plan.total(), 3);
  const PingPong run = RunPlan(stub(), config, in, plan);
  ExpectBookkeeping(run, plan, 3);
  FrameMatrix want = in;  // c0: the identity.
  want.col(1) = CoreStream(in.col(1), [] { return *ScalarKalman::Create(KalmanParams{}); });
  want.col(2) = CoreStream(in.col(2), [] { return *TrailingMovingAverage::Create(2); });
  EXPECT_TRUE(BitwiseEqual(Joined(run), Samples(want)));
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  ASSERT_EQ(run.rest.size(), 1u);
  const v1::StreamSummary& s = run.rest[0].summary();
  EXPECT_EQ(s.results(0).filter(), "none");
  EXPECT_EQ(s.results(1).filter(), "kalman");
  EXPECT_EQ(s.results(2).filter(), "moving_average");
  EXPECT_EQ(s.results(0).metrics().pct_sm1(), 0.0);
  EXPECT_EQ(s.results(0).metrics().rms_deviation(), 0.0);
}

TEST_F(StreamFilterTest, AllRequestsWrittenFirstAreStillAnsweredOneEachInOrder) {
  // 50 requests of 2 frames written before any read: 50 answers, in order, then the summary.
  const FrameMatrix in = NoisyClip(100, 2);
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(SimpleConfig(2, KalmanSpec()))};
  for (uint64_t i = 0; i < 50; ++i) {
    v1::StreamFilterRequest r = StreamFramesRequest(50 - i, Samples(in).subspan(i * 4, 4));
    r.mutable_frames()->set_timestamp(-static_cast<double>(i));
    requests.push_back(r);
  }
  const StreamRun run = RunStreamRequests(stub(), requests);
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  ASSERT_EQ(run.responses.size(), 51u);
  std::vector<double> joined;
  for (uint64_t i = 0; i < 50; ++i) {
    const v1::StreamFilterResponse& r = run.responses[i];
    ASSERT_TRUE(r.has_frames());
    EXPECT_EQ(r.frames().sequence(), 50 - i);  // Echoed, even when decreasing.
    EXPECT_EQ(r.frames().timestamp(), -static_cast<double>(i));
    EXPECT_EQ(r.frames().frame_count(), 2);
    joined.insert(joined.end(), r.frames().samples().begin(), r.frames().samples().end());
  }
  const FrameMatrix want = CoreStream(in, [] { return *ScalarKalman::Create(KalmanParams{}); });
  EXPECT_TRUE(BitwiseEqual(joined, Samples(want)));
  ASSERT_TRUE(run.responses.back().has_summary());
  EXPECT_EQ(run.responses.back().summary().frames(), 100);
  EXPECT_EQ(run.responses.back().summary().requests(), 50);
}

TEST_F(StreamFilterTest, ConfigOnlyStreamEndsWithAnEmptySummary) {
  const StreamRun run = RunStreamRequests(stub(), {ConfigRequest(SimpleConfig(2, KalmanSpec()))});
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  ASSERT_EQ(run.responses.size(), 1u);
  ASSERT_TRUE(run.responses[0].has_summary());
  EXPECT_EQ(run.responses[0].summary().frames(), 0);
  EXPECT_EQ(run.responses[0].summary().requests(), 0);
  ASSERT_EQ(run.responses[0].summary().results_size(), 2);
  EXPECT_EQ(run.responses[0].summary().results(1).name(), "c1");
  EXPECT_EQ(run.responses[0].summary().results(1).metrics().valid_samples(), 0);
}

TEST_F(StreamFilterTest, ReviewThresholdFlagsTheSummary) {
  const Plan plan;
  const FrameMatrix in = NoisyClip(plan.total(), 2);
  v1::StreamConfig config = SimpleConfig(2, MovingAverageSpec(8, v1::WINDOW_TYPE_TRAILING));
  const FrameMatrix want = CoreStream(in, [] { return *TrailingMovingAverage::Create(8); });
  for (double threshold : {-1.0, 1e9}) {
    SCOPED_TRACE(absl::StrCat("review_max_pct_sm1 ", threshold));
    config.set_review_max_pct_sm1(threshold);
    const PingPong run = RunPlan(stub(), config, in, plan);
    // -1: every channel flagged; 1e9: none (the flags follow core's rule pct > threshold).
    ExpectSummary(run, in, want, "moving_average", 6, ReviewThresholds{threshold});
    ASSERT_EQ(run.rest.size(), 1u);
    EXPECT_EQ(run.rest[0].summary().channels_needing_review(), threshold < 0 ? 2 : 0);
  }
}

TEST_F(StreamFilterTest, ARejectedRequestEndsTheStreamAfterTheAnswersAlreadySent) {
  const FrameMatrix in = NoisyClip(4, 2);
  StreamCall call(stub());
  ASSERT_TRUE(call.Config(SimpleConfig(2, KalmanSpec())));
  ASSERT_TRUE(call.Frames(1, 0.0, Samples(in).subspan(0, 4)));
  v1::StreamFilterResponse response;
  ASSERT_TRUE(call.Read(response));
  const FrameMatrix want = CoreStream(in, [] { return *ScalarKalman::Create(KalmanParams{}); });
  EXPECT_TRUE(BitwiseEqual(response.frames().samples(), Samples(want).subspan(0, 4)));
  call.Frames(2, 0.0, Samples(in).subspan(4, 3));  // 3 samples of 2-channel frames.
  std::vector<v1::StreamFilterResponse> rest;
  const grpc::Status status = call.Close(&rest);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << StatusText(status);
  EXPECT_EQ(status.error_message(),
            "frames (sequence 2): 3 samples are not one or more whole 2-channel frames");
  EXPECT_TRUE(rest.empty()) << "no summary after an error";
}

}  // namespace
}  // namespace smoothd::server::testing
