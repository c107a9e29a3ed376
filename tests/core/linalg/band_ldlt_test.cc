#include "core/linalg/band_ldlt.h"

#include <random>
#include <vector>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

// A random symmetric positive-definite band matrix: diagonally dominant by construction.
std::vector<double> RandomBand(int64_t n, int w, std::mt19937_64& rng, Eigen::MatrixXd& dense) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> band(static_cast<size_t>(n * (w + 1)), 0.0);
  dense = Eigen::MatrixXd::Zero(n, n);
  for (int64_t j = 0; j < n; ++j) {
    for (int d = 1; d <= w && j + d < n; ++d) {
      const double v = u(rng);
      band[static_cast<size_t>(j * (w + 1) + d)] = v;
      dense(j + d, j) = dense(j, j + d) = v;
    }
  }
  for (int64_t j = 0; j < n; ++j) {
    const double diag = 2.0 * w + 1.0 + u(rng);
    band[static_cast<size_t>(j * (w + 1))] = diag;
    dense(j, j) = diag;
  }
  return band;
}

TEST(BandLdltTest, SolvesLikeADenseFactorizationForManyRightHandSides) {
  // Reference: Eigen's dense LDLT of the same matrix (an independent algorithm).
  std::mt19937_64 rng(9);
  for (int w : {1, 2, 3, 5, 7}) {
    const int64_t n = 60, k = 5;
    Eigen::MatrixXd dense;
    const std::vector<double> band = RandomBand(n, w, rng, dense);
    std::optional<BandLdlt> ldlt = BandLdlt::Factor(band, n, w, 0.0);
    ASSERT_TRUE(ldlt.has_value());
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> b =
        Eigen::MatrixXd::Random(n, k);
    const Eigen::MatrixXd expected = dense.ldlt().solve(Eigen::MatrixXd(b));
    ldlt->Solve(b.data(), k);
    EXPECT_LT((Eigen::MatrixXd(b) - expected).cwiseAbs().maxCoeff(), 1e-12) << "w " << w;
  }
}

TEST(BandLdltTest, RefusesASingularMatrix) {
  // Rows 0 and 1 equal: singular, so a pivot is 0 (to rounding) and below any positive floor.
  const std::vector<double> band = {1.0, 1.0, 1.0, 0.0, 1.0, 0.0};  // [[1,1,0],[1,1,0],[0,0,1]]
  EXPECT_FALSE(BandLdlt::Factor(band, 3, 1, 1e-12).has_value());
  const std::vector<double> negative = {-1.0, 0.0};
  EXPECT_FALSE(BandLdlt::Factor(negative, 1, 1, 0.0).has_value());
}

}  // namespace
}  // namespace smoothd
