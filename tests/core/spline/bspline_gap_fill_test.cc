// How a regularized FitBSpline fills long gaps (bspline_fit.h, "Gaps"): against the truth,
// against the fit of the complete data, on a straight line, at the clip's ends, and whatever the
// chunking. The signal is mocap-like: 600 frames at 120 Hz of a 10-unit 0.4 Hz swing plus a
// 3-unit step at 2.5 s, with white noise of 0.2; the gaps are centred on the step.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;
constexpr int64_t kFrames = 600;
constexpr double kSigma = 0.2;
constexpr int64_t kControlPoints[] = {40, 80, 160, 250};  // 16.2 to 2.4 frames a knot span.
constexpr uint64_t kSeeds = 20;

double Truth(double t) { return 10 * std::sin(2 * M_PI * 0.4 * t) + 3 * std::tanh((t - 2.5) * 4); }

double TruthSlope(double t) {
  const double th = std::tanh((t - 2.5) * 4);
  return 10 * 2 * M_PI * 0.4 * std::cos(2 * M_PI * 0.4 * t) + 12 * (1 - th * th);
}

FrameMatrix Noisy(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, kSigma);
  FrameMatrix clip(kFrames, 1);
  for (int64_t f = 0; f < kFrames; ++f) clip(f, 0) = Truth(FrameTime(f, kRate)) + noise(rng);
  return clip;
}

FrameMatrix WithGap(FrameMatrix clip, const Gap& gap) {
  for (int64_t f = gap.first; f < gap.first + gap.count; ++f) clip(f, 0) = NAN;
  return clip;
}

BSplineFit Fit(const FrameMatrix& clip, int64_t m, int degree = 3,
               double curvature_weight = BSplineParams{}.gap_curvature_weight) {
  BSplineParams params;
  params.degree = degree;
  params.control_points = m;
  params.gap_curvature_weight = curvature_weight;
  absl::StatusOr<BSplineFit> fit = FitBSpline(ClipView::Of(clip, kRate), params);
  EXPECT_TRUE(fit.ok()) << fit.status();
  return *std::move(fit);
}

double FillError(const BSplineFit& fit, const Gap& gap) {
  const FrameMatrix out = fit.curve.EvaluateFrames(0, kFrames, kRate);
  double worst = 0.0;
  for (int64_t f = gap.first; f < gap.first + gap.count; ++f) {
    worst = std::max(worst, std::abs(out(f, 0) - Truth(FrameTime(f, kRate))));
  }
  return worst;
}

// max |H - truth| over the gap, H the cubic Hermite interpolant of the truth's values and slopes
// at the samples either side: the error of the best smooth bridge, which knows the truth exactly
// at the gap's edges and nothing inside.
double HermiteError(const Gap& gap) {
  const double a = FrameTime(gap.first - 1, kRate), b = FrameTime(gap.first + gap.count, kRate);
  const double h = b - a;
  double worst = 0.0;
  for (int64_t f = gap.first; f < gap.first + gap.count; ++f) {
    const double t = FrameTime(f, kRate), u = (t - a) / h;
    const double bridge = (2 * u * u * u - 3 * u * u + 1) * Truth(a) +
                          (u * u * u - 2 * u * u + u) * h * TruthSlope(a) +
                          (-2 * u * u * u + 3 * u * u) * Truth(b) +
                          (u * u * u - u * u) * h * TruthSlope(b);
    worst = std::max(worst, std::abs(bridge - Truth(t)));
  }
  return worst;
}

// max |L - truth| over a gap at an end, L the straight line with the truth's value and slope at
// the sample next to the gap: the error of the best straight continuation.
double LinearContinuationError(const Gap& gap) {
  const int64_t edge = gap.first == 0 ? gap.count : gap.first - 1;
  const double te = FrameTime(edge, kRate);
  double worst = 0.0;
  for (int64_t f = gap.first; f < gap.first + gap.count; ++f) {
    const double t = FrameTime(f, kRate);
    worst = std::max(worst, std::abs(Truth(te) + TruthSlope(te) * (t - te) - Truth(t)));
  }
  return worst;
}

// Frames a knot span at degree 3.
double SpanFrames(int64_t m) {
  return static_cast<double>(kFrames - 1) / static_cast<double>(m - 3);
}

TEST(BSplineGapFillTest, LongGapFillIsWithinTheNoiseOfTheHermiteBridgeOfTheTruth) {
  // Bound: the Hermite bridge's error (0.07 for 60 frames, 0.53 for 120: the truth is smooth on
  // the gap's scale) plus 15 sigma. The fill is a cubic bridge between the fit's values and
  // slopes at the gap's edges, which carry the noise of the fit at its own resolution: at m = 250
  // (2.4 frames a span) an edge slope comes from a few frames, and the bridge carries its error
  // over the gap. Measured over seeds 1-20, the largest excess over the Hermite error grows with
  // m: 3.2, 6.4, 8.1 and 10.3 sigma for 60 frames, 5.4, 12.0, 11.7 and 12.5 for 120.
  // The floor alone (gap_curvature_weight = 0, close to the former rule: a 1e-6 coefficient
  // penalty) exceeds the bound at every m: the edge coefficients, supported by a few samples at
  // the tails of their basis functions, follow their noise and the fill extrapolates it (13 to
  // 600 units).
  for (const Gap& gap : {Gap{270, 60}, Gap{240, 120}}) {
    const double bound = HermiteError(gap) + 15 * kSigma;
    for (int64_t m : kControlPoints) {
      SCOPED_TRACE(::testing::Message() << gap.count << "-frame gap, m = " << m);
      double worst = 0.0, floor_only = 0.0;
      for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
        const FrameMatrix clip = WithGap(Noisy(seed), gap);
        const BSplineFit fit = Fit(clip, m);
        ASSERT_TRUE(fit.regularized[0]);  // The gap covers 3.7 to 49 knot spans.
        worst = std::max(worst, FillError(fit, gap));
        floor_only = std::max(floor_only, FillError(Fit(clip, m, 3, 0.0), gap));
      }
      std::printf("%lld-frame gap, m = %lld: fill error %.3f (bound %.3f), floor only %.1f\n",
                  static_cast<long long>(gap.count), static_cast<long long>(m), worst, bound,
                  floor_only);
      EXPECT_LE(worst, bound);
      EXPECT_GT(floor_only, bound);
    }
  }
}

TEST(BSplineGapFillTest, AFewSpansFromTheGapTheFitIsTheCompleteDataFit) {
  // Reference: the plain fit of the same noisy samples with none missing, the paper's fit as it
  // would have been without the gap. Three knot spans and more from the gap the two differ only
  // by what the missing samples did to the least-squares fit there (its influence decays span by
  // span) and by the penalty's reach, which is none: the curvature term acts only at the missing
  // frames, the floor is 1e-6 of the diagonal. Bound sigma / 2; measured over seeds 1-20 at most
  // 0.047 (= 0.24 sigma, m = 250).
  for (const Gap& gap : {Gap{270, 60}, Gap{240, 120}}) {
    for (int64_t m : kControlPoints) {
      SCOPED_TRACE(::testing::Message() << gap.count << "-frame gap, m = " << m);
      const double reach = 3 * SpanFrames(m);
      double worst = 0.0;
      for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
        const FrameMatrix complete = Noisy(seed);
        const FrameMatrix out =
            Fit(WithGap(complete, gap), m).curve.EvaluateFrames(0, kFrames, kRate);
        const FrameMatrix ref = Fit(complete, m).curve.EvaluateFrames(0, kFrames, kRate);
        for (int64_t f = 0; f < kFrames; ++f) {
          const double distance = f < gap.first ? static_cast<double>(gap.first - 1 - f)
                                                : static_cast<double>(f - gap.first - gap.count);
          if (distance >= reach) worst = std::max(worst, std::abs(out(f, 0) - ref(f, 0)));
        }
      }
      EXPECT_LE(worst, kSigma / 2);
    }
  }
}

TEST(BSplineGapFillTest, AStraightLineAcrossGapsIsReproduced) {
  // Identity: a line is a spline of every degree, has no residual, and both penalties vanish on
  // it (the curve's second differences, and the coefficients' divided differences at their
  // Greville abscissae, which are the line's values there). So the regularized fit is the line,
  // inside the gaps and at the clamped ends, to rounding.
  FrameMatrix line(kFrames, 1);
  for (int64_t f = 0; f < kFrames; ++f) line(f, 0) = 4.0 - 3.0 * FrameTime(f, kRate);
  const std::vector<std::vector<Gap>> patterns = {
      {{270, 60}}, {{240, 120}}, {{0, 60}}, {{540, 60}}, {{0, 60}, {240, 120}, {540, 60}}};
  for (int p = 1; p <= 5; ++p) {
    for (int64_t m : kControlPoints) {
      for (const std::vector<Gap>& gaps : patterns) {
        SCOPED_TRACE(::testing::Message() << "p " << p << ", m " << m << ", gap at "
                                          << gaps.front().first << " (" << gaps.size() << ")");
        FrameMatrix clip = line;
        for (const Gap& gap : gaps) clip = WithGap(clip, gap);
        const BSplineFit fit = Fit(clip, m, p);
        EXPECT_TRUE(fit.regularized[0]);
        const FrameMatrix out = fit.curve.EvaluateFrames(0, kFrames, kRate);
        EXPECT_LT((out - line).cwiseAbs().maxCoeff(), 1e-9 * 4.0);
      }
    }
  }
}

TEST(BSplineGapFillTest, GapsAtTheEndsAreContinuedByAStraightLine) {
  // Past the last sample only the penalties act, and both vanish on straight lines: the fill
  // continues the curve by a line, bent only where it meets the basis functions that reach a
  // sample (p + 1 spans in, checked for m >= 80, its second differences are below 1e-4 a
  // frame^2; measured 5e-5 over seeds 1-20, where the truth's reach 4e-3 and the noise's are 0.5).
  // Its error against the truth is the best straight continuation's (5.6 and 5.7: the swing
  // curves over 0.5 s) plus the edge slope's noise carried over 60 frames: measured over seeds
  // 1-20 at most 84 sigma more (m = 250; 14-35 sigma for m <= 160). Bound 100 sigma: with a
  // 1e-6 coefficient penalty alone the fill is off by 270 to 4400 units.
  for (const Gap& gap : {Gap{0, 60}, Gap{540, 60}}) {
    const double bound = LinearContinuationError(gap) + 100 * kSigma;
    for (int64_t m : kControlPoints) {
      SCOPED_TRACE(::testing::Message() << "gap at " << gap.first << ", m = " << m);
      const int64_t inner = static_cast<int64_t>(std::ceil(4 * SpanFrames(m)));
      double worst = 0.0, bend = 0.0;
      for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
        const BSplineFit fit = Fit(WithGap(Noisy(seed), gap), m);
        ASSERT_TRUE(fit.regularized[0]);
        worst = std::max(worst, FillError(fit, gap));
        const FrameMatrix out = fit.curve.EvaluateFrames(0, kFrames, kRate);
        const int64_t from = gap.first == 0 ? 1 : gap.first + inner;
        const int64_t to = gap.first == 0 ? gap.count - inner : kFrames - 2;
        for (int64_t f = from; f <= to; ++f) {
          bend = std::max(bend, std::abs(out(f - 1, 0) - 2 * out(f, 0) + out(f + 1, 0)));
        }
      }
      EXPECT_LE(worst, bound);
      EXPECT_LT(bend, 1e-4);
    }
  }
}

TEST(BSplineGapFillTest, OnlyAGapThatEmptiesAKnotSpanIsRegularized) {
  // m = 80: knot spans of 599 / 77 = 7.78 frames. The frames of span s are those with
  // knots[s] <= t < knots[s + 1]; a gap of exactly those frames empties it, one frame less does
  // not: the plain fit, scipy's make_lsq_spline with zero weights, is kept.
  const int64_t m = 80;
  const KnotVector knots = KnotVector::ClampedUniform(3, m, 0.0, FrameTime(kFrames - 1, kRate));
  const int64_t s = 40;
  int64_t first = -1, last = -1;
  for (int64_t f = 0; f < kFrames; ++f) {
    const double t = FrameTime(f, kRate);
    if (t >= knots.knots()[s] && t < knots.knots()[s + 1]) {
      if (first < 0) first = f;
      last = f;
    }
  }
  ASSERT_GE(last - first + 1, 7);
  const Gap whole{first, last - first + 1};
  EXPECT_TRUE(GapsLeaveAKnotSpanEmpty(knots, kFrames, kRate, {whole}));
  EXPECT_FALSE(GapsLeaveAKnotSpanEmpty(knots, kFrames, kRate, {{first, whole.count - 1}}));
  EXPECT_FALSE(GapsLeaveAKnotSpanEmpty(knots, kFrames, kRate, {{first + 1, whole.count - 1}}));
  // The clip's first and last frames are spans' edges too.
  EXPECT_TRUE(GapsLeaveAKnotSpanEmpty(knots, kFrames, kRate, {{0, 8}}));
  EXPECT_FALSE(GapsLeaveAKnotSpanEmpty(knots, kFrames, kRate, {{0, 7}}));
  const FrameMatrix clip = Noisy(1);
  EXPECT_TRUE(Fit(WithGap(clip, whole), m).regularized[0]);
  const FrameMatrix shorter = WithGap(clip, {first, whole.count - 1});
  const BSplineFit plain = Fit(shorter, m);
  EXPECT_FALSE(plain.regularized[0]);
  // The plain fit is the unpenalized one whatever the curvature weight.
  EXPECT_EQ(plain.curve.coefficients(), Fit(shorter, m, 3, 0.0).curve.coefficients());
}

TEST(BSplineGapFillTest, RegularizedFitDoesNotDependOnTheChunking) {
  // Both penalties are built at Solve() from the gap list, so chunks only change when frames
  // arrive: bit for bit the same coefficients. Three patterns: channel 0 complete (plain),
  // channel 1 a 120-frame gap, channel 2 the same and the last 10 frames.
  const int64_t c = 3;
  FrameMatrix clip(kFrames, c);
  const FrameMatrix noisy = Noisy(7);
  for (int64_t f = 0; f < kFrames; ++f) {
    clip.row(f) << noisy(f, 0), -noisy(f, 0), 2.0 * noisy(f, 0) + 1.0;
  }
  for (int64_t f = 250; f < 370; ++f) clip(f, 1) = clip(f, 2) = NAN;
  for (int64_t f = 590; f < kFrames; ++f) clip(f, 2) = NAN;  // A second pattern: 3 in all.
  const BSplineParams params{3, 160};
  const absl::StatusOr<BSplineFit> whole = FitBSpline(ClipView::Of(clip, kRate), params);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->regularized, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(whole->factorizations, 3);
  for (int64_t chunk : {int64_t{1}, int64_t{7}, int64_t{250}, kFrames}) {
    absl::StatusOr<BSplineAccumulator> acc = BSplineAccumulator::Create(params, kFrames, c, kRate);
    ASSERT_TRUE(acc.ok());
    for (int64_t f = 0; f < kFrames; f += chunk) {
      const int64_t k = std::min(chunk, kFrames - f);
      ASSERT_TRUE(acc->AddFrames(absl::MakeConstSpan(clip.data() + f * c, k * c)).ok());
    }
    const absl::StatusOr<BSplineFit> fit = acc->Solve();
    ASSERT_TRUE(fit.ok());
    EXPECT_EQ(fit->curve.coefficients(), whole->curve.coefficients()) << "chunk " << chunk;
  }
}

}  // namespace
}  // namespace smoothd
