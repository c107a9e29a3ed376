#include "core/penalized/whittaker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "Eigen/Dense"
#include "gtest/gtest.h"
#include "tests/support/dense_penalized.h"
#include "tests/support/noisy_signal.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;

WhittakerFit Smooth(const FrameMatrix& clip, const WhittakerParams& params) {
  absl::StatusOr<WhittakerFit> out = FitWhittaker(ClipView::Of(clip, kRate), params);
  EXPECT_TRUE(out.ok()) << out.status();
  return *std::move(out);
}

WhittakerParams Fixed(int order, double lambda, LambdaCriterion criterion = LambdaCriterion::kGcv) {
  WhittakerParams params;
  params.order = order;
  params.lambda = lambda;
  params.criterion = criterion;
  return params;
}

// The dense reference: D_d as numpy.diff(eye(n), d, axis=0), A = W + lambda D^T D, solved and
// inverted by Eigen's dense LDLT (an algorithm independent of the band code).
struct Dense {
  Eigen::VectorXd z;
  Eigen::VectorXd leverage;  // diag(A^-1 W).
  double trace = 0.0;
};
Dense DenseWhittaker(const Eigen::VectorXd& y, int d, double lambda) {
  const int64_t n = y.size();
  const Eigen::MatrixXd D = testing::DifferenceMatrix(n, d);
  Eigen::VectorXd w(n), wy(n);
  for (int64_t i = 0; i < n; ++i) {
    w[i] = std::isnan(y[i]) ? 0.0 : 1.0;
    wy[i] = std::isnan(y[i]) ? 0.0 : y[i];
  }
  const Eigen::MatrixXd a = Eigen::MatrixXd(w.asDiagonal()) + lambda * D.transpose() * D;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  const Eigen::MatrixXd hat = ldlt.solve(Eigen::MatrixXd(w.asDiagonal()));
  return Dense{ldlt.solve(wy), hat.diagonal(), hat.trace()};
}

// A test channel: a mix of sines of the frame index, plus noise sigma.
Eigen::VectorXd Noisy(int64_t n, uint64_t seed, double sigma) {
  auto truth = [](double i) { return std::sin(0.21 * i) + 0.3 * std::cos(0.05 * i); };
  return testing::MakeNoisyChannel(truth, n, 1.0, sigma, seed).noisy.col(0);
}

FrameMatrix Column(const Eigen::VectorXd& y) {
  FrameMatrix m(y.size(), 1);
  m.col(0) = y;
  return m;
}

TEST(WhittakerTest, MatchesADenseSolveOfTheNormalEquations) {
  // (W + lambda D^T D) z = W y (Eilers 2003), every order, small and large lambda, with gaps
  // inside and at both ends; the band solve must agree with the dense one to rounding.
  Eigen::VectorXd y = Noisy(80, 1, 0.2);
  for (int64_t i : {0, 1, 30, 31, 32, 33, 34, 60, 79}) y[i] = NAN;
  for (int d = 1; d <= kMaxDifferenceOrder; ++d) {
    for (double lambda : {0.01, 3.0, 1e3, 1e6}) {
      const Dense dense = DenseWhittaker(y, d, lambda);
      const WhittakerFit out = Smooth(Column(y), Fixed(d, lambda));
      const double scale = 1e-10 * std::max(1.0, std::pow(lambda, 0.5));
      EXPECT_LT((out.output.col(0) - dense.z).cwiseAbs().maxCoeff(), scale)
          << "d " << d << " lambda " << lambda;
      // tr H from the selected inverse (BandLdlt::InverseBand) vs the dense inverse's trace.
      // Both inverses carry rounding ~ eps x condition number (~4^d lambda): measured 2.6e-9
      // relative at d = 4, lambda = 1e6.
      const double condition = 1.0 + std::pow(4.0, d) * lambda;
      EXPECT_NEAR(out.effective_dof[0], dense.trace, (1e-13 + 1e-16 * condition) * dense.trace)
          << "d " << d << " lambda " << lambda;
      EXPECT_EQ(out.lambda[0], lambda);
    }
  }
}

TEST(WhittakerTest, GcvScoreIsNTimesRssOverResidualDofSquared) {
  // Craven & Wahba's GCV over the n valid samples, from the dense reference.
  Eigen::VectorXd y = Noisy(90, 2, 0.3);
  for (int64_t i = 40; i < 50; ++i) y[i] = NAN;
  const double n = 80;
  for (int d : {1, 2, 3}) {
    const Dense dense = DenseWhittaker(y, d, 25.0);
    double rss = 0.0;
    for (int64_t i = 0; i < y.size(); ++i) {
      if (!std::isnan(y[i])) rss += (y[i] - dense.z[i]) * (y[i] - dense.z[i]);
    }
    const double expected = n * rss / ((n - dense.trace) * (n - dense.trace));
    const WhittakerFit out = Smooth(Column(y), Fixed(d, 25.0));
    EXPECT_NEAR(out.score[0], expected, 1e-10 * expected) << d;
  }
}

TEST(WhittakerTest, LooScoreEqualsBruteForceLeaveOneOutRefits) {
  // The identity (y_i - yhat_i) / (1 - h_ii) = y_i - yhat_{-i}(i): refit with sample i missing
  // (the smoother fills it) and compare the prediction there.
  Eigen::VectorXd y = Noisy(50, 3, 0.25);
  y[20] = y[21] = NAN;
  for (int d : {1, 2, 3}) {
    const double lambda = 7.0;
    double sum = 0.0;
    int valid = 0;
    for (int64_t i = 0; i < y.size(); ++i) {
      if (std::isnan(y[i])) continue;
      Eigen::VectorXd without = y;
      without[i] = NAN;
      const WhittakerFit refit = Smooth(Column(without), Fixed(d, lambda));
      sum += std::pow(y[i] - refit.output(i, 0), 2);
      ++valid;
    }
    const WhittakerFit out = Smooth(Column(y), Fixed(d, lambda, LambdaCriterion::kLeaveOneOut));
    EXPECT_NEAR(out.score[0], sum / valid, 1e-9 * sum / valid) << d;
  }
}

TEST(WhittakerTest, LambdaToZeroReproducesTheData) {
  // W + lambda D^T D -> I: z = y to O(lambda |D^T D|) = O(4^d lambda).
  const Eigen::VectorXd y = Noisy(300, 4, 1.0);
  for (int d = 1; d <= kMaxDifferenceOrder; ++d) {
    const WhittakerFit out = Smooth(Column(y), Fixed(d, 1e-10));
    EXPECT_LT((out.output.col(0) - y).cwiseAbs().maxCoeff(), 1e-7) << d;
    EXPECT_NEAR(out.effective_dof[0], 300.0, 1e-5) << d;
  }
}

TEST(WhittakerTest, PolynomialsBelowTheOrderAreUnchangedByAnyLambda) {
  // D_d annihilates every polynomial of degree < d (the penalty's null space), so such a
  // channel is its own minimizer at any lambda: kept where sampled, continued through the gaps.
  const int64_t n = 200;
  for (int d = 1; d <= kMaxDifferenceOrder; ++d) {
    Eigen::VectorXd truth(n), y(n);
    for (int64_t i = 0; i < n; ++i) {
      const double x = (i - 80.0) / 100.0;
      truth[i] =
          3.0 + (d > 1 ? 2.0 * x : 0.0) + (d > 2 ? -1.5 * x * x : 0.0) + (d > 3 ? x * x * x : 0.0);
      y[i] = (i < 5 || (i >= 90 && i < 120) || i >= 190) ? NAN : truth[i];
    }
    for (double lambda : {1e-2, 1.0, 1e4, 1e6}) {
      const WhittakerFit out = Smooth(Column(y), Fixed(d, lambda));
      // Rounding grows with the condition number (~4^d lambda; ~1 / lambda in the gaps):
      // measured worst 2e-7 (d = 4, lambda = 1e6: lambda D^T D y is 0 only to 70 lambda eps |y|).
      // A bent end or gap would be off by O(1e-2) of the signal.
      EXPECT_LT((out.output.col(0) - truth).cwiseAbs().maxCoeff(), 1e-6)
          << "d " << d << " lambda " << lambda;
      // The fit is exact, and tr H is between d (the null space) and n.
      EXPECT_GE(out.effective_dof[0], d - 1e-6);
    }
  }
}

TEST(WhittakerTest, AGapIsFilledByThePenaltysPolynomial) {
  // Inside a gap only the penalty acts: its Euler-Lagrange equation is Delta^(2d) z = 0, so z is
  // a polynomial of degree 2d - 1 there (a cubic for d = 2), joined smoothly to the data.
  Eigen::VectorXd y = Noisy(400, 5, 0.1);
  for (int64_t i = 150; i < 210; ++i) y[i] = NAN;
  for (int d : {1, 2, 3}) {
    const WhittakerFit out = Smooth(Column(y), Fixed(d, 500.0));
    ASSERT_FALSE(out.output.hasNaN());
    const std::vector<double> c = [&] {
      std::vector<double> row = {1.0};  // The coefficients of Delta^(2d).
      for (int k = 0; k < 2 * d; ++k) {
        std::vector<double> next(row.size() + 1, 0.0);
        for (size_t i = 0; i < row.size(); ++i) {
          next[i] -= row[i];
          next[i + 1] += row[i];
        }
        row = next;
      }
      return row;
    }();
    // Delta^(2d) z at rows whose stencil is centred in the gap (rows 150 .. 209 - 2d of D^T D).
    for (int64_t i = 150 - d; i + 2 * d < 210 + d; ++i) {
      double delta = 0.0;
      for (size_t k = 0; k < c.size(); ++k)
        delta += c[k] * out.output(i + static_cast<int64_t>(k), 0);
      ASSERT_NEAR(delta, 0.0, 1e-10) << "d " << d << " row " << i;
    }
  }
}

TEST(WhittakerTest, AGapInAStraightLineIsFilledWithTheLine) {
  const int64_t n = 120;
  FrameMatrix clip(n, 1);
  for (int64_t i = 0; i < n; ++i) clip(i, 0) = (i >= 40 && i < 80) ? NAN : 5.0 - 0.25 * i;
  for (double lambda : {1.0, 1e6}) {
    const WhittakerFit out = Smooth(clip, Fixed(2, lambda));
    for (int64_t i = 0; i < n; ++i) ASSERT_NEAR(out.output(i, 0), 5.0 - 0.25 * i, 1e-9) << i;
  }
}

TEST(WhittakerTest, GcvAndLooChoicesAreNearTheOracleLambda) {
  // GCV is asymptotically optimal: MSE(lambda_GCV) / min_lambda MSE(lambda) -> 1 (Li 1986, Ann.
  // Stat. 14: 1101-1112; Craven & Wahba 1979), and LOO likewise. The oracle is the best MSE
  // against the noise-free truth over lambda = 10^(-2 + 0.05 k), k = 0..280. Measured over
  // these 60 cases (2 signals x 3 noise levels x 10 seeds), both criteria: worst 1.12, mean
  // 1.008-1.03 per setting. Bounds: 1.25 on every case, 1.06 on each setting's mean.
  // The signals: smooth, mocap-like channels (5 s at 120 Hz).
  const int64_t n = 600;
  for (int kind : {0, 1}) {
    for (double sigma : {0.05, 0.2, 1.0}) {
      double sum[2] = {0.0, 0.0};
      for (uint64_t seed = 1; seed <= 10; ++seed) {
        const testing::NoisyChannel signal = testing::MakeNoisyChannel(
            kind == 0 ? testing::SumOfSines : testing::Movement, n, kRate, sigma, seed);
        const FrameMatrix& truth = signal.truth;
        const FrameMatrix& y = signal.noisy;
        auto mse = [&](const FrameMatrix& z) { return (z - truth).squaredNorm() / n; };
        double oracle = std::numeric_limits<double>::infinity();
        for (int k = 0; k <= 280; ++k) {
          oracle = std::min(oracle, mse(Smooth(y, Fixed(2, std::pow(10.0, -2 + 0.05 * k))).output));
        }
        for (int c = 0; c < 2; ++c) {
          WhittakerParams params;
          params.criterion = c == 0 ? LambdaCriterion::kGcv : LambdaCriterion::kLeaveOneOut;
          const WhittakerFit out = Smooth(y, params);
          const double ratio = mse(out.output) / oracle;
          sum[c] += ratio;
          EXPECT_LT(ratio, 1.25) << "kind " << kind << " sigma " << sigma << " seed " << seed
                                 << " criterion " << c << " lambda " << out.lambda[0];
          // The chosen lambda is inside the search range, and the score is the criterion there.
          EXPECT_GT(out.lambda[0], kMinLambda);
          EXPECT_LT(out.lambda[0], kMaxLambda);
          EXPECT_EQ(Smooth(y, Fixed(2, out.lambda[0], params.criterion)).score[0], out.score[0]);
        }
      }
      EXPECT_LT(sum[0] / 10, 1.06) << "kind " << kind << " sigma " << sigma;
      EXPECT_LT(sum[1] / 10, 1.06) << "kind " << kind << " sigma " << sigma;
    }
  }
}

TEST(WhittakerTest, AConstantChannelTakesTheLargestLambda) {
  // Every lambda fits it exactly (score 0): ties go to the smoothest fit.
  const FrameMatrix clip = FrameMatrix::Constant(100, 1, 1234.5);
  const WhittakerFit out = Smooth(clip, WhittakerParams{});
  EXPECT_EQ(out.lambda[0], kMaxLambda);
  EXPECT_EQ(out.score[0], 0.0);
  EXPECT_LT((out.output.array() - 1234.5).abs().maxCoeff(), 1e-9);
}

TEST(WhittakerTest, NoiseAroundALineIsSmoothedToNearlyTheLine) {
  // The truth is in the penalty's null space, so the best lambda is infinite; GCV should pick
  // a large one: tr H close to d = 2. Measured: tr H <= 2.72 over these seeds (two at the
  // upper bound, 1e12).
  const int64_t n = 600;
  auto line = [](double i) { return 10.0 + 0.01 * i; };
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const FrameMatrix y = testing::MakeNoisyChannel(line, n, 1.0, 1.0, seed).noisy;
    const WhittakerFit out = Smooth(y, WhittakerParams{});
    EXPECT_LT(out.effective_dof[0], 3.0) << seed << " lambda " << out.lambda[0];
  }
}

TEST(WhittakerTest, ChannelsSharingAGapPatternGetTheirOwnLambdas) {
  // Four channels: two complete, two with one gap; each as fitted alone.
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
    WhittakerParams params;
    params.criterion = criterion;
    const WhittakerFit all = Smooth(clip, params);
    for (int64_t c = 0; c < 4; ++c) {
      const WhittakerFit alone = Smooth(FrameMatrix(clip.col(c)), params);
      EXPECT_EQ(all.lambda[static_cast<size_t>(c)], alone.lambda[0]) << c;
      EXPECT_NEAR(all.score[static_cast<size_t>(c)], alone.score[0], 1e-12 * alone.score[0]) << c;
      EXPECT_LT((all.output.col(c) - alone.output.col(0)).cwiseAbs().maxCoeff(), 1e-9) << c;
    }
    EXPECT_FALSE(all.output.hasNaN());
  }
}

TEST(WhittakerTest, ValidationNamesTheFieldAndTheReason) {
  WhittakerParams params;
  params.order = 0;
  EXPECT_EQ(ValidateWhittakerParams(params).message(),
            "whittaker.order = 0: must be between 1 and 4");
  params.order = 5;
  EXPECT_EQ(ValidateWhittakerParams(params).message(),
            "whittaker.order = 5: must be between 1 and 4");
  params.order = 2;
  for (double bad : {-1.0, 0.0, 1e13, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    params.lambda = bad;
    const absl::Status s = ValidateWhittakerParams(params);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find("whittaker.lambda = "), absl::string_view::npos) << s;
  }
  params.lambda = -1.0;
  EXPECT_EQ(ValidateWhittakerParams(params).message(),
            "whittaker.lambda = -1: must be > 0 and <= 1e12");
  params.lambda.reset();
  params.criterion = static_cast<LambdaCriterion>(3);
  EXPECT_EQ(ValidateWhittakerParams(params).message(),
            "whittaker.criterion = 3: not one of gcv, leave_one_out");

  // d + 1 valid samples are needed: with d or fewer the smoother interpolates at any lambda.
  FrameMatrix clip = FrameMatrix::Constant(10, 2, 1.0);
  for (int64_t i = 0; i < 8; ++i) clip(i, 1) = NAN;
  absl::StatusOr<WhittakerFit> out = FitWhittaker(ClipView::Of(clip, kRate), WhittakerParams{});
  EXPECT_EQ(out.status().message(),
            "clip channel 1 has 2 valid samples: whittaker.order = 2 needs at least 3");
  // The clip's own checks come first.
  clip(0, 0) = std::numeric_limits<double>::infinity();
  out = FitWhittaker(ClipView::Of(clip, kRate), WhittakerParams{});
  EXPECT_EQ(out.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(out.status().message().find("+Inf"), absl::string_view::npos);
}

TEST(WhittakerTest, ALambdaTooSmallForAGapIsAnError) {
  // In a gap only lambda D^T D holds the fill: at lambda = 1e-300 its pivots are rounding.
  FrameMatrix clip(50, 1);
  for (int64_t i = 0; i < 50; ++i) clip(i, 0) = (i >= 20 && i < 30) ? NAN : std::sin(0.1 * i);
  const absl::StatusOr<WhittakerFit> out =
      FitWhittaker(ClipView::Of(clip, kRate), Fixed(2, 1e-300));
  EXPECT_EQ(out.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(out.status().message(),
            "whittaker.lambda = 1e-300: the system of channel 0 is numerically singular (lambda "
            "too small for its gaps)");
}

// The least-squares reference (tests/support/dense_penalized.h): not the normal equations,
// whose squared condition number DenseWhittaker inherits.
Eigen::VectorXd DenseLeastSquares(const Eigen::VectorXd& y, int d, double lambda) {
  const int64_t n = y.size();
  return testing::DensePenalizedLeastSquares(Eigen::MatrixXd::Identity(n, n), y,
                                             testing::DifferenceMatrix(n, d), lambda);
}

TEST(WhittakerTest, ALargeLambdaOrALongGapIsSolvedToRounding) {
  // A noisy sine with a gap inside and long ones at both ends, every order, lambda up to the
  // search's 1e12, against a dense least-squares solve. The normal equations (Eigen's dense
  // LDLT, as in DenseWhittaker) lose whole digits here: measured up to 1.7 (d = 4) and 1.3e-3
  // (d = 3, lambda = 1e12) on this signal of amplitude ~1.
  Eigen::VectorXd y = Noisy(300, 9, 0.1);
  for (int64_t i = 0; i < 300; ++i) {
    if (i < 40 || (i >= 120 && i < 170) || i >= 230) y[i] = NAN;
  }
  for (int d = 1; d <= kMaxDifferenceOrder; ++d) {
    for (double lambda : {1e3, 1e6, 1e9, 1e12}) {
      const Eigen::VectorXd reference = DenseLeastSquares(y, d, lambda);
      const WhittakerFit out = Smooth(Column(y), Fixed(d, lambda));
      const Eigen::VectorXd error = (out.output.col(0) - reference).cwiseAbs();
      // Measured worst 8.7e-9 between the first and the last sample (d = 4, lambda = 1e12),
      // 9.5e-8 beyond them, where a cubic over 70 frames carries that rounding ~10-fold.
      EXPECT_LT(error.segment(40, 190).maxCoeff(), 3e-8) << "d " << d << " lambda " << lambda;
      EXPECT_LT(error.maxCoeff(), 1e-6) << "d " << d << " lambda " << lambda;
    }
  }
}

TEST(WhittakerTest, ALineWithALongGapAtEitherEndIsContinuedAtAnyLambda) {
  // fuzz_core_filters/whittaker_end_gap_dof: 25 samples of the line 0.5 f, then 180 missing.
  // A line is in the null space of D_d for d >= 2, so it is its own minimizer at any lambda.
  // Solved from the normal equations, it was filled off by 7.2 at d = 3, lambda = 3.4e8 (and
  // by 10.7 at d = 2, lambda = 1e12: scipy's cho_solve on the same system), with tr H = 2.966
  // < d on a constant, and d = 4 refused as singular. Measured now: 2.6e-8 at worst.
  const int64_t n = 205;
  for (int d = 2; d <= kMaxDifferenceOrder; ++d) {
    for (double lambda : {1e4, 3.4e8, 1e12}) {
      double trace[2] = {0.0, 0.0};
      for (int at_end = 0; at_end < 2; ++at_end) {
        FrameMatrix clip(n, 1);
        for (int64_t i = 0; i < n; ++i) {
          const bool missing = at_end == 1 ? i >= 25 : i < n - 25;
          clip(i, 0) = missing ? NAN : 0.5 * static_cast<double>(i);
        }
        const WhittakerFit out = Smooth(clip, Fixed(d, lambda));
        for (int64_t i = 0; i < n; ++i) {
          ASSERT_NEAR(out.output(i, 0), 0.5 * static_cast<double>(i), 1e-7)
              << "d " << d << " lambda " << lambda << (at_end == 1 ? " end" : " start") << " frame "
              << i;
        }
        trace[at_end] = out.effective_dof[0];
      }
      // Both are the fit of 25 samples without gaps (the frames beyond the samples add
      // nothing to the minimum), so tr H is the same to rounding; between d and 25.
      EXPECT_NEAR(trace[0], trace[1], 1e-9) << "d " << d << " lambda " << lambda;
      EXPECT_GE(trace[1], d - 1e-9) << "d " << d << " lambda " << lambda;
      EXPECT_LE(trace[1], 25.0) << "d " << d << " lambda " << lambda;
    }
  }
}

}  // namespace
}  // namespace smoothd
