#include "core/filters/moving_average.h"

#include <cmath>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace smoothd {
namespace {

FrameMatrix Column(const std::vector<double>& v) {
  return FrameMatrix::Map(v.data(), static_cast<Eigen::Index>(v.size()), 1);
}

std::vector<double> Smooth(const std::vector<double>& v, MovingAverageParams params) {
  FrameMatrix in = Column(v);
  absl::StatusOr<FrameMatrix> out = FilterMovingAverage(ClipView::Of(in, 120.0), params);
  EXPECT_TRUE(out.ok()) << out.status();
  if (!out.ok()) return {};
  return std::vector<double>(out->data(), out->data() + out->size());
}

constexpr auto kTrailing = MovingAverageWindow::kTrailing;
constexpr auto kCentered = MovingAverageWindow::kCentered;
constexpr auto kTextbook = MovingAverageConvention::kTextbook;
constexpr auto kPaper = MovingAverageConvention::kPaper;

TEST(MovingAverageTest, TrailingTextbookTruncatesTheWindowAtTheStart) {
  // By hand: means of {1}, {1,2}, {1,2,4}, {2,4,8}, {4,8,16} (MATLAB movmean(x, [2 0])).
  EXPECT_EQ(Smooth({1, 2, 4, 8, 16}, {3, kTrailing, kTextbook}),
            (std::vector<double>{1, 1.5, 7.0 / 3, 14.0 / 3, 28.0 / 3}));
}

TEST(MovingAverageTest, CenteredTextbookTruncatesTheWindowAtBothEnds) {
  // By hand: {1,2}, {1,2,4}, {2,4,8}, {4,8,16}, {8,16} (MATLAB movmean(x, 3)).
  const std::vector<double> out = Smooth({1, 2, 4, 8, 16}, {3, kCentered, kTextbook});
  const std::vector<double> expected = {1.5, 7.0 / 3, 14.0 / 3, 28.0 / 3, 12};
  ASSERT_EQ(out.size(), expected.size());
  for (size_t i = 0; i < out.size(); ++i) EXPECT_DOUBLE_EQ(out[i], expected[i]) << i;
}

TEST(MovingAverageTest, PaperConventionAveragesInPlaceAndKeepsRawEdges) {
  // By hand, trailing n = 2 in place: z1 = (1+2)/2 = 1.5, z2 = (1.5+4)/2 = 2.75,
  // z3 = (2.75+8)/2 = 5.375; the first sample keeps its raw value.
  EXPECT_EQ(Smooth({1, 2, 4, 8}, {2, kTrailing, kPaper}),
            (std::vector<double>{1, 1.5, 2.75, 5.375}));
  // Centered n = 3 in place: z1 = (1+2+4)/3 = 7/3, z2 = (7/3+4+8)/3 = 43/9; both ends raw.
  const std::vector<double> out = Smooth({1, 2, 4, 8}, {3, kCentered, kPaper});
  EXPECT_EQ(out[0], 1);
  EXPECT_DOUBLE_EQ(out[1], 7.0 / 3);
  EXPECT_DOUBLE_EQ(out[2], 43.0 / 9);
  EXPECT_EQ(out[3], 8);
}

TEST(MovingAverageTest, ConstantInputIsUnchangedByEveryVariant) {
  // Identity: the mean of equal values is that value (to rounding of the running sum).
  const std::vector<double> constant(50, 0.1);
  for (auto type : {kTrailing, kCentered}) {
    for (auto convention : {kTextbook, kPaper}) {
      for (int window : {1, 3, 5, 49}) {
        for (double v : Smooth(constant, {window, type, convention})) {
          EXPECT_NEAR(v, 0.1, 4e-17) << window;
        }
      }
    }
  }
}

TEST(MovingAverageTest, WindowOfOneIsTheIdentity) {
  const std::vector<double> v = {3, -1, 4, 1, -5, 9};
  EXPECT_EQ(Smooth(v, {1, kTrailing, kTextbook}), v);
  EXPECT_EQ(Smooth(v, {1, kCentered, kTextbook}), v);
}

TEST(MovingAverageTest, MissingSamplesAreLeftOutOfTheirWindows) {
  // By hand, trailing 2: {1}, {1,NaN}->1, {NaN,NaN}->NaN, {NaN,4}->4, {4,6}->5.
  const std::vector<double> out = Smooth({1, NAN, NAN, 4, 6}, {2, kTrailing, kTextbook});
  EXPECT_EQ(out[0], 1);
  EXPECT_EQ(out[1], 1);
  EXPECT_TRUE(std::isnan(out[2]));
  EXPECT_EQ(out[3], 4);
  EXPECT_EQ(out[4], 5);
}

TEST(MovingAverageTest, StreamingTrailingEqualsOfflineSampleForSample) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 10.0);
  std::vector<double> v(5000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = 1e3 * std::sin(0.01 * i) + noise(rng);
  v[100] = v[101] = NAN;
  for (int window : {1, 2, 7, 64}) {
    const std::vector<double> offline = Smooth(v, {window, kTrailing, kTextbook});
    absl::StatusOr<TrailingMovingAverage> stream = TrailingMovingAverage::Create(window);
    ASSERT_TRUE(stream.ok());
    for (size_t i = 0; i < v.size(); ++i) {
      const double online = stream->Filter(v[i]);
      // Equal values, or both NaN (window 1 over the two missing samples).
      ASSERT_TRUE(online == offline[i] || (std::isnan(online) && std::isnan(offline[i])))
          << "window " << window << " sample " << i << ": " << online << " vs " << offline[i];
    }
  }
}

TEST(MovingAverageTest, MultiChannelClipEqualsOneStreamPerChannelBitForBit) {
  // The offline filter advances every channel of a frame together; with gaps scattered over
  // the channels it must give, per channel, exactly the streaming filter's output (trailing),
  // and the streaming filter run h samples ahead (centered).
  const int64_t frames = 400, channels = 7;
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) = 100 * std::cos(0.03 * f * (c + 1)) + 0.001 * ((f * 13 + c) % 17);
      if ((f * (c + 2)) % 53 == 5 || (c == 3 && f >= 100 && f < 110)) clip(f, c) = NAN;
    }
  }
  for (int window : {1, 3, 5, 9}) {
    for (auto type : {kTrailing, kCentered}) {
      absl::StatusOr<FrameMatrix> out =
          FilterMovingAverage(ClipView::Of(clip, 120.0), {window, type, kTextbook});
      ASSERT_TRUE(out.ok());
      const int64_t ahead = type == kCentered ? window / 2 : 0;
      for (int64_t c = 0; c < channels; ++c) {
        absl::StatusOr<TrailingMovingAverage> stream = TrailingMovingAverage::Create(window);
        ASSERT_TRUE(stream.ok());
        for (int64_t j = 0; j < frames + ahead; ++j) {
          const double expected = stream->Filter(j < frames ? clip(j, c) : NAN);
          if (j < ahead) continue;
          const double got = (*out)(j - ahead, c);
          ASSERT_TRUE(got == expected || (std::isnan(got) && std::isnan(expected)))
              << "window " << window << " channel " << c << " frame " << j - ahead;
        }
      }
    }
  }
}

TEST(MovingAverageTest, PaperConventionTreatsEachChannelAsIfAlone) {
  // The in-place average runs all channels together; each must equal its own one-channel run.
  const std::vector<double> a = {1, 2, 4, 8, 16, 3, NAN, 5, 7}, b = {9, -1, 0, 2, 2, 2, 6, 1, 0};
  FrameMatrix both(9, 2);
  for (int f = 0; f < 9; ++f) both.row(f) << a[static_cast<size_t>(f)], b[static_cast<size_t>(f)];
  for (auto type : {kTrailing, kCentered}) {
    absl::StatusOr<FrameMatrix> out =
        FilterMovingAverage(ClipView::Of(both, 120.0), {3, type, kPaper});
    ASSERT_TRUE(out.ok());
    const std::vector<double> alone_a = Smooth(a, {3, type, kPaper}),
                              alone_b = Smooth(b, {3, type, kPaper});
    for (int f = 0; f < 9; ++f) {
      EXPECT_EQ((*out)(f, 0), alone_a[static_cast<size_t>(f)]) << f;
      EXPECT_EQ((*out)(f, 1), alone_b[static_cast<size_t>(f)]) << f;
    }
  }
}

TEST(MovingAverageTest, StreamingSumDoesNotDriftOverLongRuns) {
  // A million samples of alternating large values: the compensated running sum must leave the
  // window mean of the last n samples exact to rounding (compared with a direct sum).
  absl::StatusOr<TrailingMovingAverage> stream = TrailingMovingAverage::Create(3);
  ASSERT_TRUE(stream.ok());
  double last = 0;
  std::vector<double> recent;
  for (int i = 0; i < 1000000; ++i) {
    const double x = (i % 2 == 0 ? 1e8 : -1e8) + 0.001 * (i % 7);
    last = stream->Filter(x);
    recent.push_back(x);
  }
  const double direct =
      (recent[recent.size() - 1] + recent[recent.size() - 2] + recent[recent.size() - 3]) / 3.0;
  EXPECT_NEAR(last, direct, 1e-8);
}

TEST(MovingAverageTest, ResetForgetsHistory) {
  absl::StatusOr<TrailingMovingAverage> stream = TrailingMovingAverage::Create(2);
  ASSERT_TRUE(stream.ok());
  stream->Filter(100);
  stream->Reset();
  EXPECT_EQ(stream->Filter(4), 4);
  EXPECT_EQ(stream->Filter(6), 5);
}

TEST(MovingAverageTest, InvalidParametersNameTheField) {
  FrameMatrix in = Column({1, 2, 3});
  const ClipView clip = ClipView::Of(in, 120.0);
  EXPECT_EQ(FilterMovingAverage(clip, {0, kTrailing, kTextbook}).status().message(),
            "moving_average.window = 0: must be >= 1");
  EXPECT_EQ(FilterMovingAverage(clip, {-3, kCentered, kTextbook}).status().message(),
            "moving_average.window = -3: must be >= 1");
  EXPECT_EQ(FilterMovingAverage(clip, {2, kCentered, kTextbook}).status().message(),
            "moving_average.window = 2: a centered window must be odd (2h + 1 samples)");
  EXPECT_EQ(FilterMovingAverage(clip, {4, kTrailing, kPaper}).status().message(),
            "moving_average.window = 4: exceeds the clip's 3 frames");
  EXPECT_EQ(TrailingMovingAverage::Create(0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace smoothd
