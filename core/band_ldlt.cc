#include "core/band_ldlt.h"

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
      const double l = column[d] / pivot;  // L(j + d, j).
      double* target = a + (j + d) * stride;  // Column j + d.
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

}  // namespace smoothd
