#include "core/spline/bspline_fit.h"

#include <cmath>
#include <random>
#include <vector>

#include "core/signal/metrics.h"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;

BSplineFit Fit(const FrameMatrix& clip, int degree, int64_t m) {
  absl::StatusOr<BSplineFit> fit = FitBSpline(ClipView::Of(clip, kRate), BSplineParams{degree, m});
  EXPECT_TRUE(fit.ok()) << fit.status();
  return *std::move(fit);
}

// Polynomial sum_k c_k t^k and its derivatives, t in seconds.
double Poly(const std::vector<double>& c, double t, int derivative = 0) {
  double value = 0.0;
  for (size_t k = static_cast<size_t>(derivative); k < c.size(); ++k) {
    double term = c[k];
    for (int d = 0; d < derivative; ++d) term *= static_cast<double>(k - static_cast<size_t>(d));
    value += term * std::pow(t, static_cast<double>(k - static_cast<size_t>(derivative)));
  }
  return value;
}

TEST(BSplineFitTest, ReproducesPolynomialsUpToItsDegreeWithDerivatives) {
  // Identity: a degree-p spline space contains every polynomial of degree <= p, so least
  // squares returns it exactly; its derivatives are the analytic ones.
  for (int p = 1; p <= 7; ++p) {
    std::vector<double> c(static_cast<size_t>(p + 1));
    for (int k = 0; k <= p; ++k) c[static_cast<size_t>(k)] = (k % 2 == 0 ? 1.5 : -0.75) / (k + 1);
    const int64_t n = 300;
    FrameMatrix clip(n, 1);
    for (int64_t f = 0; f < n; ++f) clip(f, 0) = Poly(c, FrameTime(f, kRate));
    const BSplineFit fit = Fit(clip, p, 12 + p);
    EXPECT_FALSE(fit.regularized[0]);
    for (int d = 0; d <= std::min(p, 2); ++d) {
      const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate, d);
      for (int64_t f = 0; f < n; f += 7) {
        const double t = FrameTime(f, kRate);
        ASSERT_NEAR(out(f, 0), Poly(c, t, d), 1e-9 * (1 + std::abs(Poly(c, t, d))))
            << "p " << p << " derivative " << d << " frame " << f;
        ASSERT_NEAR(fit.curve.Evaluate(t, 0, d), out(f, 0), 1e-12 * (1 + std::abs(out(f, 0))));
      }
    }
  }
}

TEST(BSplineFitTest, ConstantInputIsUnchanged) {
  FrameMatrix clip = FrameMatrix::Constant(200, 3, -12.5);
  const BSplineFit fit = Fit(clip, 3, 40);
  const FrameMatrix out = fit.curve.EvaluateFrames(0, 200, kRate);
  EXPECT_LT((out.array() + 12.5).abs().maxCoeff(), 1e-12);
}

TEST(BSplineFitTest, AsManyControlPointsAsSamplesInterpolates) {
  // m = n: the collocation matrix is square and (for small n, uniform knots) well conditioned,
  // so the curve passes through every sample.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int p : {1, 2, 3}) {
    const int64_t n = 20;
    FrameMatrix clip(n, 1);
    for (int64_t f = 0; f < n; ++f) clip(f, 0) = u(rng);
    const BSplineFit fit = Fit(clip, p, n);
    const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate);
    EXPECT_LT((out - clip).cwiseAbs().maxCoeff(), 1e-10) << "p " << p;
  }
}

TEST(BSplineFitTest, DerivativesMatchAnalyticOnesOfASmoothSignal) {
  // sin(2 pi t) sampled at 120 Hz for 5 s; a cubic spline with 200 control points (knot
  // spacing h = 1/40 s) approximates its derivatives 2 pi cos and -(2 pi)^2 sin within the
  // cubic-spline error bounds of Hall & Meyer (1976): |f' - s'| <= h^3 |f''''| / 24 = 1.0e-3
  // and |f'' - s''| <= 3 h^2 |f''''| / 8 = 0.37, |f''''| = (2 pi)^4 (away from the clamped
  // ends, where a least-squares spline's derivatives are least constrained).
  const int64_t n = 600;
  const double w = 2 * M_PI;
  FrameMatrix clip(n, 1);
  for (int64_t f = 0; f < n; ++f) clip(f, 0) = std::sin(w * FrameTime(f, kRate));
  const BSplineFit fit = Fit(clip, 3, 200);
  const FrameMatrix v = fit.curve.EvaluateFrames(0, n, kRate, 1);
  const FrameMatrix a = fit.curve.EvaluateFrames(0, n, kRate, 2);
  for (int64_t f = 30; f < n - 30; ++f) {
    const double t = FrameTime(f, kRate);
    const double h = 1.0 / 40, f4 = std::pow(w, 4);
    ASSERT_NEAR(v(f, 0), w * std::cos(w * t), h * h * h * f4 / 24) << f;
    ASSERT_NEAR(a(f, 0), -w * w * std::sin(w * t), 3 * h * h * f4 / 8) << f;
  }
}

TEST(BSplineFitTest, ChunkingDoesNotChangeTheResult) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int64_t n = 1000, c = 5;
  FrameMatrix clip(n, c);
  for (int64_t f = 0; f < n; ++f) {
    for (int64_t k = 0; k < c; ++k) clip(f, k) = std::sin(0.01 * f * (k + 1)) + 0.1 * noise(rng);
  }
  clip(500, 2) = NAN;
  const BSplineFit whole = Fit(clip, 3, 100);
  for (int64_t chunk : {1, 7, 1000}) {
    absl::StatusOr<BSplineAccumulator> acc = BSplineAccumulator::Create({3, 100}, n, c, kRate);
    ASSERT_TRUE(acc.ok());
    for (int64_t f = 0; f < n; f += chunk) {
      const int64_t k = std::min(chunk, n - f);
      ASSERT_TRUE(acc->AddFrames(absl::MakeConstSpan(clip.data() + f * c, k * c)).ok());
    }
    absl::StatusOr<BSplineFit> fit = acc->Solve();
    ASSERT_TRUE(fit.ok());
    // Bit for bit: frames are accumulated in the same order whatever the chunking.
    EXPECT_EQ(fit->curve.coefficients(), whole.curve.coefficients()) << "chunk " << chunk;
  }
}

TEST(BSplineFitTest, EvaluatingInChunksEqualsEvaluatingAtOnce) {
  FrameMatrix clip(300, 2);
  for (int64_t f = 0; f < 300; ++f) clip.row(f) << std::sin(0.05 * f), std::cos(0.03 * f);
  const BSplineFit fit = Fit(clip, 3, 30);
  const FrameMatrix all = fit.curve.EvaluateFrames(0, 300, kRate, 1);
  EXPECT_EQ(fit.curve.EvaluateFrames(100, 50, kRate, 1), all.middleRows(100, 50));
}

TEST(BSplineFitTest, ChannelsWithTheSameGapsShareOneFactorization) {
  // Five channels: three complete, two with the same gap, one with another gap: 3 patterns.
  const int64_t n = 400;
  FrameMatrix clip(n, 6);
  for (int64_t f = 0; f < n; ++f) {
    for (int64_t k = 0; k < 6; ++k) clip(f, k) = std::sin(0.02 * f + k);
  }
  for (int64_t f = 100; f < 105; ++f) clip(f, 3) = clip(f, 4) = NAN;
  clip(250, 5) = NAN;
  const BSplineFit fit = Fit(clip, 3, 60);
  EXPECT_EQ(fit.factorizations, 3);
  EXPECT_EQ(fit.gaps[3], (std::vector<Gap>{{100, 5}}));
  EXPECT_EQ(fit.gaps[5], (std::vector<Gap>{{250, 1}}));
  EXPECT_TRUE(fit.gaps[0].empty());
  // A channel fitted alone gives the same curve as within the group (one solve per column).
  FrameMatrix alone = clip.col(3);
  const BSplineFit single = Fit(alone, 3, 60);
  EXPECT_LT(
      (single.curve.coefficients().col(0) - fit.curve.coefficients().col(3)).cwiseAbs().maxCoeff(),
      1e-12);
}

TEST(BSplineFitTest, ShortGapIsFilledByThePlainFit) {
  // A 5-frame gap in a 0.5 Hz sine with 40 control points over 400 frames (10 frames a span):
  // no span is empty, the fit needs no penalty, and the curve inside the gap follows the sine
  // within the cubic-spline bound 5 h^4 |f''''| / 384 = 6.1e-5 (h = 1/12 s, |f''''| = pi^4),
  // as closely as the fit of the complete signal does.
  const int64_t n = 400;
  FrameMatrix clip(n, 1);
  for (int64_t f = 0; f < n; ++f) clip(f, 0) = std::sin(M_PI * FrameTime(f, kRate));
  FrameMatrix gapped = clip;
  for (int64_t f = 200; f < 205; ++f) gapped(f, 0) = NAN;
  const BSplineFit fit = Fit(gapped, 3, 40);
  EXPECT_FALSE(fit.regularized[0]);
  const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate);
  const FrameMatrix complete = Fit(clip, 3, 40).curve.EvaluateFrames(0, n, kRate);
  const double bound = 5 * std::pow(1.0 / 12, 4) * std::pow(M_PI, 4) / 384;
  for (int64_t f = 200; f < 205; ++f) {
    EXPECT_NEAR(out(f, 0), clip(f, 0), bound) << f;
    EXPECT_NEAR(out(f, 0), complete(f, 0), bound) << f;
  }
}

TEST(BSplineFitTest, LongGapIsFilledSmoothlyWithTheGapPenalty) {
  // 60 missing frames leave whole knot spans without data: the plain normal matrix is singular,
  // the penalties make it well-posed, and the fill is smooth: between the values at the gap's
  // edges, with no second difference larger than the data's own. (Noisy gaps and every m:
  // bspline_gap_fill_test.cc.)
  const int64_t n = 600;
  FrameMatrix clip(n, 1);
  for (int64_t f = 0; f < n; ++f) clip(f, 0) = std::sin(0.5 * M_PI * FrameTime(f, kRate));
  for (int64_t f = 270; f < 330; ++f) clip(f, 0) = NAN;
  const BSplineFit fit = Fit(clip, 3, 120);
  EXPECT_TRUE(fit.regularized[0]);
  EXPECT_EQ(fit.gaps[0], (std::vector<Gap>{{270, 60}}));
  const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate);
  ASSERT_TRUE(out.allFinite());
  // Outside the gap the fit still follows the data: the curvature penalty acts only at the
  // missing frames, the floor is 1e-6 of the diagonal.
  for (int64_t f = 0; f < 260; f += 13) {
    EXPECT_NEAR(out(f, 0), std::sin(0.5 * M_PI * FrameTime(f, kRate)), 1e-5) << f;
  }
  const double lo = std::min(out(269, 0), out(330, 0)) - 0.05;
  const double hi = std::max(out(269, 0), out(330, 0)) + 0.05;
  double max_second = 0.0;
  for (int64_t f = 268; f < 332; ++f) {
    if (f >= 270 && f < 330) {
      EXPECT_GE(out(f, 0), lo) << f;
      EXPECT_LE(out(f, 0), hi) << f;
    }
    max_second = std::max(max_second, std::abs(out(f - 1, 0) - 2 * out(f, 0) + out(f + 1, 0)));
  }
  // The sine's own second difference peaks at (0.5 pi / 120)^2 = 1.7e-4 per frame^2.
  EXPECT_LT(max_second, 1e-3);
}

TEST(BSplineFitTest, AGapAtAClampedEndOfAFineFitIsFilledNotExtrapolatedFromRounding) {
  // Found by fuzz_core_fits: a constant with only frame 0 missing, degree 5, m close to n. The
  // first basis function then has a few percent of one sample's weight; before the weak-support
  // rule its coefficient came from rounding (frame 0 filled with -441.96 for 999979). Identity:
  // a constant is reproduced.
  for (int64_t m : {231, 288}) {
    FrameMatrix clip = FrameMatrix::Constant(342, 1, 999979.0);
    clip(0, 0) = NAN;
    const BSplineFit fit = Fit(clip, 5, m);
    EXPECT_TRUE(fit.regularized[0]) << m;
    const FrameMatrix out = fit.curve.EvaluateFrames(0, 342, kRate);
    EXPECT_LT((out.array() - 999979.0).abs().maxCoeff(), 1e-9 * 999979.0) << m;
  }
}

TEST(BSplineFitTest, OneHourClipWithFortyThousandControlPointsFits) {
  // 432,000 frames (1 h at 120 Hz), m = 40,000: the band solver needs O(m p) memory, where a
  // dense m x m normal matrix would take 12.8 GB. A 0.2 Hz sine (h = 10.8 frames a span) is
  // fitted within the cubic-spline bound 5 h^4 |f| / 384 (h = 0.09 s, |f| = (0.4 pi)^4).
  const int64_t n = 432000;
  const double w = 0.4 * M_PI;
  FrameMatrix clip(n, 1);
  for (int64_t f = 0; f < n; ++f) clip(f, 0) = std::sin(w * FrameTime(f, kRate));
  const BSplineFit fit = Fit(clip, 3, 40000);
  const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate);
  const double h = (n - 1) / kRate / (40000 - 3);
  EXPECT_LT((out - clip).cwiseAbs().maxCoeff(), 5 * std::pow(h, 4) * std::pow(w, 4) / 384);
}

TEST(BSplineFitTest, ResidualRmsFromTheNormalEquationsEqualsTheDirectOne) {
  // Identity: |y - B P|^2 = y^T y - 2 P^T B^T y + P^T G P. Compared with the RMS of the
  // evaluated curve minus the samples, on a noisy mocap-like signal in degrees with a gap.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  const int64_t n = 2000;
  FrameMatrix clip(n, 2);
  for (int64_t f = 0; f < n; ++f) {
    clip(f, 0) = 90 * std::sin(0.004 * f) + noise(rng);
    clip(f, 1) = -40 + 5 * std::cos(0.01 * f) + noise(rng);
  }
  for (int64_t f = 700; f < 704; ++f) clip(f, 1) = NAN;
  const BSplineFit fit = Fit(clip, 3, 150);
  const FrameMatrix out = fit.curve.EvaluateFrames(0, n, kRate);
  for (int64_t c = 0; c < 2; ++c) {
    double sum = 0.0;
    int64_t valid = 0;
    for (int64_t f = 0; f < n; ++f) {
      if (std::isnan(clip(f, c))) continue;
      sum += (out(f, c) - clip(f, c)) * (out(f, c) - clip(f, c));
      ++valid;
    }
    const double direct = std::sqrt(sum / valid);
    EXPECT_NEAR(fit.residual_rms[static_cast<size_t>(c)], direct, 1e-7 * direct) << c;
    EXPECT_GT(direct, 0.25);  // About the noise's 0.3: the fit is not interpolating.
  }
}

TEST(BSplineFitTest, InvalidParametersAndInputsNameTheField) {
  FrameMatrix clip = FrameMatrix::Constant(10, 1, 1.0);
  const ClipView view = ClipView::Of(clip, kRate);
  EXPECT_EQ(FitBSpline(view, {0, 5}).status().message(),
            "bspline.degree = 0: must be between 1 and 7");
  EXPECT_EQ(FitBSpline(view, {8, 9}).status().message(),
            "bspline.degree = 8: must be between 1 and 7");
  EXPECT_EQ(FitBSpline(view, {3, 3}).status().message(),
            "bspline.control_points = 3 is below degree + 1 = 4");
  EXPECT_EQ(FitBSpline(view, {3, 11}).status().message(),
            "bspline.control_points = 11 exceeds the clip's 10 frames: the fit needs at least one "
            "sample per control point (control_points = frames interpolates)");
  EXPECT_EQ(FitBSpline(view, {3, 5, 0.0}).status().message(),
            "bspline.gap_penalty = 0: must be >= 1e-12 and <= 1");
  EXPECT_EQ(FitBSpline(view, {3, 5, 1e-6, -1.0}).status().message(),
            "bspline.gap_curvature_weight = -1: must be >= 0 and <= 1e8");
  EXPECT_EQ(FitBSpline(view, {3, 5, 1e-6, NAN}).status().message(),
            "bspline.gap_curvature_weight = nan: must be >= 0 and <= 1e8");
  FrameMatrix gapped = clip;
  for (int f = 0; f < 6; ++f) gapped(f, 0) = NAN;
  EXPECT_EQ(FitBSpline(ClipView::Of(gapped, kRate), {3, 5}).status().message(),
            "bspline.control_points = 5 exceeds the 4 valid samples of channel 0");
  FrameMatrix inf = clip;
  inf(4, 0) = -INFINITY;
  EXPECT_EQ(FitBSpline(ClipView::Of(inf, kRate), {3, 5}).status().message(),
            "clip sample at frame 4, channel 0 is -Inf: samples must be finite (NaN marks a "
            "missing sample)");
  absl::StatusOr<BSplineAccumulator> acc = BSplineAccumulator::Create({3, 5}, 10, 2, kRate);
  ASSERT_TRUE(acc.ok());
  EXPECT_EQ(acc->AddFrames(std::vector<double>(3, 0.0)).message(),
            "chunk has 3 values, not a whole number of 2-channel frames");
  EXPECT_EQ(acc->AddFrames(std::vector<double>(22, 0.0)).message(),
            "chunk brings the clip to 11 frames, more than the 10 declared");
  EXPECT_EQ(acc->Solve().status().message(), "clip has 0 frames of the 10 declared");
}

}  // namespace
}  // namespace smoothd
