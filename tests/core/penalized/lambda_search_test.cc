#include "core/penalized/lambda_search.h"

#include <cmath>
#include <limits>
#include <vector>

#include "gtest/gtest.h"

namespace smoothd {
namespace {

constexpr double kLo = -4.0, kHi = 12.0;

// A smooth, non-parabolic bowl in x = log10 lambda with its minimum at x0: log-cosh.
double Bowl(double lambda, double x0) {
  const double x = std::log10(lambda) - x0;
  return std::log(std::cosh(x)) + 1.0;
}

TEST(LambdaSearchTest, FindsTheMinimumOfASmoothScoreWithinTheTolerance) {
  // Minima on, between and near grid points; Brent stops when the bracket is within
  // kLambdaTolerance of its point (Brent 1973, ch. 5), so the error is below that.
  for (double x0 : {3.3, 0.05, -3.9, 7.5, 11.97, 2.0}) {
    int calls = 0;
    const LambdaChoice choice = MinimizeOverLogLambda(
        [&](double lambda) {
          ++calls;
          return Bowl(lambda, x0);
        },
        kLo, kHi);
    EXPECT_NEAR(std::log10(choice.lambda), x0, kLambdaTolerance) << x0;
    EXPECT_EQ(choice.score, Bowl(choice.lambda, x0));
    // 17 grid points (every decade over 16 decades) plus Brent's few steps.
    EXPECT_LE(calls, 17 + 12) << x0;
  }
}

TEST(LambdaSearchTest, AMinimumAtABoundReturnsTheBound) {
  const LambdaChoice down =
      MinimizeOverLogLambda([](double l) { return 1.0 / (1.0 + l); }, kLo, kHi);
  EXPECT_EQ(down.lambda, std::pow(10.0, kHi));
  const LambdaChoice up = MinimizeOverLogLambda([](double l) { return l; }, kLo, kHi);
  EXPECT_EQ(up.lambda, std::pow(10.0, kLo));
  EXPECT_EQ(up.score, std::pow(10.0, kLo));
}

TEST(LambdaSearchTest, AFlatScoreChoosesTheLargestLambda) {
  // An exact fit at every lambda (a polynomial in the penalty's null space) scores 0
  // everywhere: the smoothest fit is the sensible choice.
  const LambdaChoice flat = MinimizeOverLogLambda([](double) { return 0.0; }, kLo, kHi);
  EXPECT_EQ(flat.lambda, std::pow(10.0, kHi));
  EXPECT_EQ(flat.score, 0.0);
  // Flat from lambda = 1e5 on, higher below: still the largest.
  const LambdaChoice plateau =
      MinimizeOverLogLambda([](double l) { return std::max(0.0, 5.0 - std::log10(l)); }, kLo, kHi);
  EXPECT_EQ(plateau.lambda, std::pow(10.0, kHi));
}

TEST(LambdaSearchTest, NanAndInfinityNeverWin) {
  const LambdaChoice choice = MinimizeOverLogLambda(
      [](double l) {
        if (l < 1.0) return std::numeric_limits<double>::quiet_NaN();
        if (l > 1e8) return std::numeric_limits<double>::infinity();
        return Bowl(l, -1.0);  // Decreasing towards lambda = 1 within the finite part.
      },
      kLo, kHi);
  EXPECT_NEAR(std::log10(choice.lambda), 0.0, kLambdaTolerance);
  EXPECT_TRUE(std::isfinite(choice.score));
}

TEST(LambdaSearchTest, TheGridFindsTheDeeperOfTwoBasins) {
  // Two bowls 6 decades apart, the one at 8 deeper by 0.5: a local search started at the
  // other would stay there.
  auto score = [](double l) { return std::min(Bowl(l, 1.0), Bowl(l, 8.0) - 0.5); };
  const LambdaChoice choice = MinimizeOverLogLambda(score, kLo, kHi);
  EXPECT_NEAR(std::log10(choice.lambda), 8.0, kLambdaTolerance);
}

TEST(LambdaSearchTest, ASharedSearchEqualsSeparateSearches) {
  // The shared grid (one call for every problem) must not change any problem's answer.
  const std::vector<double> minima = {2.5, -1.2, 9.9};
  int grid_calls = 0;
  const std::vector<LambdaChoice> shared = MinimizeOverLogLambdaShared(
      3,
      [&](double lambda, absl::Span<const int64_t> members, absl::Span<double> out) {
        if (members.size() == 3) ++grid_calls;
        for (size_t i = 0; i < members.size(); ++i) {
          out[i] = Bowl(lambda, minima[static_cast<size_t>(members[i])]);
        }
      },
      kLo, kHi);
  EXPECT_EQ(grid_calls, 17);
  for (size_t i = 0; i < minima.size(); ++i) {
    const LambdaChoice alone =
        MinimizeOverLogLambda([&](double l) { return Bowl(l, minima[i]); }, kLo, kHi);
    EXPECT_EQ(shared[i].lambda, alone.lambda) << i;
    EXPECT_EQ(shared[i].score, alone.score) << i;
  }
}

TEST(LambdaSearchTest, ADegenerateRangeReturnsItsOnlyPoint) {
  const LambdaChoice choice = MinimizeOverLogLambda([](double l) { return l; }, 3.0, 3.0);
  EXPECT_EQ(choice.lambda, 1e3);
}

TEST(LambdaSearchTest, CriteriaFollowTheirFormulas) {
  // GCV = n RSS / (n - tr H)^2 (Craven & Wahba 1979): 10 * 2 / 6^2.
  EXPECT_DOUBLE_EQ(GcvScore(2.0, 10.0, 4.0), 20.0 / 36.0);
  // No residual degrees of freedom: undefined, scored +Inf.
  EXPECT_EQ(GcvScore(0.0, 10.0, 10.0), std::numeric_limits<double>::infinity());
  // ((y - yhat) / (1 - h))^2 = (0.5 / 0.25)^2.
  EXPECT_DOUBLE_EQ(LooTerm(0.5, 0.75), 4.0);
  EXPECT_EQ(LooTerm(0.0, 1.0), std::numeric_limits<double>::infinity());
}

TEST(LambdaSearchTest, AnUnknownCriterionIsRefused) {
  EXPECT_TRUE(ValidateCriterion(LambdaCriterion::kGcv, "x.criterion").ok());
  const absl::Status s = ValidateCriterion(static_cast<LambdaCriterion>(7), "whittaker.criterion");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "whittaker.criterion = 7: must be gcv (0) or loo (1)");
  EXPECT_EQ(CriterionName(LambdaCriterion::kLeaveOneOut), "loo");
}

}  // namespace
}  // namespace smoothd
