// Reproduces the paper's Section 3.2 on its own clip: CMU subject 11 trial 01 ("kick soccer
// ball"), root RZ (the paper's "channel 3"), 597 frames at 120 Hz. Expected numbers are the
// paper's Tables 4-7 (SM10 = 216.45, SM20 = 258.55 for channel 3).
#include <vector>

#include "core/filters/kalman.h"
#include "core/filters/moving_average.h"
#include "core/signal/metrics.h"
#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"
#include "tests/support/amc.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

class PaperClipTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
    raw_ = testing::ReadPaperChannel3(amc);
    ASSERT_EQ(raw_.size(), 597u);  // The paper: 597 frames.
    clip_ = FrameMatrix::Map(raw_.data(), static_cast<Eigen::Index>(raw_.size()), 1);
  }

  ChannelMetrics MetricsOf(const FrameMatrix& smoothed) const {
    absl::StatusOr<std::vector<ChannelMetrics>> m =
        ComputeMetrics(ClipView::Of(clip_, 120.0), ClipView::Of(smoothed, 120.0));
    EXPECT_TRUE(m.ok()) << m.status();
    return m.ok() ? m->front() : ChannelMetrics{};
  }

  ChannelMetrics PaperMovingAverage(MovingAverageWindow type, int window) const {
    MovingAverageParams params{window, type, MovingAverageConvention::kPaper};
    absl::StatusOr<FrameMatrix> out = FilterMovingAverage(ClipView::Of(clip_, 120.0), params);
    EXPECT_TRUE(out.ok()) << out.status();
    return MetricsOf(*out);
  }

  ChannelMetrics PaperKalman(double measurement_error) const {
    KalmanParams params;
    params.measurement_error = measurement_error;
    params.convention = KalmanConvention::kPaper;
    absl::StatusOr<FrameMatrix> out = FilterKalman(ClipView::Of(clip_, 120.0), params);
    EXPECT_TRUE(out.ok()) << out.status();
    return MetricsOf(*out);
  }

  ChannelMetrics CubicBSpline(int64_t control_points) const {
    absl::StatusOr<BSplineFit> fit =
        FitBSpline(ClipView::Of(clip_, 120.0), BSplineParams{3, control_points});
    EXPECT_TRUE(fit.ok()) << fit.status();
    return MetricsOf(fit->curve.EvaluateFrames(0, clip_.rows(), 120.0));
  }

  std::vector<double> raw_;
  FrameMatrix clip_;
};

TEST_F(PaperClipTest, RawChannelMatchesPublishedSm10AndSm20) {
  // Tables 4 and 5, channel 3: SM10 = 216.45, SM20 = 258.55.
  EXPECT_NEAR(Sm1(raw_), 216.45, 0.005);
  EXPECT_NEAR(Sm2(raw_), 258.55, 0.005);
}

TEST_F(PaperClipTest, PaperMovingAverageReproducesTables4To7) {
  struct Row {
    MovingAverageWindow type;
    int window;
    double sm1, sm2, pct_sm1, pct_sm2;  // Tables 4, 5, 6 and 7, channel 3.
  };
  const std::vector<Row> rows = {
      {MovingAverageWindow::kTrailing, 2, 168.40, 50.00, 22.20, 80.66},
      {MovingAverageWindow::kTrailing, 3, 140.58, 23.03, 35.05, 91.09},
      {MovingAverageWindow::kCentered, 3, 173.06, 40.23, 20.04, 84.44},
      {MovingAverageWindow::kCentered, 5, 154.78, 17.70, 28.49, 93.15},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(::testing::Message() << "window " << row.window);
    const ChannelMetrics m = PaperMovingAverage(row.type, row.window);
    EXPECT_NEAR(m.sm1_before, 216.45, 0.005);
    EXPECT_NEAR(m.sm1_after, row.sm1, 0.005);
    EXPECT_NEAR(m.sm2_after, row.sm2, 0.005);
    EXPECT_NEAR(m.pct_sm1, row.pct_sm1, 0.005);
    EXPECT_NEAR(m.pct_sm2, row.pct_sm2, 0.005);
  }
}

TEST_F(PaperClipTest, TextbookFiltersMatchNumpyOnThePapersClip) {
  // Expected: tests/reference/paper_clip_textbook.py (numpy windowed means truncated at the
  // ends, and the textbook Kalman recursion with q = 1e-4). The in-place paper convention feeds
  // smoothed values back into later windows, so the textbook trailing filters are rougher than
  // the published ones (asym. 2: 190.59 vs 168.40).
  struct Row {
    MovingAverageWindow type;
    int window;
    double sm1, sm2;
  };
  const std::vector<Row> rows = {{MovingAverageWindow::kTrailing, 2, 190.585268, 80.684568},
                                 {MovingAverageWindow::kTrailing, 3, 173.592930, 40.720748},
                                 {MovingAverageWindow::kCentered, 3, 173.755576, 40.888780},
                                 {MovingAverageWindow::kCentered, 5, 155.156296, 13.671315}};
  for (const Row& row : rows) {
    SCOPED_TRACE(::testing::Message() << "window " << row.window);
    MovingAverageParams params{row.window, row.type, MovingAverageConvention::kTextbook};
    absl::StatusOr<FrameMatrix> out = FilterMovingAverage(ClipView::Of(clip_, 120.0), params);
    ASSERT_TRUE(out.ok()) << out.status();
    const ChannelMetrics m = MetricsOf(*out);
    EXPECT_NEAR(m.sm1_after, row.sm1, 1e-6);
    EXPECT_NEAR(m.sm2_after, row.sm2, 1e-6);
  }
  const std::vector<std::pair<double, std::pair<double, double>>> kalman = {
      {0.005, {120.503024, 3.430071}},
      {0.01, {110.876937, 1.850265}},
      {0.02, {100.423223, 0.990799}}};
  for (const auto& [emea, expected] : kalman) {
    SCOPED_TRACE(::testing::Message() << "Emea " << emea);
    KalmanParams params;
    params.measurement_error = emea;
    absl::StatusOr<FrameMatrix> out = FilterKalman(ClipView::Of(clip_, 120.0), params);
    ASSERT_TRUE(out.ok()) << out.status();
    const ChannelMetrics m = MetricsOf(*out);
    EXPECT_NEAR(m.sm1_after, expected.first, 1e-6);
    EXPECT_NEAR(m.sm2_after, expected.second, 1e-6);
  }
}

TEST_F(PaperClipTest, PaperKalmanIsWithinTwoPercentOfPublishedSm1) {
  // Table 4, channel 3, Kalman: Emea 0.005 -> 127.76, 0.01 -> 110.64, 0.02 -> 88.94.
  const std::vector<std::pair<double, double>> rows = {
      {0.005, 127.76}, {0.01, 110.64}, {0.02, 88.94}};
  for (const auto& [emea, sm1] : rows) {
    SCOPED_TRACE(::testing::Message() << "Emea " << emea);
    const ChannelMetrics m = PaperKalman(emea);
    EXPECT_NEAR(m.sm1_after, sm1, 0.02 * sm1);
  }
  // Larger Emea is smoother (Table 4's trend).
  EXPECT_GT(PaperKalman(0.005).sm1_after, PaperKalman(0.01).sm1_after);
  EXPECT_GT(PaperKalman(0.01).sm1_after, PaperKalman(0.02).sm1_after);
}

TEST_F(PaperClipTest, BSplineFollowsThePapersTrendAndFlagsTwentyFiveControlPoints) {
  // Tables 4-7, B-spline p = 3: SM1 and SM2 fall as m goes 200 -> 100 -> 50 -> 25, and
  // %SM1 = 49.45 % at 25 control points exceeds the 30 % rule of thumb (Section 3.2).
  const ChannelMetrics m200 = CubicBSpline(200), m100 = CubicBSpline(100), m50 = CubicBSpline(50),
                       m25 = CubicBSpline(25);
  EXPECT_GT(m200.sm1_after, m100.sm1_after);
  EXPECT_GT(m100.sm1_after, m50.sm1_after);
  EXPECT_GT(m50.sm1_after, m25.sm1_after);
  EXPECT_GT(m200.sm2_after, m100.sm2_after);
  EXPECT_GT(m100.sm2_after, m50.sm2_after);
  EXPECT_GT(m50.sm2_after, m25.sm2_after);
  EXPECT_FALSE(m200.needs_review);  // Paper: 22.09 %.
  EXPECT_TRUE(m25.needs_review);    // Paper: 49.45 %.
  EXPECT_GT(m25.pct_sm1, 30.0);
  // The values themselves depend on knot placement the paper does not state; ours (uniform
  // clamped knots, scipy's make_lsq_spline gives the same) are within 10 % of the published
  // SM1 at every m: 175.34 vs 168.62, 148.59 vs 143.76, 135.72 vs 134.84, 118.02 vs 109.41.
  EXPECT_NEAR(m200.sm1_after, 175.34, 0.01);
  EXPECT_NEAR(m100.sm1_after, 148.59, 0.01);
  EXPECT_NEAR(m50.sm1_after, 135.72, 0.01);
  EXPECT_NEAR(m25.sm1_after, 118.02, 0.01);
}

TEST_F(PaperClipTest, PapersFiveHundredNinetyEightControlPointsIsRejected) {
  // The paper lists m = 598 for a 597-frame clip, one more than there are samples: singular.
  absl::StatusOr<BSplineFit> fit = FitBSpline(ClipView::Of(clip_, 120.0), BSplineParams{3, 598});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(fit.status().message(),
            "bspline.control_points = 598 exceeds the clip's 597 frames: the fit needs at least "
            "one sample per control point (control_points = frames interpolates)");
}

}  // namespace
}  // namespace smoothd
