#include "core/linalg/band_qr.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace smoothd {
namespace {

// A random band least-squares problem: `rows` rows, each with up to w + 1 consecutive values
// starting at a random column, and k right-hand sides; also as a dense matrix.
struct Problem {
  struct Row {
    int64_t first;
    std::vector<double> values;
    std::vector<double> rhs;
  };
  std::vector<Row> rows;
  Eigen::MatrixXd m, b;
};

Problem RandomProblem(int64_t n, int w, int64_t k, int64_t rows, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  p.m = Eigen::MatrixXd::Zero(rows, n);
  p.b = Eigen::MatrixXd::Zero(rows, k);
  for (int64_t r = 0; r < rows; ++r) {
    // Every column is some row's first (full rank), the rest at random.
    const int64_t first = r < n ? r : static_cast<int64_t>(rng() % static_cast<uint64_t>(n));
    const int count =
        static_cast<int>(std::min<int64_t>(1 + static_cast<int64_t>(rng() % (w + 1)), n - first));
    Problem::Row row{first, {}, {}};
    for (int e = 0; e < count; ++e) {
      row.values.push_back(u(rng));
      p.m(r, first + e) = row.values.back();
    }
    for (int64_t j = 0; j < k; ++j) {
      row.rhs.push_back(u(rng));
      p.b(r, j) = row.rhs.back();
    }
    p.rows.push_back(std::move(row));
  }
  return p;
}

Eigen::MatrixXd SolveBand(const Problem& p, int64_t n, int w, int64_t k) {
  BandQr qr(n, w, k);
  for (const Problem::Row& row : p.rows) qr.AddRow(row.first, row.values, row.rhs.data(), 1.0);
  Eigen::MatrixXd x(n, k);
  std::vector<double> solution(static_cast<size_t>(n * k));
  EXPECT_TRUE(qr.Solve(0.0, solution.data()));
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < k; ++j) x(i, j) = solution[static_cast<size_t>(i * k + j)];
  }
  return x;
}

TEST(BandQrTest, SolvesLikeADenseLeastSquaresSolveInAnyRowOrder) {
  // Reference: Eigen's dense Householder QR with column pivoting of the same M (an independent
  // algorithm). Rows in order of their first column (how the smoothers add them), then
  // shuffled: the rotations differ, the least-squares solution may not.
  std::mt19937_64 rng(3);
  for (int w : {0, 1, 2, 4, 6}) {
    const int64_t n = 50, k = 3;
    Problem p = RandomProblem(n, w, k, 3 * n, rng);
    const Eigen::MatrixXd reference = p.m.colPivHouseholderQr().solve(p.b);
    std::stable_sort(
        p.rows.begin(), p.rows.end(),
        [](const Problem::Row& a, const Problem::Row& b) { return a.first < b.first; });
    EXPECT_LT((SolveBand(p, n, w, k) - reference).cwiseAbs().maxCoeff(), 1e-11) << "w " << w;
    std::shuffle(p.rows.begin(), p.rows.end(), rng);
    EXPECT_LT((SolveBand(p, n, w, k) - reference).cwiseAbs().maxCoeff(), 1e-11)
        << "w " << w << ", shuffled";
  }
}

TEST(BandQrTest, ItsLdltFactorsTheNormalMatrix) {
  // R^T R = M^T M (Q is orthogonal), so L D L^T must give back M^T M, and the selected
  // inverse the band of (M^T M)^-1 (Eigen's dense inverse as the reference).
  std::mt19937_64 rng(5);
  const int64_t n = 40, k = 1;
  const int w = 3;
  const Problem p = RandomProblem(n, w, k, 2 * n, rng);
  BandQr qr(n, w, k);
  for (const Problem::Row& row : p.rows) qr.AddRow(row.first, row.values, row.rhs.data(), 1.0);
  const std::optional<BandLdlt> ldlt = qr.Ldlt(0.0);
  ASSERT_TRUE(ldlt.has_value());
  const Eigen::MatrixXd normal = p.m.transpose() * p.m;
  // A x = A e_i through the factors must give e_i back: L D L^T is A.
  for (int64_t i = 0; i < n; ++i) {
    std::vector<double> column(normal.col(i).data(), normal.col(i).data() + n);
    ldlt->Solve(column.data(), 1);
    for (int64_t r = 0; r < n; ++r)
      ASSERT_NEAR(column[static_cast<size_t>(r)], r == i ? 1.0 : 0.0, 1e-11);
  }
  const Eigen::MatrixXd inverse = normal.inverse();
  const std::vector<double> band = ldlt->InverseBand();
  for (int64_t j = 0; j < n; ++j) {
    for (int d = 0; d <= w && j + d < n; ++d) {
      EXPECT_NEAR(band[static_cast<size_t>(j * (w + 1) + d)], inverse(j + d, j), 1e-11);
    }
  }
}

TEST(BandQrTest, ARankDeficientSystemIsRefusedAndLeavesTheOutputAlone) {
  // Column 2 appears in no row: R(2, 2) = 0, at or below any floor.
  BandQr qr(4, 1, 1);
  const double one = 1.0, rhs = 2.0;
  for (int64_t c : {0, 1, 3}) qr.AddRow(c, absl::MakeConstSpan(&one, 1), &rhs, 1.0);
  std::vector<double> x = {7.0, 7.0, 7.0, 7.0};
  EXPECT_FALSE(qr.Solve(0.0, x.data()));
  EXPECT_EQ(x, std::vector<double>(4, 7.0));
  EXPECT_FALSE(qr.Ldlt(0.0).has_value());
  // With it, the floor decides: R(2, 2)^2 = 1e-20 passes a floor of 1e-21, not one of 1e-19.
  const double tiny = 1e-10;
  qr.AddRow(2, absl::MakeConstSpan(&tiny, 1), &rhs, 1.0);
  EXPECT_TRUE(qr.Solve(1e-21, x.data()));
  EXPECT_DOUBLE_EQ(x[2], 2e10);  // 1e-10 x = 2: the row alone determines it.
  EXPECT_FALSE(qr.Solve(1e-19, x.data()));
}

TEST(BandQrTest, AWeightIsTheRowScaledByItsSquareRootAndFactorRowsStandForTheirRows) {
  // min sum_r weight_r (m_r x - b_r)^2 is the least-squares problem of the rows
  // weight_r^1/2 (m_r, b_r), so the weighted rows must give Eigen's solution of the scaled ones.
  // Then the pivot, U row and right-hand side of each row j of a system built from the first
  // half of the rows, added to a new one with the second half, must give the solution of all
  // of them (the P-spline adds the data's factor rows to each lambda's penalty rows).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.1, 10.0);
  const int64_t n = 30, k = 2;
  const int w = 2;
  Problem p = RandomProblem(n, w, k, 3 * n, rng);
  std::stable_sort(p.rows.begin(), p.rows.end(),
                   [](const Problem::Row& a, const Problem::Row& b) { return a.first < b.first; });
  Eigen::MatrixXd scaled_m = Eigen::MatrixXd::Zero(3 * n, n), scaled_b(3 * n, k);
  std::vector<double> weights;
  for (size_t r = 0; r < p.rows.size(); ++r) {
    weights.push_back(u(rng));
    const double root = std::sqrt(weights.back());
    for (size_t e = 0; e < p.rows[r].values.size(); ++e)
      scaled_m(static_cast<int64_t>(r), p.rows[r].first + static_cast<int64_t>(e)) =
          root * p.rows[r].values[e];
    for (int64_t j = 0; j < k; ++j)
      scaled_b(static_cast<int64_t>(r), j) = root * p.rows[r].rhs[static_cast<size_t>(j)];
  }
  const Eigen::MatrixXd reference = scaled_m.colPivHouseholderQr().solve(scaled_b);
  auto solved = [&](const BandQr& qr) {
    std::vector<double> x(static_cast<size_t>(n * k));
    EXPECT_TRUE(qr.Solve(0.0, x.data()));
    double worst = 0.0;
    for (int64_t i = 0; i < n; ++i) {
      for (int64_t j = 0; j < k; ++j)
        worst = std::max(worst, std::fabs(x[static_cast<size_t>(i * k + j)] - reference(i, j)));
    }
    return worst;
  };
  BandQr all(n, w, k), half(n, w, k), rest(n, w, k);
  for (size_t r = 0; r < p.rows.size(); ++r) {
    all.AddRow(p.rows[r].first, p.rows[r].values, p.rows[r].rhs.data(), weights[r]);
    if (r % 2 == 0)
      half.AddRow(p.rows[r].first, p.rows[r].values, p.rows[r].rhs.data(), weights[r]);
  }
  EXPECT_LT(solved(all), 1e-11);
  // The factor rows and the odd rows, merged in order of first column.
  size_t r = 1;
  for (int64_t j = 0; j < n; ++j) {
    for (; r < p.rows.size() && p.rows[r].first < j; r += 2)
      rest.AddRow(p.rows[r].first, p.rows[r].values, p.rows[r].rhs.data(), weights[r]);
    const size_t width = static_cast<size_t>(std::min<int64_t>(w, n - 1 - j) + 1);
    rest.AddRow(j, absl::MakeConstSpan(half.u_row(j), width), half.rhs_row(j), half.pivot(j));
  }
  for (; r < p.rows.size(); r += 2)
    rest.AddRow(p.rows[r].first, p.rows[r].values, p.rows[r].rhs.data(), weights[r]);
  EXPECT_LT(solved(rest), 1e-11);
}

}  // namespace
}  // namespace smoothd
