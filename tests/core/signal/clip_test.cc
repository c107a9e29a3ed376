#include "core/signal/clip.h"

#include <cmath>
#include <vector>

#include "core/filters/kalman.h"
#include "core/filters/moving_average.h"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

TEST(ClipTest, FrameMajorLayout) {
  FrameMatrix m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  const ClipView v = ClipView::Of(m, 120);
  EXPECT_EQ(v.samples[4], 5);  // Frame 1, channel 1 at 1 * 3 + 1.
  EXPECT_EQ(v.at(1, 1), 5);
  EXPECT_EQ(FrameTime(240, 120), 2.0);
}

TEST(ClipTest, ValidClipPasses) {
  FrameMatrix m(2, 2);
  m << 1, NAN, 2, 3;
  EXPECT_TRUE(ValidateClip(ClipView::Of(m, 120)).ok());
}

TEST(ClipTest, InvalidClipsNameTheFieldAndReason) {
  const std::vector<double> none;
  EXPECT_EQ(ValidateClip(ClipView{none, 0, 3, 120}).message(),
            "clip.frames = 0: a clip needs at least one frame");
  EXPECT_EQ(ValidateClip(ClipView{none, 5, 0, 120}).message(),
            "clip.channels = 0: a clip needs at least one channel");
  const std::vector<double> five(5, 1.0);
  EXPECT_EQ(ValidateClip(ClipView{five, 2, 3, 120}).message(),
            "clip.samples has 5 values, expected frames x channels = 2 x 3 = 6");
  EXPECT_EQ(ValidateClip(ClipView{five, 5, 1, 0}).message(),
            "clip.frame_rate = 0: must be between 0.001 and 1e+07 frames per second");
  EXPECT_EQ(ValidateClip(ClipView{five, 5, 1, NAN}).message(),
            "clip.frame_rate = nan: must be between 0.001 and 1e+07 frames per second");
  const std::vector<double> inf = {1, 2, INFINITY, 4};
  EXPECT_EQ(ValidateClip(ClipView{inf, 2, 2, 120}).message(),
            "clip sample at frame 1, channel 0 is +Inf: samples must be finite (NaN marks a "
            "missing sample)");
  const std::vector<double> empty_channel = {1, NAN, 2, NAN};
  EXPECT_EQ(ValidateClip(ClipView{empty_channel, 2, 2, 120}).message(),
            "clip channel 1 has no valid sample: every one of its 2 samples is NaN");
}

TEST(ClipTest, EveryFilterValidatesItsClip) {
  const std::vector<double> all_nan = {NAN, NAN, NAN};
  const ClipView clip{all_nan, 3, 1, 120};
  const std::string expected =
      "clip channel 0 has no valid sample: every one of its 3 samples is NaN";
  EXPECT_EQ(FilterMovingAverage(clip, {}).status().message(), expected);
  EXPECT_EQ(FilterKalman(clip, {}).status().message(), expected);
}

}  // namespace
}  // namespace smoothd
