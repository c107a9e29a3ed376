#include "core/signal/angles.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;
constexpr int64_t kFrames = 600;

// |a - b| on the circle, in [0, 180].
double CircularDistance(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

double WrapSigned(double a) { return a - 360.0 * std::ceil((a - 180.0) / 360.0); }  // (-180, 180]
double WrapUnsigned(double a) { return a - 360.0 * std::floor(a / 360.0); }         // [0, 360)

bool BitIdentical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Cubic least squares (FitBSpline) of one channel, evaluated at every frame.
std::vector<double> Smooth(const std::vector<double>& x, int64_t control_points = 60) {
  const FrameMatrix clip = FrameMatrix::Map(x.data(), static_cast<Eigen::Index>(x.size()), 1);
  absl::StatusOr<BSplineFit> fit =
      FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, control_points});
  EXPECT_TRUE(fit.ok()) << fit.status();
  const FrameMatrix out = fit->curve.EvaluateFrames(0, clip.rows(), kRate);
  return std::vector<double>(out.data(), out.data() + out.rows());
}

TEST(AnglesTest, UnwrapAgreesWithNumpy) {
  // numpy 1.24.2: x[v] = np.unwrap(x[v], period=360) over the valid samples v gives the
  // expected row; by hand: -170 after 170 is a step of -340, +360 -> 190; 10 after -175 is
  // +185 -> -360; 190 after 10 is exactly +180 and stays (numpy's boundary rule); 540 after 190
  // is +350 -> -360; 0 after 540 is -540 -> +360 (to -180, which stays); 180 after -180 is +360
  // -> -360.
  const std::vector<double> x = {170, -170, -150, 170, NAN,  -175, 10,  190,
                                 540, 0,    180,  0,   -180, 180,  -180};
  const std::vector<double> expected = {170, 190, 210, 170, NAN,  185,  10,  190,
                                        180, 0,   180, 0,   -180, -180, -180};
  // Interleaved with a second channel (stride 2) that must not be touched.
  std::vector<double> clip(2 * x.size());
  for (size_t f = 0; f < x.size(); ++f) {
    clip[2 * f] = x[f];
    clip[2 * f + 1] = 1000.0 + static_cast<double>(f);
  }
  UnwrapDegrees(clip.data(), static_cast<int64_t>(x.size()), 2);
  for (size_t f = 0; f < x.size(); ++f) {
    if (std::isnan(expected[f])) {
      EXPECT_TRUE(std::isnan(clip[2 * f])) << f;
    } else {
      EXPECT_EQ(clip[2 * f], expected[f]) << f;
    }
    EXPECT_EQ(clip[2 * f + 1], 1000.0 + static_cast<double>(f));
  }
}

struct Turning {
  std::vector<double> truth, raw;
};

// A yaw turning steadily through the wrap point with a sway, sigma = 0.5 degrees of noise,
// wrapped into the convention.
Turning MakeTurning(double start, bool unsigned_convention, uint64_t seed) {
  Turning s;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (int64_t f = 0; f < kFrames; ++f) {
    const double t = FrameTime(f, kRate);
    const double a = start + 50.0 * t + 15.0 * std::sin(2 * M_PI * 0.5 * t);
    s.truth.push_back(a);
    const double measured = a + noise(rng);
    s.raw.push_back(unsigned_convention ? WrapUnsigned(measured) : WrapSigned(measured));
  }
  return s;
}

void ExpectSmoothThroughTheWrap(const Turning& s, bool unsigned_convention) {
  int crossings = 0;
  for (size_t f = 1; f < s.raw.size(); ++f) crossings += std::abs(s.raw[f] - s.raw[f - 1]) > 180;
  ASSERT_GE(crossings, 1);  // The raw channel does jump.

  std::vector<double> unwrapped = s.raw;
  UnwrapDegrees(unwrapped.data(), kFrames, 1);
  std::vector<double> out = Smooth(unwrapped);
  RewrapDegrees(s.raw.data(), out.data(), kFrames, 1);
  double worst = 0.0;
  for (int64_t f = 0; f < kFrames; ++f) {
    worst = std::max(worst, CircularDistance(out[f], s.truth[f]));
    if (unsigned_convention) {
      EXPECT_GE(out[f], 0.0);
      EXPECT_LT(out[f], 360.0);
    } else {
      EXPECT_GT(out[f], -180.0);
      EXPECT_LE(out[f], 180.0);
    }
  }
  // Directly: the fit smears the 360-degree jump over a knot span, through the opposite side.
  const std::vector<double> direct = Smooth(s.raw);
  double direct_worst = 0.0;
  for (int64_t f = 0; f < kFrames; ++f) {
    direct_worst = std::max(direct_worst, CircularDistance(direct[f], s.truth[f]));
  }
  std::printf("%d crossings: max circular error unwrapped %.3f, direct %.1f degrees\n", crossings,
              worst, direct_worst);
  // m = 60 on 600 samples of sigma 0.5: the fit's own error is about 0.5 sqrt(60 / 600) = 0.16
  // RMS, the worst of 600 frames (the ends worst) about 3 sigma: bound 1.5 degrees (measured
  // 0.42-0.78 on the six seeds); directly smoothed, the worst is 168-177 degrees.
  EXPECT_LT(worst, 1.5);
  EXPECT_GT(direct_worst, 90.0);
}

TEST(AnglesTest, UnwrapSmoothRewrapFollowsAYawThroughPlusMinus180) {
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    ExpectSmoothThroughTheWrap(MakeTurning(120.0, false, seed), false);  // 120 -> 370.
  }
}

TEST(AnglesTest, UnwrapSmoothRewrapFollowsAYawThrough360InTheUnsignedConvention) {
  for (uint64_t seed : {4, 5, 6}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    ExpectSmoothThroughTheWrap(MakeTurning(300.0, true, seed), true);  // 300 -> 550.
  }
}

TEST(AnglesTest, AChannelThatNeverWrapsIsUnchangedBitForBit) {
  // Within [-180, 180], touching both ends exactly, with -0.0 and 0.0; and within [0, 360],
  // touching 0 and 360 exactly: no step reaches 180, so unwrap changes nothing, and rewrapping
  // the unchanged values (the smoother's identity) gives them back bit for bit.
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<double> signed_channel, unsigned_channel;
  for (int64_t f = 0; f < kFrames; ++f) {
    const double u = 0.01 * static_cast<double>(f);
    signed_channel.push_back(std::clamp(179.0 * std::sin(u) + noise(rng), -180.0, 180.0));
    unsigned_channel.push_back(std::clamp(180.0 - 179.0 * std::cos(u) + noise(rng), 0.0, 360.0));
  }
  signed_channel[0] = -0.0;
  signed_channel[314] = 0.0;    // sin(3.14) = 0.0016.
  signed_channel[157] = 180.0;  // The maximum, sin(1.57) = 1.
  signed_channel[471] = -180.0;
  unsigned_channel[0] = 0.0;
  unsigned_channel[314] = 360.0;
  for (const std::vector<double>* raw : {&signed_channel, &unsigned_channel}) {
    std::vector<double> x = *raw;
    UnwrapDegrees(x.data(), kFrames, 1);
    EXPECT_TRUE(BitIdentical(x, *raw));
    RewrapDegrees(raw->data(), x.data(), kFrames, 1);
    EXPECT_TRUE(BitIdentical(x, *raw));
  }
  EXPECT_TRUE(std::signbit(signed_channel[0]));  // -0.0 survives too (checked bitwise above).
}

TEST(AnglesTest, MissingSamplesKeepContinuityAndTakeTheNearestEarlierReference) {
  // Unwrap: NaN stays NaN and the step is taken across it (179 -> -179 is -358: +360 -> 181).
  std::vector<double> raw = {NAN, NAN, 179, NAN, -179, -178};
  std::vector<double> x = raw;
  UnwrapDegrees(x.data(), 6, 1);
  EXPECT_TRUE(std::isnan(x[0]) && std::isnan(x[1]) && std::isnan(x[3]));
  EXPECT_EQ(x[2], 179);
  EXPECT_EQ(x[4], 181);
  EXPECT_EQ(x[5], 182);
  // Rewrap (raw within [-180, 180]): frames 0-1 refer to the first valid raw input (179),
  // frame 3 to the one before it (179); 180.5 is nearest 179 as itself and wraps to -179.5.
  std::vector<double> smoothed = {178, 179.5, 179, 180.5, 181, NAN};
  RewrapDegrees(raw.data(), smoothed.data(), 6, 1);
  EXPECT_EQ(smoothed[0], 178);
  EXPECT_EQ(smoothed[1], 179.5);
  EXPECT_EQ(smoothed[2], 179);
  EXPECT_EQ(smoothed[3], -179.5);
  EXPECT_EQ(smoothed[4], -179);
  EXPECT_TRUE(std::isnan(smoothed[5]));
  // A channel with no valid raw input is left alone.
  const std::vector<double> empty = {NAN, NAN};
  std::vector<double> y = {500, -500};
  RewrapDegrees(empty.data(), y.data(), 2, 1);
  EXPECT_EQ(y, (std::vector<double>{500, -500}));
  // Neither convention (an already unwrapped channel, 0 -> 700): nearest to the raw input only.
  const std::vector<double> spread = {0, 350, 700};
  std::vector<double> z = {361, 349, -19};
  RewrapDegrees(spread.data(), z.data(), 3, 1);
  EXPECT_EQ(z, (std::vector<double>{1, 349, 701}));
}

TEST(AnglesTest, StreamingMatchesTheOfflineFunctionsSampleBySample) {
  for (bool unsigned_convention : {false, true}) {
    SCOPED_TRACE(unsigned_convention ? "[0, 360)" : "(-180, 180]");
    Turning s = MakeTurning(unsigned_convention ? 300.0 : 120.0, unsigned_convention, 9);
    for (int64_t f = 150; f < 160; ++f) s.raw[f] = NAN;  // A gap, across the crossing region.
    std::vector<double> offline = s.raw;
    UnwrapDegrees(offline.data(), kFrames, 1);
    std::vector<double> filled = offline;
    for (int64_t f = 150; f < 160; ++f) filled[f] = offline[149];  // What a smoother fills.
    std::vector<double> smoothed = Smooth(filled);
    std::vector<double> rewrapped = smoothed;
    RewrapDegrees(s.raw.data(), rewrapped.data(), kFrames, 1);
    AngleUnwrapper unwrapper;
    for (int64_t f = 0; f < kFrames; ++f) {
      const double u = unwrapper.Unwrap(s.raw[f]);
      if (std::isnan(s.raw[f])) {
        ASSERT_TRUE(std::isnan(u)) << f;
      } else {
        ASSERT_EQ(u, offline[f]) << f;
      }
      ASSERT_EQ(unwrapper.Rewrap(smoothed[f]), rewrapped[f]) << f;
    }
  }
}

TEST(AnglesTest, TurnLogRewrapsAsTheOfflineFunctionsWithoutTheSamples) {
  for (bool unsigned_convention : {false, true}) {
    SCOPED_TRACE(unsigned_convention ? "[0, 360)" : "(-180, 180]");
    Turning s = MakeTurning(unsigned_convention ? 300.0 : 120.0, unsigned_convention, 10);
    for (int64_t f = 150; f < 160; ++f) s.raw[f] = NAN;
    std::vector<double> offline = s.raw;
    UnwrapDegrees(offline.data(), kFrames, 1);
    std::vector<double> filled = offline;
    for (int64_t f = 150; f < 160; ++f) filled[f] = offline[149];
    const std::vector<double> smoothed = Smooth(filled);
    std::vector<double> rewrapped = smoothed;
    RewrapDegrees(s.raw.data(), rewrapped.data(), kFrames, 1);
    TurnLog log;
    for (int64_t f = 0; f < kFrames; ++f) {
      const double u = log.Unwrap(f, s.raw[f]);
      if (std::isnan(s.raw[f])) {
        ASSERT_TRUE(std::isnan(u)) << f;
      } else {
        ASSERT_EQ(u, offline[f]) << f;
      }
    }
    // Identity: the smoothed values are within 180 degrees of the unwrapped input, where the
    // turn log's y - 360 k_f is the offline rule's nearest value; in any frame order.
    for (int64_t f = kFrames - 1; f >= 0; --f)
      ASSERT_EQ(log.Rewrap(f, smoothed[f]), rewrapped[f]) << f;
    // RewrapFrames is Rewrap frame by frame, from any first frame, over runs that cross turns
    // (two channels interleaved: stride 2).
    for (int64_t first : {int64_t{0}, int64_t{37}, int64_t{155}, kFrames - 5}) {
      const int64_t count = std::min<int64_t>(200, kFrames - first);
      std::vector<double> two(static_cast<size_t>(2 * count), -1.0);
      for (int64_t f = 0; f < count; ++f) two[static_cast<size_t>(2 * f)] = smoothed[first + f];
      log.RewrapFrames(first, count, two.data(), 2);
      for (int64_t f = 0; f < count; ++f) {
        ASSERT_EQ(two[static_cast<size_t>(2 * f)], rewrapped[first + f]) << first << " + " << f;
        ASSERT_EQ(two[static_cast<size_t>(2 * f + 1)], -1.0);
      }
    }
  }
}

// ColumnRewrap in runs (a clip's chunks as they are sent) gives RewrapDegreesColumns' bits: two
// rotation columns of three, one signed through +-180 with a gap, one [0, 360) decided only by
// its last frames, in runs of 1, 7, 64 and the rest.
TEST(AnglesTest, ColumnRewrapInRunsIsTheWholeRewrap) {
  const int64_t frames = 500, stride = 3;
  std::vector<double> raw(static_cast<size_t>(frames * stride));
  for (int64_t f = 0; f < frames; ++f) {
    const double yaw = 120.0 + 0.3 * static_cast<double>(f);
    raw[static_cast<size_t>(f * stride)] = yaw > 180.0 ? yaw - 360.0 : yaw;
    raw[static_cast<size_t>(f * stride + 1)] = 0.01 * static_cast<double>(f);
    raw[static_cast<size_t>(f * stride + 2)] =
        f < 450 ? 10.0 + 0.3 * static_cast<double>(f) : 200.0;
  }
  for (int64_t f = 100; f < 120; ++f) raw[static_cast<size_t>(f * stride)] = NAN;
  const std::vector<int64_t> columns = {0, 2};
  std::vector<double> smoothed = raw;
  UnwrapDegreesColumns(smoothed.data(), frames, stride, columns);
  for (double& y : smoothed) y += 0.25;  // A smoother's small change.
  std::vector<double> whole = smoothed;
  RewrapDegreesColumns(raw.data(), whole.data(), frames, stride, columns);
  std::vector<double> runs = smoothed;
  ColumnRewrap rewrap(raw.data(), frames, stride, columns);
  int64_t first = 0;
  for (int64_t count : {int64_t{1}, int64_t{7}, int64_t{64}, frames - 72}) {
    rewrap.Rewrap(first, count, runs.data() + first * stride);
    first += count;
  }
  ASSERT_EQ(first, frames);
  for (size_t i = 0; i < whole.size(); ++i) {
    if (std::isnan(whole[i])) {
      EXPECT_TRUE(std::isnan(runs[i])) << i;
    } else {
      EXPECT_EQ(runs[i], whole[i]) << i;
    }
  }
  EXPECT_GT(whole[static_cast<size_t>(2 * stride + 2)], 0.0);  // Unsigned: no negative values.
}

// SettledFrames, case by case: which conventions a channel may still end in decides which
// values are settled, and the count stops at the first that is not.
TEST(AnglesTest, SettledFramesAreThoseEveryOpenConventionWrapsTheSame) {
  TurnLog nothing_yet;  // All three open: only [0, 180] is the same under each.
  const std::vector<double> a = {10.0, 180.0, 0.0, -0.5, 10.0};
  EXPECT_EQ(nothing_yet.SettledFrames(0, 5, a.data(), 1), 3);
  TurnLog within_0_180;
  within_0_180.Unwrap(0, 20.0);
  within_0_180.Unwrap(1, 170.0);
  const std::vector<double> b = {170.0, 190.0};
  EXPECT_EQ(within_0_180.SettledFrames(0, 2, b.data(), 1), 1);  // 190: signed moves it.
  within_0_180.Unwrap(2, 200.0);  // Signed no longer open: [0, 360] is settled.
  const std::vector<double> c = {190.0, 359.0, -1.0, 5.0};
  EXPECT_EQ(within_0_180.SettledFrames(0, 4, c.data(), 1), 2);
  TurnLog signed_only;
  signed_only.Unwrap(0, -20.0);  // Unsigned no longer open: [-180, 180] is settled.
  const std::vector<double> d = {-179.0, NAN, 179.0, 180.5};
  EXPECT_EQ(signed_only.SettledFrames(0, 4, d.data(), 1), 3);
  signed_only.Unwrap(1, 40.0);
  signed_only.Unwrap(2, 190.0 - 360.0);  // A turn: frames from 2 are 360 lower once wrapped.
  const std::vector<double> e = {40.0, 190.0, 530.0};          // Frame 2: 530 - 360 = 170.
  EXPECT_EQ(signed_only.SettledFrames(0, 3, e.data(), 1), 1);  // Frame 1 (turns 0): 190.
  EXPECT_EQ(signed_only.SettledFrames(2, 1, e.data() + 2, 1), 1);
  TurnLog neither;
  neither.Unwrap(0, -10.0);
  neither.Unwrap(1, 100.0);
  neither.Unwrap(2, 200.0 - 360.0);
  neither.Unwrap(3, 250.0);  // Below 0 and above 180: neither convention, any value settled.
  const std::vector<double> f = {-500.0, 1000.0, 400.0, 250.0};
  EXPECT_EQ(neither.SettledFrames(0, 4, f.data(), 1), 4);
}

// The promise: what SettledFrames calls settled while the frames arrive is what RewrapFrames
// gives it then and once every frame is in. A channel that starts within [0, 180], passes 180
// (unsigned), with a smoother's lead and a gap; checked after every frame.
TEST(AnglesTest, ASettledFrameIsWrappedNowAsItWillBeAtTheEnd) {
  const int64_t frames = 400;
  std::vector<double> raw(frames), smoothed(frames);
  for (int64_t f = 0; f < frames; ++f) {
    raw[static_cast<size_t>(f)] = 90.0 + 0.5 * static_cast<double>(f);  // 90 -> 289.5.
    if (raw[static_cast<size_t>(f)] >= 360.0) raw[static_cast<size_t>(f)] -= 360.0;
  }
  for (int64_t f = 200; f < 210; ++f) raw[static_cast<size_t>(f)] = NAN;
  TurnLog log;
  std::vector<double> early(frames, NAN);
  int64_t settled = 0, most_waiting = 0;
  for (int64_t f = 0; f < frames; ++f) {
    const double u = log.Unwrap(f, raw[static_cast<size_t>(f)]);
    smoothed[static_cast<size_t>(f)] =
        std::isnan(u) ? smoothed[static_cast<size_t>(f - 1)] : u + 1.5;  // Leads by 1.5.
    settled += log.SettledFrames(settled, f + 1 - settled, smoothed.data() + settled, 1);
    most_waiting = std::max(most_waiting, f + 1 - settled);
    std::vector<double> now(smoothed.begin(), smoothed.begin() + f + 1);
    log.RewrapFrames(0, f + 1, now.data(), 1);
    for (int64_t g = 0; g < settled; ++g) {
      if (std::isnan(early[static_cast<size_t>(g)]))
        early[static_cast<size_t>(g)] = now[static_cast<size_t>(g)];
    }
  }
  std::vector<double> end = smoothed;
  log.RewrapFrames(0, frames, end.data(), 1);
  // Frames 178-180 are above 180 (led) while the inputs are all within [0, 180]: they wait
  // until frame 181's input passes 180 (unsigned from then on, every value in [0, 360] settles).
  EXPECT_EQ(most_waiting, 3);
  EXPECT_EQ(settled, frames);
  for (int64_t f = 0; f < frames; ++f) {
    ASSERT_EQ(early[static_cast<size_t>(f)], end[static_cast<size_t>(f)]) << f;
  }
  EXPECT_GT(end[350], 180.0);  // Unsigned, not moved to the signed side.
}

TEST(AnglesTest, StreamingConventionFollowsTheInputsSeenSoFar) {
  // A [0, 360) channel whose first inputs stay within [0, 180]: until one exceeds 180 the
  // streaming rewrap takes the (-180, 180] convention, as documented; offline it is [0, 360).
  const std::vector<double> raw = {170, 179, 185};
  std::vector<double> smoothed = {170, 181, 185};
  std::vector<double> offline = smoothed;
  RewrapDegrees(raw.data(), offline.data(), 3, 1);
  EXPECT_EQ(offline, (std::vector<double>{170, 181, 185}));
  AngleUnwrapper unwrapper;
  std::vector<double> streamed;
  for (size_t f = 0; f < raw.size(); ++f) {
    unwrapper.Unwrap(raw[f]);
    streamed.push_back(unwrapper.Rewrap(smoothed[f]));
  }
  EXPECT_EQ(streamed, (std::vector<double>{170, -179, 185}));
  // Before any valid input there is no reference: y comes back as it is.
  AngleUnwrapper fresh;
  EXPECT_TRUE(std::isnan(fresh.Unwrap(NAN)));
  EXPECT_EQ(fresh.Rewrap(725.0), 725.0);
}

TEST(AnglesTest, StateRestoreContinuesBitForBit) {
  const Turning s = MakeTurning(120.0, false, 10);
  AngleUnwrapper whole, first;
  std::vector<double> expected;
  for (double x : s.raw) expected.push_back(whole.Unwrap(x));
  for (int64_t f = 0; f < 300; ++f) first.Unwrap(s.raw[f]);
  const AngleUnwrapper::State state = first.state();
  EXPECT_TRUE(state.started);
  EXPECT_EQ(state.turns, 1.0);  // Crossed +180 once by frame 300 (t = 2.5 s, yaw near 230).
  AngleUnwrapper second;
  ASSERT_TRUE(second.Restore(state).ok());
  AngleUnwrapper replay;
  for (int64_t f = 0; f < 300; ++f) replay.Unwrap(s.raw[f]);
  for (int64_t f = 300; f < kFrames; ++f) {
    ASSERT_EQ(second.Unwrap(s.raw[f]), expected[f]) << f;
    ASSERT_EQ(replay.Unwrap(s.raw[f]), expected[f]) << f;
    ASSERT_EQ(second.Rewrap(expected[f] + 0.25), replay.Rewrap(expected[f] + 0.25)) << f;
  }

  // Invalid states are refused and change nothing.
  AngleUnwrapper::State bad = state;
  bad.turns = 0.5;
  absl::Status status = second.Restore(bad);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "angle_unwrapper.state.turns = 0.5: must be a whole number of turns");
  bad = state;
  bad.previous = NAN;
  EXPECT_FALSE(second.Restore(bad).ok());
  bad = state;
  bad.previous = bad.maximum + 1.0;
  EXPECT_FALSE(second.Restore(bad).ok());
  EXPECT_EQ(second.state().previous, whole.state().previous);  // Unchanged by the refusals.
  EXPECT_EQ(second.state().turns, whole.state().turns);
  // A state that has not started restores to a fresh unwrapper; Reset() gives one too.
  ASSERT_TRUE(second.Restore(AngleUnwrapper::State{}).ok());
  EXPECT_FALSE(second.state().started);
  whole.Reset();
  EXPECT_FALSE(whole.state().started);
  EXPECT_EQ(whole.Unwrap(-170.0), -170.0);
}

}  // namespace
}  // namespace smoothd
