// Dense references for the penalized smoothers (Whittaker, P-spline): the difference matrix and
// penalized least squares solved by Eigen's Householder QR with column pivoting, an algorithm
// independent of core/band_qr's Givens rotations and free of the normal equations' squared
// condition number.
#ifndef SMOOTHD_TESTS_SUPPORT_DENSE_PENALIZED_H_
#define SMOOTHD_TESTS_SUPPORT_DENSE_PENALIZED_H_

#include <cmath>
#include <cstdint>

#include "Eigen/Dense"

namespace smoothd::testing {

// D_d, (n - d) x n: numpy.diff(eye(n), d, axis=0).
inline Eigen::MatrixXd DifferenceMatrix(int64_t n, int d) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(n, n);
  for (int k = 0; k < d; ++k) D = (D.bottomRows(D.rows() - 1) - D.topRows(D.rows() - 1)).eval();
  return D;
}

// argmin_c |W^1/2 (y - B c)|^2 + lambda |D c|^2, w = 0 where y is NaN and 1 elsewhere, as the
// least-squares problem [W^1/2 B; lambda^1/2 D] c ~ [W^1/2 y; 0].
inline Eigen::VectorXd DensePenalizedLeastSquares(const Eigen::MatrixXd& b,
                                                  const Eigen::VectorXd& y,
                                                  const Eigen::MatrixXd& d, double lambda) {
  const int64_t n = y.size();
  Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(n + d.rows(), b.cols());
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + d.rows());
  for (int64_t f = 0; f < n; ++f) {
    if (std::isnan(y[f])) continue;
    stacked.row(f) = b.row(f);
    rhs[f] = y[f];
  }
  stacked.bottomRows(d.rows()) = std::sqrt(lambda) * d;
  return stacked.colPivHouseholderQr().solve(rhs);
}

}  // namespace smoothd::testing

#endif  // SMOOTHD_TESTS_SUPPORT_DENSE_PENALIZED_H_
