#include "core/linalg/band_qr.h"

#include <algorithm>
#include <cassert>
#include <utility>

namespace smoothd {

BandQr::BandQr(int64_t n, int w, int64_t k)
    : n_(n),
      w_(w),
      k_(k),
      d_(static_cast<size_t>(n), 0.0),
      u_(static_cast<size_t>(n * (w + 1)), 0.0),
      rhs_(static_cast<size_t>(n * k), 0.0),
      row_(static_cast<size_t>(w + 1)),
      row_rhs_(static_cast<size_t>(k)) {}

void BandQr::Reset(int64_t k) {
  k_ = k;
  std::fill(d_.begin(), d_.end(), 0.0);
  std::fill(u_.begin(), u_.end(), 0.0);
  rhs_.assign(static_cast<size_t>(n_ * k), 0.0);
  row_rhs_.resize(static_cast<size_t>(k));
}

void BandQr::AddRow(int64_t first, absl::Span<const double> values, const double* rhs,
                    double weight) {
  // The caller's contract (band_qr.h); a longer row would overrun row_.
  assert(first >= 0 && values.size() <= static_cast<size_t>(w_ + 1) &&
         first + static_cast<int64_t>(values.size()) <= n_);
  if (!(weight > 0.0)) return;
  const int64_t stride = w_ + 1;
  // Plain loops, not std::copy / std::fill: a handful of values, where a call to memmove was a
  // tenth of a P-spline search.
  double* v = row_.data();
  const int count = static_cast<int>(values.size());
  for (int e = 0; e < count; ++e) v[e] = values[static_cast<size_t>(e)];
  for (int e = count; e <= w_; ++e) v[e] = 0.0;
  bool rhs_zero = rhs == nullptr;
  double* vb = row_rhs_.data();
  if (!rhs_zero) {
    for (int64_t j = 0; j < k_; ++j) vb[j] = rhs[j];
  }
  double delta = weight;
  // v[e] is the new row's value at column col + e, delta its weight. Each step rotates it
  // against row col (Gentleman's update), which zeroes v[0]; the window then slides one column.
  // Row col of U spans at most columns col..col + w, so the window holds everything the
  // rotation can fill in. `last` is the row's last column that may be non-zero: U's rows
  // reach up to w columns past their first, and `last` follows what they fill in. Past it, or
  // once its weight is 0 (it filled an empty row), the row is absorbed (what is left of its
  // right-hand side is residual).
  int64_t last = first + static_cast<int64_t>(values.size()) - 1;
  for (int64_t col = first; col <= last && col < n_; ++col) {
    const double x = v[0];
    if (x != 0.0) {
      double* u = u_.data() + col * stride;
      double& d = d_[static_cast<size_t>(col)];
      const double pivot = d + delta * x * x;
      const double inverse = 1.0 / pivot;
      const double c = d * inverse, s = delta * x * inverse;
      const int64_t reach = std::min<int64_t>(w_, n_ - 1 - col);
      for (int64_t e = 1; e <= reach; ++e) {
        const double ue = u[e], ve = v[e];
        u[e] = c * ue + s * ve;
        v[e] = ve - x * ue;
      }
      u[0] = 1.0;
      double* q = rhs_.data() + col * k_;
      if (rhs_zero) {
        for (int64_t j = 0; j < k_; ++j) {
          vb[j] = -x * q[j];
          q[j] *= c;
        }
        rhs_zero = false;
      } else {
        for (int64_t j = 0; j < k_; ++j) {
          const double qj = q[j], bj = vb[j];
          q[j] = c * qj + s * bj;
          vb[j] = bj - x * qj;
        }
      }
      d = pivot;
      delta *= c;
      if (!(delta > 0.0)) return;
      if (col + reach > last) {
        for (int64_t e = last - col + 1; e <= reach; ++e) {
          if (v[e] != 0.0) last = col + e;
        }
      }
    }
    for (int e = 0; e < w_; ++e) v[e] = v[e + 1];
    v[w_] = 0.0;
  }
}

bool BandQr::FullRank(double pivot_floor) const {
  for (int64_t j = 0; j < n_; ++j) {
    if (!(d_[static_cast<size_t>(j)] > pivot_floor)) return false;
  }
  return true;
}

bool BandQr::Solve(double pivot_floor, double* x) const {
  if (!FullRank(pivot_floor)) return false;
  const int64_t stride = w_ + 1;
  std::copy(rhs_.begin(), rhs_.end(), x);
  // U x = D^-1/2 Q^T b, U unit upper triangular.
  for (int64_t j = n_ - 1; j >= 0; --j) {
    const double* u = u_.data() + j * stride;
    double* xj = x + j * k_;
    const int64_t reach = std::min<int64_t>(w_, n_ - 1 - j);
    for (int64_t e = 1; e <= reach; ++e) {
      const double* xe = x + (j + e) * k_;
      for (int64_t c = 0; c < k_; ++c) xj[c] -= u[e] * xe[c];
    }
  }
  return true;
}

std::optional<BandLdlt> BandQr::Ldlt(double pivot_floor) const {
  if (!FullRank(pivot_floor)) return std::nullopt;
  const int64_t stride = w_ + 1;
  std::vector<double> factor(u_);
  for (int64_t j = 0; j < n_; ++j)
    factor[static_cast<size_t>(j * stride)] = d_[static_cast<size_t>(j)];
  return BandLdlt::FromFactor(std::move(factor), n_, w_);
}

}  // namespace smoothd
