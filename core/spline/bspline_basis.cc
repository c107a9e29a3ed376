#include "core/spline/bspline_basis.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace smoothd {

KnotVector::KnotVector(int degree, std::vector<double> knots, bool uniform)
    : degree_(degree), knots_(std::move(knots)), uniform_(uniform) {
  const int64_t spans = control_points() - degree_;
  if (uniform_ && end() > start())
    inverse_spacing_ = static_cast<double>(spans) / (end() - start());
}

KnotVector KnotVector::ClampedUniform(int degree, int64_t control_points, double start,
                                      double end) {
  const int64_t spans = control_points - degree;  // Interior intervals: m - p.
  std::vector<double> knots(static_cast<size_t>(control_points + degree + 1));
  for (int i = 0; i < degree; ++i) knots[static_cast<size_t>(i)] = start;
  // As numpy.linspace computes it, so the knots equal scipy's bit for bit.
  const double step = (end - start) / static_cast<double>(spans);
  for (int64_t k = 0; k <= spans; ++k) {
    knots[static_cast<size_t>(degree + k)] =
        k == spans ? end : start + static_cast<double>(k) * step;
  }
  for (int i = 0; i < degree; ++i) knots[knots.size() - 1 - static_cast<size_t>(i)] = end;
  return KnotVector(degree, std::move(knots), /*uniform=*/true);
}

int64_t KnotVector::Span(double t) const {
  const int64_t p = degree_;
  const int64_t last = control_points() - 1;  // The last span is [knots[m-1], knots[m]].
  if (!(t > start())) return p;
  if (t >= end()) return last;
  int64_t s;
  if (uniform_) {
    s = p + static_cast<int64_t>((t - start()) * inverse_spacing_);
    s = std::clamp(s, p, last);
    // The division may land one span off at a knot; the knots themselves decide.
    while (s > p && t < knots_[static_cast<size_t>(s)]) --s;
    while (s < last && t >= knots_[static_cast<size_t>(s + 1)]) ++s;
  } else {
    const auto it = std::upper_bound(knots_.begin() + p, knots_.begin() + last + 1, t);
    s = static_cast<int64_t>(it - knots_.begin()) - 1;
  }
  return s;
}

void KnotVector::Basis(int64_t span, double t, double* out) const {
  // A2.2: N[0..p] from the degree-0 function up, with left/right knot distances.
  const int p = degree_;
  const double* u = knots_.data();
  std::array<double, kMaxBSplineDegree + 1> left{}, right{};
  out[0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = t - u[span + 1 - j];
    right[j] = u[span + j] - t;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double temp = out[r] / (right[r + 1] + left[j - r]);
      out[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    out[j] = saved;
  }
}

void KnotVector::BasisDerivatives(int64_t span, double t, int n, double* ders) const {
  // A2.3: the triangular table ndu of basis values and knot differences, then the
  // derivatives as differences of lower-degree functions.
  constexpr int kMax = kMaxBSplineDegree + 1;
  const int p = degree_;
  const double* u = knots_.data();
  std::array<std::array<double, kMax>, kMax> ndu{};
  std::array<double, kMax> left{}, right{};
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = t - u[span + 1 - j];
    right[j] = u[span + j] - t;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];  // Lower triangle: knot differences.
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;  // Upper triangle: basis values.
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  const int stride = p + 1;
  for (int j = 0; j <= p; ++j) ders[j] = ndu[j][p];
  std::array<std::array<double, kMax>, 2> a{};
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= n; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = r - 1 <= pk ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k * stride + r] = d;
      std::swap(s1, s2);
    }
  }
  double factor = p;  // Multiply by p! / (p - k)!.
  for (int k = 1; k <= n; ++k) {
    for (int j = 0; j <= p; ++j) ders[k * stride + j] *= factor;
    factor *= p - k;
  }
}

}  // namespace smoothd
