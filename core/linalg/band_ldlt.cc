#include "core/linalg/band_ldlt.h"

#include <algorithm>
#include <utility>

namespace smoothd {

std::optional<BandLdlt> BandLdlt::Factor(std::vector<double> band, int64_t n, int w,
                                         double pivot_floor) {
  const int64_t stride = w + 1;
  double* a = band.data();
  // Column by column (right-looking): divide column j by its pivot, then update the trailing
  // band with the rank-one term L(:, j) D(j) L(:, j)^T.
  for (int64_t j = 0; j < n; ++j) {
    double* column = a + j * stride;
    const double pivot = column[0];
    if (!(pivot > pivot_floor)) return std::nullopt;
    const int64_t reach = std::min<int64_t>(w, n - 1 - j);
    for (int64_t d = 1; d <= reach; ++d) {
      const double l = column[d] / pivot;                                   // L(j + d, j).
      double* target = a + (j + d) * stride;                                // Column j + d.
      for (int64_t e = d; e <= reach; ++e) target[e - d] -= l * column[e];  // A(j+e, j+d) -= L D L.
    }
    for (int64_t d = 1; d <= reach; ++d) column[d] /= pivot;
  }
  return BandLdlt(std::move(band), n, w);
}

void BandLdlt::Solve(double* b, int64_t k) const {
  const int64_t stride = w_ + 1;
  const double* f = factor_.data();
  // L y = b: row i gets -L(i, j) y_j for the w rows j above it.
  for (int64_t j = 0; j < n_; ++j) {
    const double* yj = b + j * k;
    const int64_t reach = std::min<int64_t>(w_, n_ - 1 - j);
    for (int64_t d = 1; d <= reach; ++d) {
      const double l = f[j * stride + d];
      double* yi = b + (j + d) * k;
      for (int64_t c = 0; c < k; ++c) yi[c] -= l * yj[c];
    }
  }
  // D z = y.
  for (int64_t j = 0; j < n_; ++j) {
    const double inverse = 1.0 / f[j * stride];
    double* z = b + j * k;
    for (int64_t c = 0; c < k; ++c) z[c] *= inverse;
  }
  // L^T x = z: row j gets -L(j + d, j) x_{j+d}.
  for (int64_t j = n_ - 1; j >= 0; --j) {
    double* xj = b + j * k;
    const int64_t reach = std::min<int64_t>(w_, n_ - 1 - j);
    for (int64_t d = 1; d <= reach; ++d) {
      const double l = f[j * stride + d];
      const double* xi = b + (j + d) * k;
      for (int64_t c = 0; c < k; ++c) xj[c] -= l * xi[c];
    }
  }
}

std::vector<double> BandLdlt::InverseBand() const {
  const int64_t stride = w_ + 1;
  const double* f = factor_.data();
  std::vector<double> z(factor_.size(), 0.0);
  // Z(i, k) for |i - k| <= w from the band, either triangle.
  auto at = [&](int64_t i, int64_t k) -> double {
    return i >= k ? z[static_cast<size_t>(k * stride + (i - k))]
                  : z[static_cast<size_t>(i * stride + (k - i))];
  };
  // Z = D^-1 L^-1 + (I - L^T) Z, column by column from the last: Z(i, j) for i > j needs only
  // the entries Z(i, k), j < k <= j + w, already known and within the band.
  for (int64_t j = n_ - 1; j >= 0; --j) {
    const int64_t reach = std::min<int64_t>(w_, n_ - 1 - j);
    const double* l = f + j * stride;  // l[e] = L(j + e, j).
    double* column = z.data() + j * stride;
    for (int64_t d = 1; d <= reach; ++d) {
      double sum = 0.0;
      for (int64_t e = 1; e <= reach; ++e) sum += at(j + d, j + e) * l[e];
      column[d] = -sum;
    }
    double diagonal = 1.0 / l[0];
    for (int64_t e = 1; e <= reach; ++e) diagonal -= l[e] * column[e];
    column[0] = diagonal;
  }
  return z;
}

}  // namespace smoothd
