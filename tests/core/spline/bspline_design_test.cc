// The shared building blocks of the per-channel fits: gaps, the difference penalty, the
// selected inverse of a band matrix and the weighted, penalized B-spline normal equations.
#include "core/spline/bspline_design.h"

#include <cmath>
#include <random>
#include <vector>

#include "Eigen/Dense"
#include "core/linalg/band_ldlt.h"
#include "core/linalg/difference_penalty.h"
#include "core/signal/gaps.h"
#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

TEST(Gaps, FoundAsRunsInFrameOrder) {
  const std::vector<double> y = {1, NAN, NAN, 4, NAN, 6};
  EXPECT_EQ(FindGaps(ClipView{y, 6, 1, 120.0}, 0), (std::vector<Gap>{{1, 2}, {4, 1}}));
}

TEST(Gaps, LinearFillJoinsTheNeighboursAndHoldsTheEnds) {
  // Expected values: the straight line through (0, 1) and (3, 4), and the end samples held.
  std::vector<double> y = {NAN, 1, NAN, NAN, 4, NAN};
  FillGapsLinear(y.data(), 6, 1);
  EXPECT_EQ(y, (std::vector<double>{1, 1, 2, 3, 4, 4}));
}

TEST(DifferencePenalty, RowsAreSignedBinomials) {
  EXPECT_EQ(DifferenceCoefficients(0), (std::vector<double>{1}));
  EXPECT_EQ(DifferenceCoefficients(2), (std::vector<double>{1, -2, 1}));
  EXPECT_EQ(DifferenceCoefficients(3), (std::vector<double>{-1, 3, -3, 1}));
}

TEST(DifferencePenalty, BandEqualsDenseDTransposeD) {
  const int64_t n = 9;
  const int w = 3;
  std::vector<double> band(static_cast<size_t>(n * (w + 1)), 0.0);
  AddDifferencePenalty(band, n, w, 3, 2.5);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n - 3, n);
  for (int64_t r = 0; r < n - 3; ++r) {
    d(r, r) = -1, d(r, r + 1) = 3, d(r, r + 2) = -3, d(r, r + 3) = 1;
  }
  const Eigen::MatrixXd dense = 2.5 * d.transpose() * d;  // The definition.
  for (int64_t j = 0; j < n; ++j) {
    for (int k = 0; k <= w && j + k < n; ++k) {
      EXPECT_DOUBLE_EQ(band[static_cast<size_t>(j * (w + 1) + k)], dense(j + k, j));
    }
  }
}

TEST(BandLdlt, InverseBandEqualsTheDenseInverseWithinTheBand) {
  const int64_t n = 40;
  const int w = 3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = std::max<int64_t>(0, i - w); j < i; ++j) a(i, j) = a(j, i) = u(rng);
    a(i, i) = 8.0 + u(rng);  // Diagonally dominant: positive definite.
  }
  std::vector<double> band(static_cast<size_t>(n * (w + 1)), 0.0);
  for (int64_t j = 0; j < n; ++j) {
    for (int d = 0; d <= w && j + d < n; ++d)
      band[static_cast<size_t>(j * (w + 1) + d)] = a(j + d, j);
  }
  const std::vector<double> z = BandLdlt::Factor(band, n, w, 1e-12)->InverseBand();
  const Eigen::MatrixXd inverse = a.inverse();  // Eigen's dense LU: the reference.
  for (int64_t j = 0; j < n; ++j) {
    for (int d = 0; d <= w && j + d < n; ++d) {
      EXPECT_NEAR(z[static_cast<size_t>(j * (w + 1) + d)], inverse(j + d, j), 1e-14);
    }
  }
}

TEST(SolvePenalized, UnpenalizedUnitWeightsEqualFitBSplineAndHaveMDegreesOfFreedom) {
  const int64_t frames = 300;
  const double rate = 120.0;
  std::vector<double> y(frames);
  for (int64_t f = 0; f < frames; ++f) y[f] = std::sin(0.05 * f) + 0.01 * std::cos(1.7 * f);
  BSplineParams params;
  params.control_points = 30;
  const BSplineFit plain = *FitBSpline(ClipView{y, frames, 1, rate}, params);
  const BSplineDesign design(KnotVector::ClampedUniform(3, 30, 0.0, FrameTime(frames - 1, rate)),
                             frames, rate);
  const std::vector<double> weights(frames, 1.0);
  const std::optional<PenalizedSolution> s = SolvePenalized(design, weights, y, 2, 0.0, true);
  ASSERT_TRUE(s.has_value());
  for (int64_t i = 0; i < 30; ++i) {
    EXPECT_NEAR(s->coefficients[i], plain.curve.coefficients()(i, 0), 1e-12);
  }
  // trace(G^-1 G) = m: the identity.
  EXPECT_NEAR(s->effective_dof, 30.0, 1e-9);
}

TEST(SolvePenalized, EffectiveDofEqualsTheDenseHatTrace) {
  const int64_t frames = 120;
  const double rate = 120.0;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> y(frames), weights(frames, 1.0);
  for (int64_t f = 0; f < frames; ++f) y[f] = noise(rng);
  for (int64_t f = 40; f < 50; ++f) weights[f] = 0.0, y[f] = NAN;
  weights[7] = 0.3;
  const BSplineDesign design(KnotVector::ClampedUniform(3, 25, 0.0, FrameTime(frames - 1, rate)),
                             frames, rate);
  const double lambda = 0.7;
  const std::optional<PenalizedSolution> s = SolvePenalized(design, weights, y, 2, lambda, true);
  ASSERT_TRUE(s.has_value());
  // The definition, densely: B (B^T W B + lambda D^T D)^-1 B^T W.
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(frames, 25);
  for (int64_t f = 0; f < frames; ++f) {
    for (int a = 0; a <= 3; ++a) b(f, design.first(f) + a) = design.row(f)[a];
  }
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(23, 25);
  for (int r = 0; r < 23; ++r) d(r, r) = 1, d(r, r + 1) = -2, d(r, r + 2) = 1;
  const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(weights.data(), frames);
  const Eigen::MatrixXd g = b.transpose() * w.asDiagonal() * b;
  const Eigen::MatrixXd a = g + lambda * d.transpose() * d;
  EXPECT_NEAR(s->effective_dof, (a.inverse() * g).trace(), 1e-10);
  Eigen::VectorXd yw = Eigen::VectorXd::Zero(frames);
  for (int64_t f = 0; f < frames; ++f) yw[f] = weights[f] > 0 ? weights[f] * y[f] : 0.0;
  const Eigen::VectorXd c = a.ldlt().solve(b.transpose() * yw);
  for (int i = 0; i < 25; ++i) EXPECT_NEAR(s->coefficients[i], c[i], 1e-9);
}

}  // namespace
}  // namespace smoothd
