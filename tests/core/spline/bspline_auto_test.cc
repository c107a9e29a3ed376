#include "core/spline/bspline_auto.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/signal/metrics.h"
#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"
#include "tests/support/amc.h"
#include "tests/support/noisy_signal.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;

using testing::SinesOnAStep;  // A mocap-like channel.

BSplineAutoFit Auto(const FrameMatrix& clip, const AutoControlPointsParams& params,
                    int degree = 3) {
  absl::StatusOr<BSplineAutoFit> fit =
      FitBSplineAuto(ClipView::Of(clip, kRate), BSplineParams{degree, 0}, params);
  EXPECT_TRUE(fit.ok()) << fit.status();
  return *std::move(fit);
}

std::vector<double> Column(const ChannelSpline& s, int64_t frames) {
  const FrameMatrix out = s.curve.EvaluateFrames(0, frames, kRate);
  return std::vector<double>(out.data(), out.data() + frames);
}

TEST(BSplineAutoTest, GcvChoiceIsCloseToTheOracleBestControlPoints) {
  // Five seeds at each of three noise levels, one channel each, n = 600 at 120 Hz. The oracle
  // is the dense scan m = 4..300 of the error against the truth. Li (1987): the GCV choice's
  // error over the oracle's tends to 1 as n grows; at n = 600 scipy's make_lsq_spline with the
  // exact GCV minimum gives ratios 1.06-1.34 on these signals (numpy's generator), and this
  // search measures 1.02-1.25 (mean 1.12) on std::mt19937_64's noise. Bound: 1.6 a channel,
  // 1.25 on average.
  const int64_t n = 600;
  const std::vector<double> sigmas = {0.2, 0.5, 1.0};
  const int seeds = 5;
  const int64_t channels = static_cast<int64_t>(sigmas.size()) * seeds;
  FrameMatrix clip(n, channels), truth(n, channels);
  for (int64_t c = 0; c < channels; ++c) {
    const testing::NoisyChannel signal =
        testing::MakeNoisyChannel(SinesOnAStep, n, kRate, sigmas[static_cast<size_t>(c / seeds)],
                                  static_cast<uint64_t>(100 + c));
    truth.col(c) = signal.truth;
    clip.col(c) = signal.noisy;
  }
  const BSplineAutoFit fit = Auto(clip, {});
  ASSERT_EQ(fit.channels.size(), static_cast<size_t>(channels));

  std::vector<double> oracle(static_cast<size_t>(channels), INFINITY);
  std::vector<double> min_gcv(static_cast<size_t>(channels), INFINITY);
  for (int64_t m = 4; m <= n / 2; ++m) {
    absl::StatusOr<BSplineFit> scan = FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, m});
    ASSERT_TRUE(scan.ok());
    const FrameMatrix out = scan->curve.EvaluateFrames(0, n, kRate);
    for (int64_t c = 0; c < channels; ++c) {
      const double mse = (out.col(c) - truth.col(c)).squaredNorm() / n;
      const double rss = (out.col(c) - clip.col(c)).squaredNorm();
      oracle[static_cast<size_t>(c)] = std::min(oracle[static_cast<size_t>(c)], mse);
      min_gcv[static_cast<size_t>(c)] =
          std::min(min_gcv[static_cast<size_t>(c)], n * rss / std::pow(n - m, 2));
    }
  }
  double sum_ratio = 0.0;
  for (int64_t c = 0; c < channels; ++c) {
    const size_t s = static_cast<size_t>(c);
    const ChannelSpline& chosen = fit.channels[s];
    const FrameMatrix out = chosen.curve.EvaluateFrames(0, n, kRate);
    const double mse = (out.col(0) - truth.col(c)).squaredNorm() / n;
    const double ratio = mse / oracle[s];
    sum_ratio += ratio;
    std::printf("sigma %.1f channel %2lld: GCV m = %lld, MSE ratio %.3f, %lld candidates\n",
                sigmas[s / seeds], static_cast<long long>(c),
                static_cast<long long>(chosen.control_points), ratio,
                static_cast<long long>(fit.choices[s].candidates));
    EXPECT_LE(ratio, 1.6) << "channel " << c;
    // The search finds the dense scan's GCV minimum or a local one within 5 % of it.
    EXPECT_LE(fit.choices[s].score, 1.05 * min_gcv[s]) << "channel " << c;
    EXPECT_GE(fit.choices[s].score, min_gcv[s] * (1 - 1e-9)) << "channel " << c;
    EXPECT_FALSE(fit.choices[s].in_band);
    // The residual RMS is the noise's, as n - m of n degrees of freedom leave it.
    EXPECT_NEAR(chosen.residual_rms, sigmas[s / seeds], 0.15 * sigmas[s / seeds]);
  }
  EXPECT_LE(sum_ratio / channels, 1.25);
  // The cheap search: at most 30 candidates a channel of the 297 of a dense scan.
  for (const AutoChoice& choice : fit.choices) EXPECT_LE(choice.candidates, 30);
}

TEST(BSplineAutoTest, ChannelsAreChosenAsIfFittedAlone) {
  // Sharing fits between channels that probe the same m changes nothing: each channel's choice
  // and curve are those of the channel fitted alone.
  const int64_t n = 500;
  FrameMatrix clip(n, 3);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (int64_t f = 0; f < n; ++f) {
    const double t = FrameTime(f, kRate);
    clip.row(f) << SinesOnAStep(t) + noise(rng), 0.2 * SinesOnAStep(1.7 * t) + noise(rng),
        5 * std::sin(6 * t) + 0.1 * noise(rng);
  }
  for (ControlPointCriterion criterion :
       {ControlPointCriterion::kGcv, ControlPointCriterion::kSm1Band}) {
    AutoControlPointsParams params;
    params.criterion = criterion;
    const BSplineAutoFit all = Auto(clip, params);
    for (int64_t c = 0; c < 3; ++c) {
      const FrameMatrix alone_clip = clip.col(c);
      const BSplineAutoFit alone = Auto(alone_clip, params);
      EXPECT_EQ(all.channels[static_cast<size_t>(c)].control_points,
                alone.channels[0].control_points);
      EXPECT_LT((all.channels[static_cast<size_t>(c)].curve.coefficients() -
                 alone.channels[0].curve.coefficients())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-9);
      EXPECT_EQ(all.choices[static_cast<size_t>(c)].pct_sm1, alone.choices[0].pct_sm1);
    }
  }
}

TEST(BSplineAutoTest, GcvTakesTheFewestControlPointsForAnExactPolynomial) {
  // A cubic is reproduced exactly by every cubic spline (bspline_fit_test's identity): the
  // residuals are rounding, which counts as an exact fit, and the smallest m, 4, wins.
  const int64_t n = 400;
  FrameMatrix clip(n, 1);
  for (int64_t f = 0; f < n; ++f) {
    const double t = FrameTime(f, kRate);
    clip(f, 0) = 2.0 - 3.0 * t + 0.5 * t * t - 0.1 * t * t * t;
  }
  const BSplineAutoFit fit = Auto(clip, {});
  EXPECT_EQ(fit.channels[0].control_points, 4);
  EXPECT_LT(fit.channels[0].residual_rms, 1e-12);
}

class PaperClipAutoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
    raw_ = testing::ReadPaperChannel3(amc);
    ASSERT_EQ(raw_.size(), 597u);
    clip_ = FrameMatrix::Map(raw_.data(), static_cast<Eigen::Index>(raw_.size()), 1);
  }
  std::vector<double> raw_;
  FrameMatrix clip_;
};

TEST_F(PaperClipAutoTest, Sm1BandPicksControlPointsInsideTheBand) {
  AutoControlPointsParams params;
  params.criterion = ControlPointCriterion::kSm1Band;
  const BSplineAutoFit fit = Auto(clip_, params);
  const ChannelSpline& s = fit.channels[0];
  const AutoChoice& choice = fit.choices[0];
  std::printf("11_01 root RZ, %%SM1 band [10, 15]: m = %lld, %%SM1 = %.2f, %lld candidates\n",
              static_cast<long long>(s.control_points), choice.pct_sm1,
              static_cast<long long>(choice.candidates));
  EXPECT_TRUE(choice.in_band);
  EXPECT_GE(choice.pct_sm1, 10.0);
  EXPECT_LE(choice.pct_sm1, 15.0);
  // The reported %SM1 is the metrics' (Eq. 10) of the curve at every frame (no gap here).
  const std::vector<double> out = Column(s, 597);
  EXPECT_NEAR(PercentChange(Sm1(raw_), Sm1(out)), choice.pct_sm1, 1e-9);
  // Consistency with the paper: Table 6 has %SM1 = 22.09 at m = 200 and 2.62 at 598, so the
  // band lies strictly between; with our uniform knots (paper_reproduction_test) m = 200 gives
  // 19.0 % and m = 300 gives 9.1 % (scipy's make_lsq_spline: 18.99, 9.09; the band holds
  // m = 229-296, not every m in between). The bisection in log m from [4, 298] probes
  // 35, 102, 174, 228 (all above the band) and 261, inside it (scipy: 10.685 %).
  EXPECT_EQ(s.control_points, 261);
  EXPECT_NEAR(choice.pct_sm1, 10.685, 0.001);
  EXPECT_GT(s.control_points, 200);
  EXPECT_LT(s.control_points, 300);
  EXPECT_EQ(choice.candidates, 5);
}

TEST_F(PaperClipAutoTest, GcvChoiceOnThePapersClipIsReported) {
  const BSplineAutoFit fit = Auto(clip_, {});
  const ChannelSpline& s = fit.channels[0];
  const AutoChoice& choice = fit.choices[0];
  std::printf("11_01 root RZ, GCV: m = %lld, GCV = %.4f, %%SM1 = %.2f, %lld candidates\n",
              static_cast<long long>(s.control_points), choice.score, choice.pct_sm1,
              static_cast<long long>(choice.candidates));
  // The channel is a real motion with little noise: GCV keeps nearly every wiggle, close to
  // the upper bound n / 2 = 298, and smooths less than the paper's band (%SM1 below 10 %): on
  // this clip the rule of thumb asks for about 10 % fewer control points than GCV. GCV is very
  // jagged here (scipy's dense scan, m = 4..298: 0.1128 at 277, 0.1583 at 279, 0.1058 at 281,
  // the global minimum, 0.1156 at 285): the search, whose finest lattice is 2.2 % (6 control
  // points here) apart, stops at 285, 9 % above the global minimum.
  EXPECT_EQ(s.control_points, 285);
  EXPECT_NEAR(choice.score, 0.11560, 1e-5);
  EXPECT_NEAR(choice.pct_sm1, 8.594, 0.001);
  EXPECT_LT(choice.pct_sm1, 10.0);
  EXPECT_FALSE(choice.in_band);
}

TEST(BSplineAutoTest, GapsAreReportedAndFilled) {
  // Channel 0: a slow sway (0.3 Hz) with a 60-frame gap; channel 1: the mocap-like curve with a
  // 4-frame gap; channel 2: complete. n = 600, sigma = 0.2.
  const int64_t n = 600;
  FrameMatrix clip(n, 3), truth(n, 3);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (int64_t f = 0; f < n; ++f) {
    const double t = FrameTime(f, kRate);
    truth.row(f) << 8 * std::sin(2 * M_PI * 0.3 * t) + 2, 0.5 * SinesOnAStep(t + 1.0),
        SinesOnAStep(t) - 4.0;
    for (int64_t c = 0; c < 3; ++c) clip(f, c) = truth(f, c) + noise(rng);
  }
  for (int64_t f = 250; f < 310; ++f) clip(f, 0) = NAN;
  for (int64_t f = 100; f < 104; ++f) clip(f, 1) = NAN;
  for (ControlPointCriterion criterion :
       {ControlPointCriterion::kGcv, ControlPointCriterion::kSm1Band}) {
    SCOPED_TRACE(criterion == ControlPointCriterion::kGcv ? "GCV" : "SM1 band");
    AutoControlPointsParams params;
    params.criterion = criterion;
    const BSplineAutoFit fit = Auto(clip, params);
    EXPECT_EQ(fit.channels[0].gaps, (std::vector<Gap>{{250, 60}}));
    EXPECT_EQ(fit.channels[1].gaps, (std::vector<Gap>{{100, 4}}));
    EXPECT_TRUE(fit.channels[2].gaps.empty());
    EXPECT_FALSE(fit.channels[2].regularized);
    const std::vector<double> filled = Column(fit.channels[0], n);
    const std::vector<double> short_gap = Column(fit.channels[1], n);
    double long_error = 0.0, short_error = 0.0;
    for (int64_t f = 250; f < 310; ++f) {
      ASSERT_TRUE(std::isfinite(filled[f]));
      long_error = std::max(long_error, std::abs(filled[f] - truth(f, 0)));
    }
    for (int64_t f = 100; f < 104; ++f) {
      short_error = std::max(short_error, std::abs(short_gap[f] - truth(f, 1)));
    }
    std::printf("m = %lld / %lld / %lld, fill errors: long gap %.3f, short gap %.3f\n",
                static_cast<long long>(fit.channels[0].control_points),
                static_cast<long long>(fit.channels[1].control_points),
                static_cast<long long>(fit.channels[2].control_points), long_error, short_error);
    // The short gap is filled as a sample-rich stretch is fitted: within 4 sigma of the truth.
    EXPECT_LT(short_error, 0.8);
    if (criterion == ControlPointCriterion::kGcv) {
      // GCV takes m = 11 for the slow sway (spans of 54 frames: the 60-frame gap leaves no span
      // empty, no penalty is needed) and the fill is as good as the fit: within one sigma.
      EXPECT_EQ(fit.channels[0].control_points, 11);
      EXPECT_FALSE(fit.channels[0].regularized);
      EXPECT_LT(long_error, 0.2);
    } else {
      // The band keeps most of the noise's SM1 (white noise dominates SM1), so it needs m
      // near the bound: the gap spans 27 knot spans and the gap penalties are needed. The
      // curvature penalty fills it as the smoothest curve joining the data (measured 1.7 units
      // off; the old coefficient penalty alone overshot by 53): the bound is
      // bspline_gap_fill_test's, the noise well under it.
      EXPECT_TRUE(fit.channels[0].regularized);
      EXPECT_LT(long_error, 5.0);
    }
    // The m searched stays at most half the valid samples: 270 for channel 0.
    EXPECT_LE(fit.channels[0].control_points, 270);
    for (const AutoChoice& choice : fit.choices) EXPECT_TRUE(std::isfinite(choice.score));
  }
}

TEST(BSplineAutoTest, Sm1BandThatCannotBeReachedTakesTheClosestControlPoints) {
  // A constant channel has SM10 = 0, so %SM1 = 0 at every m (Eq. 10's convention): the band
  // [10, 15] is out of reach from below, and the smoothest candidate, m = 4, is the closest.
  // Band [99.5, 100] on a noisy sine: even the smoothest fits keep more than 0.5 % of SM1; the
  // bisection closes on [4, 5] and takes the evaluated m closest to the band.
  const int64_t n = 300;
  FrameMatrix clip(n, 2);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (int64_t f = 0; f < n; ++f) clip.row(f) << 3.0, std::sin(FrameTime(f, kRate)) + noise(rng);
  AutoControlPointsParams params;
  params.criterion = ControlPointCriterion::kSm1Band;
  BSplineAutoFit fit = Auto(clip, params);
  EXPECT_FALSE(fit.choices[0].in_band);
  EXPECT_EQ(fit.channels[0].control_points, 4);
  EXPECT_EQ(fit.choices[0].pct_sm1, 0.0);
  params.min_pct_sm1 = 99.5;
  params.max_pct_sm1 = 100.0;
  fit = Auto(clip, params);
  EXPECT_FALSE(fit.choices[1].in_band);
  EXPECT_LT(fit.choices[1].pct_sm1, 99.5);
  EXPECT_LE(fit.channels[1].control_points, 8);
  for (int64_t m : {4, 5}) {  // Both ends of the closed bracket were evaluated.
    absl::StatusOr<BSplineFit> plain = FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, m});
    ASSERT_TRUE(plain.ok());
    const FrameMatrix out = plain->curve.EvaluateFrames(0, n, kRate);
    std::vector<double> in(static_cast<size_t>(n)), fitted(static_cast<size_t>(n));
    for (int64_t f = 0; f < n; ++f) {
      in[static_cast<size_t>(f)] = clip(f, 1);
      fitted[static_cast<size_t>(f)] = out(f, 1);
    }
    EXPECT_GE(fit.choices[1].pct_sm1, PercentChange(Sm1(in), Sm1(fitted))) << m;
  }
  // Explicit bounds are honoured: the band [10, 15] needs many control points on white noise
  // (every wiggle is noise), more than the 20 allowed here.
  params = AutoControlPointsParams{ControlPointCriterion::kSm1Band, 10.0, 15.0, 6, 20};
  fit = Auto(clip, params);
  EXPECT_FALSE(fit.choices[1].in_band);
  EXPECT_EQ(fit.channels[1].control_points, 20);
  EXPECT_GT(fit.choices[1].pct_sm1, 15.0);
}

TEST(BSplineAutoTest, ValidationMessagesNameTheFieldAndTheReason) {
  auto message = [](const AutoControlPointsParams& p) {
    return std::string(ValidateAutoControlPointsParams(p).message());
  };
  EXPECT_TRUE(ValidateAutoControlPointsParams({}).ok());
  AutoControlPointsParams p;
  p.min_pct_sm1 = -1;
  EXPECT_EQ(message(p), "auto_control_points.min_pct_sm1 = -1: must be >= 0 and < 100");
  p = {};
  p.max_pct_sm1 = 10;
  EXPECT_EQ(message(p),
            "auto_control_points.max_pct_sm1 = 10: must be above min_pct_sm1 = 10 and at most "
            "100");
  p.max_pct_sm1 = NAN;
  EXPECT_FALSE(ValidateAutoControlPointsParams(p).ok());
  p = {};
  p.min_control_points = -2;
  EXPECT_EQ(message(p), "auto_control_points.min_control_points = -2: must be >= 0");
  p = {};
  p.max_control_points = -1;
  EXPECT_EQ(message(p), "auto_control_points.max_control_points = -1: must be >= 0");
  p = {};
  p.min_control_points = 50;
  p.max_control_points = 40;
  EXPECT_EQ(message(p),
            "auto_control_points.max_control_points = 40 is below min_control_points = 50");
  p = {};
  p.criterion = static_cast<ControlPointCriterion>(7);
  EXPECT_EQ(message(p), "auto_control_points.criterion = 7: not one of gcv, sm1_band");

  FrameMatrix clip = FrameMatrix::Constant(10, 2, 1.0);
  for (int64_t f = 0; f < 7; ++f) clip(f, 1) = NAN;
  auto fit_message = [&](const BSplineParams& base, const AutoControlPointsParams& q) {
    absl::StatusOr<BSplineAutoFit> fit = FitBSplineAuto(ClipView::Of(clip, kRate), base, q);
    EXPECT_FALSE(fit.ok());
    EXPECT_EQ(fit.status().code(), absl::StatusCode::kInvalidArgument);
    return std::string(fit.status().message());
  };
  // Channel 1 has 3 valid samples, fewer than the 4 coefficients of a cubic.
  EXPECT_EQ(fit_message({3, 0}, {}),
            "auto_control_points.min_control_points: the lowest m = 4 exceeds the 3 valid "
            "samples of channel 1");
  EXPECT_EQ(fit_message({9, 0}, {}), "bspline.degree = 9: must be between 1 and 7");
  p = {};
  p.min_control_points = 2;
  EXPECT_EQ(fit_message({3, 0}, p),
            "auto_control_points.min_control_points = 2 is below degree + 1 = 4");
  p = {};
  p.max_control_points = 3;
  EXPECT_EQ(fit_message({3, 0}, p),
            "auto_control_points.max_control_points = 3 is below the lowest m = degree + 1 = 4");
  // base.control_points is ignored, even when invalid on its own.
  clip.col(1).setConstant(2.0);
  EXPECT_TRUE(FitBSplineAuto(ClipView::Of(clip, kRate), {3, -5}, {}).ok());
}

// fuzz_core_filters' finding (seed bspline_auto_nan_sm1_in_band): near DBL_MAX, SM1 overflows
// and %SM1 is NaN, which the band search took for inside the band.
TEST(BSplineAutoTest, ANanPercentSm1IsNeverInTheBand) {
  FrameMatrix clip(60, 1);
  for (int64_t f = 0; f < 60; ++f) clip(f, 0) = (f % 2 == 0 ? 1.0 : -1.0) * 1.7e308;
  AutoControlPointsParams params;
  params.criterion = ControlPointCriterion::kSm1Band;
  absl::StatusOr<BSplineAutoFit> fit =
      FitBSplineAuto(ClipView::Of(clip, 120.0), BSplineParams{}, params);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const AutoChoice& choice = fit->choices[0];
  EXPECT_TRUE(std::isnan(choice.pct_sm1));  // SM1 of the input is +Inf: Inf - x over Inf.
  EXPECT_FALSE(choice.in_band);
}

}  // namespace
}  // namespace smoothd
