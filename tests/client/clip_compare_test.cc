// smoothctl report's measurement of two files (client/report/clip_compare.h): the metrics and
// gaps smoothd reports for a call, from an original and a smoothed clip. Expected numbers are
// the paper's equations worked by hand on a few samples, and identities (a clip against itself
// changes nothing: 0 %).
#include "client/report/clip_compare.h"

#include <cmath>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/client/format_test_util.h"

namespace smoothd::client {
namespace {

using ::smoothd::testing::InvalidArgumentMessage;
using ::smoothd::testing::ValueOrFail;

MocapClip Clip(std::vector<std::string> names, std::vector<double> samples) {
  MocapClip clip;
  for (const std::string& n : names) clip.channels.push_back({n, v1::CHANNEL_KIND_OTHER});
  clip.samples = std::move(samples);
  clip.frames = static_cast<int64_t>(clip.samples.size() / clip.channels.size());
  return clip;
}

TEST(ClipCompareTest, MetricsAreEquations9To12OverTheInputsDifferences) {
  // a: 0 2 1 3 -> 0 1 2 3. SM1 before 2+1+2 = 5, after 3; SM2 before (0-4+1)^2 + (2-2+3)^2 =
  // 18, after 0. RMS deviation sqrt((0+1+1+0)/4).
  const MocapClip original = Clip({"a"}, {0, 2, 1, 3});
  const MocapClip smoothed = Clip({"a"}, {0, 1, 2, 3});
  const v1::ClipSummary s = ValueOrFail(CompareClips(original, smoothed, {}, 30.0));
  ASSERT_EQ(s.results_size(), 1);
  const v1::ChannelMetrics& m = s.results(0).metrics();
  EXPECT_EQ(s.results(0).name(), "a");
  EXPECT_DOUBLE_EQ(m.sm1_before(), 5.0);
  EXPECT_DOUBLE_EQ(m.sm1_after(), 3.0);
  EXPECT_DOUBLE_EQ(m.pct_sm1(), 40.0);
  EXPECT_DOUBLE_EQ(m.sm2_before(), 18.0);
  EXPECT_DOUBLE_EQ(m.sm2_after(), 0.0);
  EXPECT_DOUBLE_EQ(m.pct_sm2(), 100.0);
  EXPECT_DOUBLE_EQ(m.rms_deviation(), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(m.max_abs_deviation(), 1.0);
  EXPECT_EQ(m.differences(), 3);
  EXPECT_TRUE(m.needs_review());  // 40 % > 30 %.
  EXPECT_EQ(s.channels_needing_review(), 1);
  EXPECT_FALSE(ValueOrFail(CompareClips(original, smoothed, {}, 50.0)).results(0).metrics().needs_review());
}

TEST(ClipCompareTest, AGapIsListedFilledOrNotAndItsFillIsNotCounted) {
  // b's frames 1-2 missing, filled in the smoothed clip; c's frame 3 missing and left so.
  const double n = NAN;
  const MocapClip original = Clip({"b", "c"}, {0, 0, n, 1, n, 2, 3, n, 4, 4});
  const MocapClip smoothed = Clip({"b", "c"}, {0, 0, 7, 1, 9, 2, 3, n, 4, 4});
  const v1::ClipSummary s = ValueOrFail(CompareClips(original, smoothed, {}, 30.0));
  ASSERT_EQ(s.results(0).gaps_size(), 1);
  EXPECT_EQ(s.results(0).gaps(0).first_frame(), 1);
  EXPECT_EQ(s.results(0).gaps(0).frame_count(), 2);
  EXPECT_TRUE(s.results(0).gaps(0).filled());
  ASSERT_EQ(s.results(1).gaps_size(), 1);
  EXPECT_EQ(s.results(1).gaps(0).first_frame(), 3);
  EXPECT_FALSE(s.results(1).gaps(0).filled());
  // b: the input's one difference (frames 3-4: 3 -> 4) only, so the fill changes nothing.
  EXPECT_DOUBLE_EQ(s.results(0).metrics().sm1_before(), 1.0);
  EXPECT_DOUBLE_EQ(s.results(0).metrics().sm1_after(), 1.0);
  EXPECT_DOUBLE_EQ(s.results(0).metrics().pct_sm1(), 0.0);
  EXPECT_EQ(s.results(0).metrics().valid_samples(), 3);
}

TEST(ClipCompareTest, AClipAgainstItselfChangesNothingAndAGroupIsMeasuredAsARotation) {
  const MocapClip clip = Clip({"j.Z", "j.X", "j.Y", "other"},
                              {10, 20, 30, 1, 12, 18, 33, 2, 15, 25, 28, 5, 11, 19, 35, 3});
  v1::RotationGroup group;
  group.set_name("j");
  group.add_channels("j.Z");
  group.add_channels("j.X");
  group.add_channels("j.Y");
  group.set_form(v1::ROTATION_FORM_EULER_INTRINSIC);
  group.set_order("ZXY");
  const v1::ClipSummary s = ValueOrFail(CompareClips(clip, clip, {group}, 30.0));
  for (const v1::ChannelResult& r : s.results()) {
    EXPECT_EQ(r.metrics().pct_sm1(), 0.0) << r.name();
    EXPECT_EQ(r.metrics().rms_deviation(), 0.0) << r.name();
    EXPECT_EQ(r.rotation_group(), r.name() == "other" ? "" : "j") << r.name();
  }
  ASSERT_EQ(s.rotations_size(), 1);
  EXPECT_EQ(s.rotations(0).name(), "j");
  EXPECT_EQ(s.rotations(0).metrics().pct_sm1(), 0.0);
  EXPECT_GT(s.rotations(0).metrics().sm1_before(), 0.0);  // The joint does turn.
  EXPECT_EQ(s.rotations(0).metrics().differences(), 3);
}

TEST(ClipCompareTest, FilesOfDifferentClipsAreRefusedNamingTheDifference) {
  const MocapClip a = Clip({"x", "y"}, {1, 2, 3, 4});
  EXPECT_EQ(InvalidArgumentMessage(CompareClips(a, Clip({"x", "y"}, {1, 2}), {}, 30)),
            "the smoothed file has 1 frames, the original 2: they are not the same clip");
  EXPECT_EQ(InvalidArgumentMessage(CompareClips(a, Clip({"x"}, {1, 2}), {}, 30)),
            "the smoothed file has 1 channels, the original 2: they are not the same clip");
  EXPECT_EQ(InvalidArgumentMessage(CompareClips(a, Clip({"x", "z"}, {1, 2, 3, 4}), {}, 30)),
            "channel 2 is 'z' in the smoothed file and 'y' in the original: they are not the "
            "same clip");
}

}  // namespace
}  // namespace smoothd::client
