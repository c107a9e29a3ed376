// B-spline basis functions on a clamped knot vector (paper Section 2.2, Eqs. 2-3).
//
// The Cox-de Boor recursion is evaluated in the triangular form of Piegl & Tiller, "The NURBS
// Book", Algorithms A2.1 (span), A2.2 (basis) and A2.3 (derivatives): only the p + 1 functions
// that are non-zero on a span are computed.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_BASIS_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_BASIS_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "core/params/param_table.h"

namespace smoothd {

constexpr int kMaxBSplineDegree = 7;

// A spline's degree as a parameter (the B-spline's and the P-spline's tables): 1..7.
inline ParamSpec SplineDegreeSpec() {
  return ParamSpec().Range(Between(1, kMaxBSplineDegree)).Doc("Polynomial degree p.");
}

// A clamped knot vector: p + 1 equal knots at each end, m + p + 1 knots in all for m basis
// functions (control points).
class KnotVector {
 public:
  // m control points of degree p, interior knots spaced evenly over [start, end]
  // (scipy: np.r_[[start] * p, np.linspace(start, end, m - p + 1), [end] * p]).
  // Requires 1 <= p <= kMaxBSplineDegree, m >= p + 1, end > start.
  static KnotVector ClampedUniform(int degree, int64_t control_points, double start, double end);

  int degree() const { return degree_; }
  int64_t control_points() const { return static_cast<int64_t>(knots_.size()) - degree_ - 1; }
  double start() const { return knots_[static_cast<size_t>(degree_)]; }
  double end() const { return knots_[knots_.size() - 1 - static_cast<size_t>(degree_)]; }
  absl::Span<const double> knots() const { return knots_; }

  // The span index s with knots[s] <= t < knots[s + 1], p <= s <= m - 1 (A2.1); t = end falls in
  // the last span, and t outside [start, end] is clamped to it. The basis functions non-zero at
  // t are s - p ... s.
  int64_t Span(double t) const;

  // The p + 1 non-zero basis values N_{s-p..s, p}(t) into out[0..p] (A2.2).
  void Basis(int64_t span, double t, double* out) const;

  // Basis values and derivatives up to order n (n <= p): ders[k * (p + 1) + j] is the k-th
  // derivative of N_{s-p+j, p} at t (A2.3). Derivatives are per unit of t.
  void BasisDerivatives(int64_t span, double t, int n, double* ders) const;

 private:
  KnotVector(int degree, std::vector<double> knots, bool uniform);

  int degree_ = 0;
  std::vector<double> knots_;
  bool uniform_ = false;  // Interior spacing is even: Span() is O(1).
  double inverse_spacing_ = 0.0;
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_BASIS_H_
