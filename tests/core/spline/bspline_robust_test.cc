#include "core/spline/bspline_robust.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <vector>

#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"
#include "tests/support/noisy_signal.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;
constexpr int64_t kFrames = 600;
constexpr int64_t kControlPoints = 60;  // 10 frames a knot span.
constexpr double kSigma = 0.1;

FrameMatrix Evaluate(const BSplineCurve& curve) { return curve.EvaluateFrames(0, kFrames, kRate); }

FrameMatrix PlainFit(const FrameMatrix& clip) {
  absl::StatusOr<BSplineFit> fit =
      FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, kControlPoints});
  EXPECT_TRUE(fit.ok()) << fit.status();
  return Evaluate(fit->curve);
}

BSplineRobustFit Robust(const FrameMatrix& clip, const RobustParams& robust,
                        int64_t control_points = kControlPoints) {
  absl::StatusOr<BSplineRobustFit> fit =
      FitBSplineRobust(ClipView::Of(clip, kRate), BSplineParams{3, control_points}, robust);
  EXPECT_TRUE(fit.ok()) << fit.status();
  return *std::move(fit);
}

// The smooth signal with small noise, and the same with marker glitches: 12 isolated spikes
// (2 % of the samples) of +-20 and a burst of 5 consecutive frames at +20. The spikes keep 10
// frames from the ends: at a clamped end the first basis function is 1 at the first frame
// and falls as (1 - u)^3, so the end coefficient follows a spike there at almost no cost
// elsewhere and no reweighting can reject it (a limit of any robust fit of a clamped spline).
struct Spiked {
  FrameMatrix clean, spiked;
  std::set<int64_t> injected;
};

Spiked MakeSpiked(uint64_t seed) {
  Spiked s{FrameMatrix(kFrames, 1), FrameMatrix(kFrames, 1), {}};
  std::mt19937_64 rng(seed);
  s.clean = testing::MakeNoisyChannel(testing::SinesOnAStep, kFrames, kRate, kSigma, rng).noisy;
  s.spiked = s.clean;
  for (int64_t f = 300; f < 305; ++f) s.injected.insert(f);
  std::uniform_int_distribution<int64_t> frame(10, kFrames - 11);
  while (s.injected.size() < 17) {
    const int64_t f = frame(rng);
    if (f < 295 || f > 309) s.injected.insert(f);
  }
  int sign = 1;
  for (int64_t f : s.injected) {
    s.spiked(f, 0) += f >= 300 && f < 305 ? 20.0 : 20.0 * (sign = -sign);
  }
  return s;
}

TEST(BSplineRobustTest, SpikesDoNotPullTheRobustFit) {
  // Against the LS fit of the clean data (the best this m can do without the glitches): the
  // robust fits stay within 3 noise sigmas (0.3) everywhere, the plain LS fit of the spiked data
  // is pulled by several units (the burst alone moves a 10-frame span by about 5 x 20 / 10).
  // Measured on seeds 1-5: Huber 0.10-0.16, Tukey 0.025-0.075, LS 9.4-9.7; ratios 59-387.
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const Spiked s = MakeSpiked(seed);
    const FrameMatrix reference = PlainFit(s.clean);
    const double ls = (PlainFit(s.spiked) - reference).cwiseAbs().maxCoeff();
    for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kTukey}) {
      const BSplineRobustFit fit = Robust(s.spiked, RobustParams{loss});
      const double robust = (Evaluate(fit.channels[0].curve) - reference).cwiseAbs().maxCoeff();
      std::printf(
          "seed %llu %s: max deviation from the clean LS fit: robust %.4f, LS %.3f, "
          "ratio %.0f; %d iterations\n",
          static_cast<unsigned long long>(seed), loss == RobustLoss::kHuber ? "Huber" : "Tukey",
          robust, ls, ls / robust, fit.robust[0].iterations);
      EXPECT_LT(robust, 3 * kSigma);
      EXPECT_GT(ls, 5.0);
      EXPECT_GT(ls / robust, 25.0);
      EXPECT_TRUE(fit.robust[0].converged);
      // The scale is the noise's: the MAD of the residuals of a good fit, n - m of n degrees
      // of freedom (sqrt(540 / 600) = 0.95) and sampling error (+-6 % at n = 600).
      EXPECT_NEAR(fit.robust[0].scale, kSigma, 0.15 * kSigma);
    }
  }
}

TEST(BSplineRobustTest, OutlierCountFindsTheInjectedSpikes) {
  // Recall: every injected sample is flagged (a spike is 200 sigmas). Precision: Huber also
  // flags the noise beyond 2 x 1.345 = 2.69 scales (0.7 % of 583, about 4 samples); Tukey only
  // beyond 4.685 (3e-6): none. Measured on seeds 1-5: Huber precision 0.77-0.94, Tukey 1.
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const Spiked s = MakeSpiked(seed);
    for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kTukey}) {
      const BSplineRobustFit fit = Robust(s.spiked, RobustParams{loss});
      const RobustParams params{loss};
      const double unit = params.EffectiveTuning() * fit.robust[0].scale;
      const FrameMatrix out = Evaluate(fit.channels[0].curve);
      int64_t flagged = 0, hits = 0;
      for (int64_t f = 0; f < kFrames; ++f) {
        const double u = std::abs(s.spiked(f, 0) - out(f, 0)) / unit;
        const bool outlier = loss == RobustLoss::kHuber ? u > 2.0 : u >= 1.0;
        flagged += outlier;
        hits += outlier && s.injected.contains(f);
      }
      EXPECT_EQ(flagged, fit.robust[0].outliers);  // The documented definition.
      const double recall = static_cast<double>(hits) / static_cast<double>(s.injected.size());
      const double precision = static_cast<double>(hits) / static_cast<double>(flagged);
      std::printf("seed %llu %s: %lld outliers, recall %.2f, precision %.2f\n",
                  static_cast<unsigned long long>(seed),
                  loss == RobustLoss::kHuber ? "Huber" : "Tukey",
                  static_cast<long long>(fit.robust[0].outliers), recall, precision);
      EXPECT_EQ(recall, 1.0);
      EXPECT_GE(precision, loss == RobustLoss::kHuber ? 0.7 : 1.0);
    }
  }
}

TEST(BSplineRobustTest, HuberWithoutOutliersIsCloseToLeastSquares) {
  // Gaussian noise only: Huber at c = 1.345 is 95 % efficient, so its error against the truth
  // is about that of LS (MSE ratio 1 / 0.95 = 1.05 asymptotically, for a location estimate);
  // the curves differ by a fraction of sigma. Measured on seeds 11-20: mean MSE ratio 1.049,
  // 0.92-1.12 a seed; max |Huber - LS| at most 0.039 = 0.39 sigma.
  double sum_ratio = 0.0;
  for (uint64_t seed = 11; seed <= 20; ++seed) {
    const testing::NoisyChannel signal =
        testing::MakeNoisyChannel(testing::SinesOnAStep, kFrames, kRate, kSigma, seed);
    const FrameMatrix& truth = signal.truth;
    const FrameMatrix& clip = signal.noisy;
    const FrameMatrix ls = PlainFit(clip);
    const BSplineRobustFit fit = Robust(clip, {});
    const FrameMatrix huber = Evaluate(fit.channels[0].curve);
    const double ratio = (huber - truth).squaredNorm() / (ls - truth).squaredNorm();
    const double gap = (huber - ls).cwiseAbs().maxCoeff();
    std::printf("seed %llu: MSE ratio Huber / LS %.4f, max |Huber - LS| %.4f\n",
                static_cast<unsigned long long>(seed), ratio, gap);
    sum_ratio += ratio;
    EXPECT_LT(ratio, 1.2);
    EXPECT_LT(gap, 0.5 * kSigma);
  }
  EXPECT_LT(sum_ratio / 10, 1.1);
}

TEST(BSplineRobustTest, UnitWeightsGiveFitBSplineExactly) {
  // A tuning constant so large that no residual reaches it: every weight stays 1, the weights
  // repeat at the first step (a fixed point) and the LS start is returned as it is.
  const Spiked s = MakeSpiked(3);
  FrameMatrix clip(kFrames, 2);
  clip.col(0) = s.spiked.col(0);
  clip.col(1) = s.clean.col(0);
  for (int64_t f = 100; f < 130; ++f) clip(f, 1) = NAN;  // A gap: weight 0 there.
  RobustParams params;
  params.tuning = 1e6;
  const BSplineRobustFit fit = Robust(clip, params);
  absl::StatusOr<BSplineFit> plain =
      FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, kControlPoints});
  ASSERT_TRUE(plain.ok());
  for (int64_t c = 0; c < 2; ++c) {
    const size_t i = static_cast<size_t>(c);
    EXPECT_EQ(fit.channels[i].curve.coefficients(), plain->curve.coefficients().col(c));
    EXPECT_EQ(fit.channels[i].curve.knots().knots(), plain->curve.knots().knots());
    EXPECT_EQ(fit.robust[i].iterations, 0);
    EXPECT_TRUE(fit.robust[i].converged);
    EXPECT_EQ(fit.robust[i].outliers, 0);
    EXPECT_EQ(fit.channels[i].regularized, plain->regularized[i]);
    EXPECT_EQ(fit.channels[i].gaps, plain->gaps[i]);
    EXPECT_NEAR(fit.channels[i].residual_rms, plain->residual_rms[i], 1e-9);
  }
  EXPECT_EQ(fit.channels[1].gaps, (std::vector<Gap>{{100, 30}}));
}

TEST(BSplineRobustTest, GapsAreFilledByTheGapPenaltyAsInFitBSpline) {
  // bspline_fit_test's long-gap case: 60 missing frames with m = 120 (5 frames a span) leave
  // whole basis functions without data, so FitBSpline regularizes; the weighted fits need the
  // same penalty. With the isolated spikes, the robust fit stays close to the LS fit of the
  // clean data outside the gap (within 6 sigma: with 5 frames a span a spike's bounded pull
  // weighs more; measured: Huber 0.37, Tukey 0.43) and its fill close to the clean fill
  // (measured: 0.12, 0.16 with FitBSpline's curvature penalty across the gap; 2.1, 1.8 when
  // the fill hung on the few samples at its edges, which the weights change). The 5-frame burst is
  // one knot span at this m: the spline resolves it, so no fit can tell it from motion; its frames
  // are left out of the comparison.
  const Spiked s = MakeSpiked(4);
  FrameMatrix clean = s.clean, spiked = s.spiked;
  for (int64_t f = 400; f < 460; ++f) clean(f, 0) = spiked(f, 0) = NAN;
  absl::StatusOr<BSplineFit> plain = FitBSpline(ClipView::Of(clean, kRate), BSplineParams{3, 120});
  ASSERT_TRUE(plain.ok());
  ASSERT_TRUE(plain->regularized[0]);
  const FrameMatrix reference = Evaluate(plain->curve);
  for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kTukey}) {
    SCOPED_TRACE(loss == RobustLoss::kHuber ? "Huber" : "Tukey");
    const BSplineRobustFit fit = Robust(spiked, RobustParams{loss}, 120);
    EXPECT_TRUE(fit.channels[0].regularized);
    EXPECT_EQ(fit.channels[0].gaps, (std::vector<Gap>{{400, 60}}));
    const FrameMatrix out = Evaluate(fit.channels[0].curve);
    ASSERT_TRUE(out.allFinite());
    double inside = 0.0, outside = 0.0;
    for (int64_t f = 0; f < kFrames; ++f) {
      const double d = std::abs(out(f, 0) - reference(f, 0));
      if (f >= 400 && f < 460) {
        inside = std::max(inside, d);
      } else if (f < 290 || f >= 315) {
        outside = std::max(outside, d);
      }
    }
    std::printf(
        "%s, 60-frame gap: max deviation from the clean LS fit: in the gap %.3f, "
        "outside %.3f\n",
        loss == RobustLoss::kHuber ? "Huber" : "Tukey", inside, outside);
    EXPECT_LT(outside, 6 * kSigma);
    EXPECT_LT(inside, 1.0);
  }
}

TEST(BSplineRobustTest, ExactDataGivesZeroScaleAndIsRecovered) {
  // A cubic with three spikes: the robust fit converges to the cubic itself (measured error:
  // Huber 9e-10, Tukey 3e-14), the MAD scale goes to 0 (9e-14, 3e-15) and, for Tukey, the
  // spikes are the only outliers. An all-zero channel is an exact fit from the start.
  FrameMatrix clip(kFrames, 2);
  for (int64_t f = 0; f < kFrames; ++f) {
    const double t = FrameTime(f, kRate);
    clip(f, 0) = 1.0 + 2.0 * t - 0.3 * t * t + 0.05 * t * t * t;
    clip(f, 1) = 0.0;  // All zeros: an exact fit from the start.
  }
  const FrameMatrix exact = clip;
  for (int64_t f : {50, 300, 301}) clip(f, 0) += 10.0;
  for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kTukey}) {
    SCOPED_TRACE(loss == RobustLoss::kHuber ? "Huber" : "Tukey");
    RobustParams params{loss};
    params.max_iterations = 200;
    // Exact data has no noise floor for the default tolerance (1e-6 of the coefficients) to
    // sit below: the scale shrinks with the residuals, so the iteration must go on to 1e-8.
    params.tolerance = 1e-8;
    const BSplineRobustFit fit = Robust(clip, params);
    const FrameMatrix out = Evaluate(fit.channels[0].curve);
    EXPECT_LT((out.col(0) - exact.col(0)).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(fit.robust[0].scale, 1e-12);
    if (loss == RobustLoss::kTukey) {
      EXPECT_EQ(fit.robust[0].outliers, 3);
    } else {
      // Huber converges linearly here and stops (tolerance 1e-8) with clean residuals near
      // 1e-9, far above 2.69 x its floored scale (2e-11): they count too.
      EXPECT_GE(fit.robust[0].outliers, 3);
    }
    EXPECT_TRUE(fit.robust[0].converged);
    EXPECT_EQ(fit.robust[1].iterations, 0);
    EXPECT_TRUE(fit.robust[1].converged);
    EXPECT_EQ(fit.robust[1].scale, 0.0);
    EXPECT_EQ(fit.robust[1].outliers, 0);
    EXPECT_EQ(fit.channels[1].curve.coefficients().cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(BSplineRobustTest, IterationLimitIsReportedAsNotConverged) {
  const Spiked s = MakeSpiked(2);
  RobustParams params;
  params.max_iterations = 1;
  const BSplineRobustFit fit = Robust(s.spiked, params);
  EXPECT_EQ(fit.robust[0].iterations, 1);
  EXPECT_FALSE(fit.robust[0].converged);
}

TEST(BSplineRobustTest, ValidationMessagesNameTheFieldAndTheReason) {
  auto message = [](const RobustParams& p) {
    return std::string(ValidateRobustParams(p).message());
  };
  EXPECT_TRUE(ValidateRobustParams({}).ok());
  RobustParams p;
  p.loss = static_cast<RobustLoss>(5);
  EXPECT_EQ(message(p), "robust.loss = 5: not one of huber, tukey");
  p = {};
  p.tuning = -1;
  EXPECT_EQ(message(p), "robust.tuning = -1: must be a finite number >= 0");
  p.tuning = INFINITY;
  EXPECT_FALSE(ValidateRobustParams(p).ok());
  p = {};
  p.max_iterations = 0;
  EXPECT_EQ(message(p), "robust.max_iterations = 0: must be between 1 and 1000");
  p = {};
  p.tolerance = 0;
  EXPECT_EQ(message(p), "robust.tolerance = 0: must be above 0 and below 1");
  p.tolerance = NAN;
  EXPECT_FALSE(ValidateRobustParams(p).ok());
  // The B-spline parameters and the clip are FitBSpline's to check.
  const FrameMatrix clip = FrameMatrix::Constant(10, 1, 1.0);
  absl::StatusOr<BSplineRobustFit> fit =
      FitBSplineRobust(ClipView::Of(clip, kRate), BSplineParams{3, 2}, {});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.status().message(), "bspline.control_points = 2 is below degree + 1 = 4");
  EXPECT_EQ(RobustParams{RobustLoss::kTukey}.EffectiveTuning(), 4.685);
  EXPECT_EQ(RobustParams{}.EffectiveTuning(), 1.345);
}

}  // namespace
}  // namespace smoothd
