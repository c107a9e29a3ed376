// The running median through the service: SmoothClip gives what core's FilterRunningMedian gives
// on the same samples, bit for bit (the server adapts, it holds no math), reports how the gaps
// were filled, and StreamFilter refuses it (its window is centered).
#include <cmath>
#include <vector>

#include "core/filters/running_median.h"
#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

v1::FilterSpec MedianSpec(int window) {
  v1::FilterSpec spec;
  spec.mutable_running_median()->set_window(window);
  return spec;
}

TEST(RunningMedianServiceTest, SmoothClipIsCoreFilterRunningMedianAndReportsItsGaps) {
  TestServer server;
  FrameMatrix clip = NoisyClip(300, 3);
  clip(40, 0) += 50.0;  // Spikes, a gap shorter than the window and one longer.
  clip(41, 0) -= 50.0;
  for (int64_t f = 100; f < 103; ++f) clip(f, 1) = NAN;
  for (int64_t f = 200; f < 220; ++f) clip(f, 2) = NAN;
  const ClipCall call = RunClip(server.stub(), SimpleHeader(3, MedianSpec(7)), clip, 64);
  ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
  const FrameMatrix want = *FilterRunningMedian(ClipView::Of(clip, 120.0), {7});
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(want)));
  const v1::ClipSummary& summary = call.summary();
  for (const v1::ChannelResult& r : summary.results()) {
    EXPECT_EQ(r.filter(), "running_median");
    EXPECT_EQ(r.gap_fill(), "window");
  }
  ASSERT_EQ(summary.results(1).gaps_size(), 1);
  EXPECT_EQ(summary.results(1).gaps(0).first_frame(), 100);
  EXPECT_TRUE(summary.results(1).gaps(0).filled());  // 3 frames: every window has a sample.
  ASSERT_EQ(summary.results(2).gaps_size(), 1);
  EXPECT_EQ(summary.results(2).gaps(0).frame_count(), 20);
  EXPECT_FALSE(summary.results(2).gaps(0).filled());  // 20 frames: its middle has none.
}

TEST(RunningMedianServiceTest, TheDefaultWindowIsCoresAndAStreamRefusesIt) {
  TestServer server;
  const FrameMatrix clip = NoisyClip(50, 1);
  v1::FilterSpec spec;
  spec.mutable_running_median();
  const ClipCall call = RunClip(server.stub(), SimpleHeader(1, spec), clip);
  ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(*FilterRunningMedian(ClipView::Of(clip, 120.0),
                                                                        RunningMedianParams{}))));

  const StreamRun run = RunStreamRequests(server.stub(), {ConfigRequest(SimpleConfig(1, spec))});
  EXPECT_EQ(run.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(run.status.error_message(),
            "config.filter.running_median: the running median's window is centered; use "
            "SmoothClip, or a causal filter (none, moving_average, kalman, one_euro, "
            "constant_velocity) here");

  const ClipCall even = RunClip(server.stub(), SimpleHeader(1, MedianSpec(6)), clip);
  EXPECT_EQ(even.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(even.status.error_message(),
            "header.filter.running_median.window = 6: must be odd (2h + 1 samples centered on the "
            "output sample)");
  ExpectNextCallsSucceed(server.stub());
}

}  // namespace
}  // namespace smoothd::server::testing
