#include "core/penalized/pspline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "Eigen/Dense"
#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"
#include "tests/support/dense_penalized.h"
#include "tests/support/noisy_signal.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;

PSplineFit Fit(const FrameMatrix& clip, const PSplineParams& params) {
  absl::StatusOr<PSplineFit> out = FitPSpline(ClipView::Of(clip, kRate), params);
  EXPECT_TRUE(out.ok()) << out.status();
  return *std::move(out);
}

PSplineParams Fixed(int64_t m, int order, double lambda,
                    LambdaCriterion criterion = LambdaCriterion::kGcv, int degree = 3) {
  PSplineParams params;
  params.degree = degree;
  params.control_points = m;
  params.penalty_order = order;
  params.lambda = lambda;
  params.criterion = criterion;
  return params;
}

FrameMatrix Evaluated(const PSplineFit& fit, int64_t frames) {
  return fit.curve.EvaluateFrames(0, frames, kRate);
}

// The cardinal B-spline of degree p on the knots 0, 1, ..., p + 1, by its truncated-power form
// (de Boor, "A Practical Guide to Splines", ch. IX): an independent evaluation of the basis.
double Cardinal(int p, double x) {
  if (x <= 0.0 || x >= p + 1.0) return 0.0;
  double sum = 0.0, binomial = 1.0, factorial = 1.0;
  for (int k = 1; k <= p; ++k) factorial *= k;
  for (int k = 0; k <= p + 1; ++k) {
    if (x > k) sum += (k % 2 == 0 ? 1.0 : -1.0) * binomial * std::pow(x - k, p);
    binomial = binomial * (p + 1 - k) / (k + 1);
  }
  return sum / factorial;
}

// Eilers & Marx's P-spline, densely: B_j(t) = N_p((t - start) / h + p - j), the B-splines on
// equally spaced knots continuing p spans past the ends; D_d as numpy.diff(eye(m), d, axis=0).
struct Dense {
  Eigen::VectorXd fitted;    // B c at every frame.
  Eigen::VectorXd leverage;  // diag(B A^-1 B^T W).
  double trace = 0.0;
};
// B (n x m) on the extended knots.
Eigen::MatrixXd DenseDesign(int64_t n, int p, int64_t m) {
  const double h = ((n - 1) / kRate) / static_cast<double>(m - p);
  Eigen::MatrixXd b(n, m);
  for (int64_t f = 0; f < n; ++f) {
    for (int64_t j = 0; j < m; ++j)
      b(f, j) = Cardinal(p, (f / kRate) / h + p - static_cast<double>(j));
  }
  return b;
}
Dense DensePSpline(const Eigen::VectorXd& y, int p, int64_t m, int d, double lambda) {
  const int64_t n = y.size();
  const Eigen::MatrixXd b = DenseDesign(n, p, m), D = testing::DifferenceMatrix(m, d);
  Eigen::VectorXd w(n), wy(n);
  for (int64_t i = 0; i < n; ++i) {
    w[i] = std::isnan(y[i]) ? 0.0 : 1.0;
    wy[i] = std::isnan(y[i]) ? 0.0 : y[i];
  }
  const Eigen::MatrixXd gram = b.transpose() * w.asDiagonal() * b;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(gram + lambda * D.transpose() * D);
  const Eigen::VectorXd c = ldlt.solve(b.transpose() * wy);
  const Eigen::MatrixXd hat = b * ldlt.solve(b.transpose() * w.asDiagonal());
  return Dense{b * c, hat.diagonal(), hat.trace()};
}

// The same fit as least squares (tests/support/dense_penalized.h): the reference at a large
// lambda, where the normal equations above lose digits to their squared condition number.
Eigen::VectorXd DensePSplineLeastSquares(const Eigen::VectorXd& y, int p, int64_t m, int d,
                                         double lambda) {
  const Eigen::MatrixXd b = DenseDesign(y.size(), p, m);
  return b * testing::DensePenalizedLeastSquares(b, y, testing::DifferenceMatrix(m, d), lambda);
}

// A test channel: a mix of sines of the frame index, plus noise sigma.
Eigen::VectorXd Noisy(int64_t n, uint64_t seed, double sigma) {
  auto truth = [](double i) { return std::sin(0.09 * i) + 0.3 * std::cos(0.02 * i) + 2.0; };
  return testing::MakeNoisyChannel(truth, n, 1.0, sigma, seed).noisy.col(0);
}

FrameMatrix Column(const Eigen::VectorXd& y) {
  FrameMatrix m(y.size(), 1);
  m.col(0) = y;
  return m;
}

TEST(PSplineTest, MatchesADenseEilersMarxFit) {
  // The fitted curve, tr H, GCV and LOO against the dense extended-knot P-spline (an
  // independent basis evaluation), with gaps inside and at both ends, several p, m, d, lambda.
  Eigen::VectorXd y = Noisy(150, 1, 0.2);
  for (int64_t i : {0, 1, 2, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 149}) y[i] = NAN;
  struct Case {
    int p;
    int64_t m;
    int d;
  };
  for (const Case& k : {Case{3, 40, 2}, Case{3, 12, 3}, Case{2, 30, 1}, Case{1, 25, 2},
                        Case{5, 30, 4}, Case{3, 4, 2}, Case{3, 7, 2}}) {
    for (double lambda : {0.01, 5.0, 1e4}) {
      const Dense dense = DensePSpline(y, k.p, k.m, k.d, lambda);
      for (LambdaCriterion criterion : {LambdaCriterion::kGcv, LambdaCriterion::kLeaveOneOut}) {
        const PSplineFit fit = Fit(Column(y), Fixed(k.m, k.d, lambda, criterion, k.p));
        EXPECT_LT((Evaluated(fit, y.size()).col(0) - dense.fitted).cwiseAbs().maxCoeff(), 1e-9)
            << "p " << k.p << " m " << k.m << " d " << k.d << " lambda " << lambda;
        EXPECT_NEAR(fit.effective_dof[0], dense.trace, 1e-9 * dense.trace);
        double rss = 0.0, loo = 0.0, n = 0.0;
        for (int64_t i = 0; i < y.size(); ++i) {
          if (std::isnan(y[i])) continue;
          const double r = y[i] - dense.fitted[i];
          rss += r * r;
          loo += std::pow(r / (1.0 - dense.leverage[i]), 2);
          n += 1.0;
        }
        // Craven & Wahba's GCV and the exact LOO form, over the valid samples.
        const double expected =
            criterion == LambdaCriterion::kGcv ? n * rss / std::pow(n - dense.trace, 2) : loo / n;
        EXPECT_NEAR(fit.score[0], expected, 1e-8 * expected)
            << "p " << k.p << " m " << k.m << " d " << k.d << " lambda " << lambda;
      }
    }
  }
}

TEST(PSplineTest, LooScoreEqualsBruteForceLeaveOneOutRefits) {
  // (y_i - yhat_i) / (1 - h_ii) = y_i - yhat_{-i}(t_i): refit without sample i (same knots).
  Eigen::VectorXd y = Noisy(60, 2, 0.3);
  y[30] = NAN;
  const PSplineParams params = Fixed(20, 2, 3.0, LambdaCriterion::kLeaveOneOut);
  double sum = 0.0;
  int valid = 0;
  for (int64_t i = 0; i < y.size(); ++i) {
    if (std::isnan(y[i])) continue;
    Eigen::VectorXd without = y;
    without[i] = NAN;
    const PSplineFit refit = Fit(Column(without), params);
    sum += std::pow(y[i] - refit.curve.Evaluate(i / kRate, 0), 2);
    ++valid;
  }
  EXPECT_NEAR(Fit(Column(y), params).score[0], sum / valid, 1e-9 * sum / valid);
}

TEST(PSplineTest, LambdaToZeroIsThePlainLeastSquaresSpline) {
  // lambda -> 0 leaves B^T W B c = B^T W y: FitBSpline's fit on the same knots (the P-spline
  // works in other coefficients, but the curve is the same). The extended B-splines that
  // reach furthest past the ends carry little data (N_0 <= 1/p! on the first span), so the
  // penalty moves them by ~lambda / their Gram weight: 8e-5 at lambda = 1e-9 for p = 5, hence
  // 1e-13 here (measured 8e-9 for p = 5, 2e-12 for p = 3).
  const Eigen::VectorXd y = Noisy(300, 3, 0.5);
  for (int p : {1, 3, 5}) {
    const BSplineParams plain{p, 40};
    absl::StatusOr<BSplineFit> reference = FitBSpline(ClipView::Of(Column(y), kRate), plain);
    ASSERT_TRUE(reference.ok());
    const PSplineFit fit = Fit(Column(y), Fixed(40, 2, 1e-13, LambdaCriterion::kGcv, p));
    const FrameMatrix expected = reference->curve.EvaluateFrames(0, 300, kRate);
    EXPECT_LT((Evaluated(fit, 300) - expected).cwiseAbs().maxCoeff(), 1e-7) << p;
    EXPECT_NEAR(fit.effective_dof[0], 40.0, 1e-6) << p;  // tr H = m for least squares.
    // Both curves have the same knots, so the same derivatives.
    EXPECT_NEAR(fit.curve.Evaluate(1.0, 0, 1), reference->curve.Evaluate(1.0, 0, 1), 1e-4);
  }
}

TEST(PSplineTest, PolynomialsBelowThePenaltyOrderAreUnchangedByAnyLambda) {
  // On the extended knots a polynomial of degree < d <= p + 1 has coefficients polynomial in j
  // (Marsden's identity), which D_d annihilates: no lambda changes it, ends and gaps included.
  // (Penalizing the clamped coefficients instead bends a line within p spans of each end by
  // 0.064 here, d = 2, m = 153: see pspline.h.)
  const int64_t n = 600;
  for (int d = 1; d <= 4; ++d) {
    Eigen::VectorXd truth(n), y(n);
    for (int64_t i = 0; i < n; ++i) {
      const double x = i / kRate - 2.0;
      truth[i] = 1.0 + (d > 1 ? 2.0 * x : 0.0) + (d > 2 ? -0.5 * x * x : 0.0) +
                 (d > 3 ? 0.1 * x * x * x : 0.0);
      y[i] = (i < 7 || (i >= 200 && i < 260) || i >= 590) ? NAN : truth[i];
    }
    for (double lambda : {1e-2, 1.0, 1e4, 1e6}) {
      const PSplineFit fit = Fit(Column(y), Fixed(153, d, lambda));
      // Rounding grows with the condition number, ~4^d lambda; measured worst 1.1e-8.
      EXPECT_LT((Evaluated(fit, n).col(0) - truth).cwiseAbs().maxCoeff(), 1e-6)
          << "d " << d << " lambda " << lambda;
    }
  }
}

TEST(PSplineTest, AGapInAStraightLineIsFilledWithTheLine) {
  const int64_t n = 240;
  FrameMatrix clip(n, 1);
  for (int64_t i = 0; i < n; ++i) clip(i, 0) = (i >= 80 && i < 160) ? NAN : 5.0 - 0.25 * i;
  for (double lambda : {1e-3, 1.0, 1e6}) {
    const PSplineFit fit = Fit(clip, Fixed(0, 2, lambda));
    const FrameMatrix out = Evaluated(fit, n);
    ASSERT_FALSE(out.hasNaN());
    for (int64_t i = 0; i < n; ++i) ASSERT_NEAR(out(i, 0), 5.0 - 0.25 * i, 1e-8) << i;
  }
}

TEST(PSplineTest, ALargeLambdaOrALongGapIsSolvedToRounding) {
  // A noisy channel with a gap inside and long ones at both ends, every penalty order, lambda
  // up to the search's 1e12, against the dense least-squares solve. The normal equations
  // (DensePSpline) are off by up to 0.063 here (d = 4, lambda = 1e12; 2e-3 at d = 3) on a
  // channel of amplitude ~1.3; measured now: 2.2e-9 at worst.
  Eigen::VectorXd y = Noisy(480, 4, 0.1);
  for (int64_t i = 0; i < 480; ++i) {
    if (i < 60 || (i >= 200 && i < 260) || i >= 380) y[i] = NAN;
  }
  for (int d = 1; d <= 4; ++d) {
    for (double lambda : {1e3, 1e6, 1e9, 1e12}) {
      const Eigen::VectorXd reference = DensePSplineLeastSquares(y, 3, 120, d, lambda);
      const PSplineFit fit = Fit(Column(y), Fixed(120, d, lambda));
      const double error = (Evaluated(fit, 480).col(0) - reference).cwiseAbs().maxCoeff();
      EXPECT_LT(error, 2e-8) << "d " << d << " lambda " << lambda;
    }
  }
}

TEST(PSplineTest, ALineWithALongGapAtEitherEndIsContinuedAtAnyLambda) {
  // A line is in the null space of D_d for d >= 2 (Marsden's identity, as above), so it is its
  // own fit at any lambda, through 180 or 600 missing frames at either end of 1200. From the
  // normal equations it was bent by 0.03 (of 600) at d = 2, lambda = 1e12 without gaps, by 20
  // at d = 4 with 180 missing at the end, and refused as singular with 600 missing at d = 4.
  // Measured now: 9.6e-7 at worst (d = 4, lambda = 1e12, 600 missing).
  const int64_t n = 1200;
  for (int d = 2; d <= 4; ++d) {
    for (double lambda : {1e2, 1e6, 1e9, 1e12}) {
      for (int64_t missing : {0, 180, 600}) {
        double trace[2] = {0.0, 0.0};
        for (int at_end = 0; at_end < 2; ++at_end) {
          FrameMatrix clip(n, 1);
          for (int64_t i = 0; i < n; ++i) {
            const bool gap = at_end == 1 ? i >= n - missing : i < missing;
            clip(i, 0) = gap ? NAN : 0.5 * static_cast<double>(i) + 3.0;
          }
          const PSplineFit fit = Fit(clip, Fixed(0, d, lambda));
          const FrameMatrix out = Evaluated(fit, n);
          for (int64_t i = 0; i < n; ++i) {
            ASSERT_NEAR(out(i, 0), 0.5 * static_cast<double>(i) + 3.0, 2e-5)
                << "d " << d << " lambda " << lambda << ", " << missing << " missing at the "
                << (at_end == 1 ? "end" : "start") << ", frame " << i;
          }
          trace[at_end] = fit.effective_dof[0];
        }
        // The extended knots are uniform, so reversing the frames maps the fit with the gap
        // at the start onto the one with it at the end: the same tr H, to rounding.
        EXPECT_NEAR(trace[0], trace[1], 1e-6 * trace[0]) << "d " << d << " lambda " << lambda;
        EXPECT_GE(trace[0], d - 1e-6) << "d " << d << " lambda " << lambda;
      }
    }
  }
}

TEST(PSplineTest, AGapInANoisyChannelIsFilledSmoothly) {
  // Knot spans with no data are held by the penalty alone: the curve stays finite and close
  // to the signal across a 0.1 s gap (12 frames, a fifth of the 1.7 Hz component's period).
  Eigen::VectorXd y = Noisy(600, 4, 0.05);
  Eigen::VectorXd truth = Noisy(600, 4, 0.0);
  for (int64_t i = 300; i < 312; ++i) y[i] = NAN;
  const PSplineFit fit = Fit(Column(y), PSplineParams{});
  const FrameMatrix out = Evaluated(fit, 600);
  ASSERT_FALSE(out.hasNaN());
  // Measured 0.036 in the gap (the noise alone leaves ~0.02 after smoothing).
  EXPECT_LT((out.col(0) - truth).segment(300, 12).cwiseAbs().maxCoeff(), 0.1);
}

TEST(PSplineTest, GcvAndLooChoicesAreNearTheOracleLambda) {
  // As WhittakerTest's: GCV's asymptotic optimality (Li 1986; Craven & Wahba 1979) with the
  // default knots (m = 203 for 600 frames at 120 Hz). Oracle: the best MSE against the truth
  // over lambda = 10^(-2 + 0.05 k), k = 0..280. Measured over the 60 cases: worst 1.12, mean
  // 1.008-1.03 per setting. Bounds: 1.25 on every case, 1.06 on each setting's mean.
  const int64_t n = 600;
  for (int kind : {0, 1}) {
    for (double sigma : {0.05, 0.2, 1.0}) {
      double sum[2] = {0.0, 0.0};
      for (uint64_t seed = 1; seed <= 10; ++seed) {
        const testing::NoisyChannel signal = testing::MakeNoisyChannel(
            kind == 0 ? testing::SumOfSines : testing::Movement, n, kRate, sigma, seed);
        const FrameMatrix& truth = signal.truth;
        const FrameMatrix& y = signal.noisy;
        auto mse = [&](const PSplineFit& fit) {
          return (Evaluated(fit, n) - truth).squaredNorm() / n;
        };
        double oracle = std::numeric_limits<double>::infinity();
        for (int k = 0; k <= 280; ++k) {
          oracle = std::min(oracle, mse(Fit(y, Fixed(0, 2, std::pow(10.0, -2 + 0.05 * k)))));
        }
        for (int c = 0; c < 2; ++c) {
          PSplineParams params;
          params.criterion = c == 0 ? LambdaCriterion::kGcv : LambdaCriterion::kLeaveOneOut;
          const PSplineFit fit = Fit(y, params);
          EXPECT_EQ(fit.control_points, 203);
          const double ratio = mse(fit) / oracle;
          sum[c] += ratio;
          EXPECT_LT(ratio, 1.25) << "kind " << kind << " sigma " << sigma << " seed " << seed
                                 << " criterion " << c << " lambda " << fit.lambda[0];
          EXPECT_GT(fit.lambda[0], kMinLambda);
          EXPECT_LT(fit.lambda[0], kMaxLambda);
        }
      }
      EXPECT_LT(sum[0] / 10, 1.06) << "kind " << kind << " sigma " << sigma;
      EXPECT_LT(sum[1] / 10, 1.06) << "kind " << kind << " sigma " << sigma;
    }
  }
}

TEST(PSplineTest, ChannelsSharingAGapPatternGetTheirOwnLambdas) {
  const int64_t n = 300;
  FrameMatrix clip(n, 4);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t c = 0; c < 4; ++c)
      clip(i, c) = 100.0 * c + std::sin(0.02 * (c + 1) * i) + (0.05 + 0.1 * c) * noise(rng);
  }
  for (int64_t i = 100; i < 110; ++i) clip(i, 1) = clip(i, 3) = NAN;
  for (LambdaCriterion criterion : {LambdaCriterion::kGcv, LambdaCriterion::kLeaveOneOut}) {
    PSplineParams params;
    params.criterion = criterion;
    const PSplineFit all = Fit(clip, params);
    for (int64_t c = 0; c < 4; ++c) {
      const PSplineFit alone = Fit(FrameMatrix(clip.col(c)), params);
      EXPECT_EQ(all.lambda[static_cast<size_t>(c)], alone.lambda[0]) << c;
      EXPECT_NEAR(all.score[static_cast<size_t>(c)], alone.score[0], 1e-12 * alone.score[0]) << c;
      EXPECT_LT((all.curve.coefficients().col(c) - alone.curve.coefficients().col(0))
                    .cwiseAbs()
                    .maxCoeff(),
                1e-9)
          << c;
    }
  }
}

TEST(PSplineTest, AConstantChannelTakesTheLargestLambda) {
  const FrameMatrix clip = FrameMatrix::Constant(100, 1, -42.0);
  const PSplineFit fit = Fit(clip, PSplineParams{});
  EXPECT_EQ(fit.lambda[0], kMaxLambda);
  EXPECT_EQ(fit.score[0], 0.0);
  EXPECT_LT((Evaluated(fit, 100).array() + 42.0).abs().maxCoeff(), 1e-9);
}

TEST(PSplineTest, DefaultControlPointsFollowTheKnotRate) {
  // ceil((frames - 1) / rate x 40) spans + degree, within [degree + 1, frames].
  EXPECT_EQ(DefaultPSplineControlPoints(3, 600, 120.0), 200 + 3);  // ceil(4.992 x 40) = 200.
  EXPECT_EQ(DefaultPSplineControlPoints(3, 121, 120.0), 40 + 3);   // Exactly 1 s.
  EXPECT_EQ(DefaultPSplineControlPoints(3, 300, 30.0), 300);       // 402 capped at the frames.
  EXPECT_EQ(DefaultPSplineControlPoints(3, 4, 120.0), 4);          // 1 span + 3.
  EXPECT_EQ(DefaultPSplineControlPoints(2, 1, 120.0), 3);          // At least degree + 1.
}

TEST(PSplineTest, ValidationNamesTheFieldAndTheReason) {
  PSplineParams params;
  params.degree = 8;
  EXPECT_EQ(ValidatePSplineParams(params).message(), "pspline.degree = 8: must be between 1 and 7");
  params.degree = 3;
  params.control_points = 3;
  EXPECT_EQ(ValidatePSplineParams(params).message(),
            "pspline.control_points = 3 is below degree + 1 = 4 (0 chooses the default)");
  params.control_points = 0;
  params.penalty_order = 5;
  EXPECT_EQ(ValidatePSplineParams(params).message(),
            "pspline.penalty_order = 5: must be between 1 and 4");
  params.penalty_order = 2;
  params.lambda = -1.0;
  EXPECT_EQ(ValidatePSplineParams(params).message(),
            "pspline.lambda = -1: must be > 0 and <= 1e12");
  params.lambda = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ValidatePSplineParams(params).code(), absl::StatusCode::kInvalidArgument);
  params.lambda.reset();
  params.criterion = static_cast<LambdaCriterion>(-1);
  EXPECT_EQ(ValidatePSplineParams(params).message(),
            "pspline.criterion = -1: not one of gcv, leave_one_out");

  FrameMatrix clip = FrameMatrix::Constant(10, 2, 1.0);
  absl::StatusOr<PSplineFit> out = FitPSpline(ClipView::Of(clip, kRate), Fixed(11, 2, 1.0));
  EXPECT_EQ(out.status().message(), "pspline.control_points = 11 exceeds the clip's 10 frames");
  out = FitPSpline(ClipView::Of(FrameMatrix::Constant(3, 1, 1.0), kRate), PSplineParams{});
  EXPECT_EQ(out.status().message(),
            "clip.frames = 3: a degree-3 P-spline needs at least degree + 1 = 4 frames");
  for (int64_t i = 0; i < 8; ++i) clip(i, 1) = NAN;
  out = FitPSpline(ClipView::Of(clip, kRate), PSplineParams{});
  EXPECT_EQ(out.status().message(),
            "clip channel 1 has 2 valid samples: pspline.penalty_order = 2 needs at least 3");
}

}  // namespace
}  // namespace smoothd
