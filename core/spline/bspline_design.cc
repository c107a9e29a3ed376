#include "core/spline/bspline_design.h"

#include <algorithm>
#include <utility>

#include "core/linalg/difference_penalty.h"
#include "core/signal/clip.h"

namespace smoothd {

BSplineDesign::BSplineDesign(KnotVector knots, int64_t frames, double frame_rate)
    : knots_(std::move(knots)),
      frames_(frames),
      first_(static_cast<size_t>(frames)),
      values_(static_cast<size_t>(frames * (knots_.degree() + 1))) {
  const int p = knots_.degree();
  for (int64_t f = 0; f < frames; ++f) {
    const double t = FrameTime(f, frame_rate);
    const int64_t span = knots_.Span(t);
    first_[static_cast<size_t>(f)] = span - p;
    knots_.Basis(span, t, values_.data() + f * (p + 1));
  }
}

std::vector<double> BSplineDesign::Gram(absl::Span<const double> weights, int w) const {
  const int p = degree();
  const int64_t stride = w + 1;
  std::vector<double> band(static_cast<size_t>(control_points() * stride), 0.0);
  for (int64_t f = 0; f < frames_; ++f) {
    const double weight = weights[static_cast<size_t>(f)];
    if (weight == 0.0) continue;
    const double* b = row(f);
    double* base = band.data() + first(f) * stride;
    for (int a = 0; a <= p; ++a) {
      const double wa = weight * b[a];
      double* column = base + a * stride;
      for (int d = 0; a + d <= p; ++d) column[d] += wa * b[a + d];
    }
  }
  return band;
}

std::vector<double> BSplineDesign::Rhs(absl::Span<const double> weights,
                                       absl::Span<const double> y) const {
  const int p = degree();
  std::vector<double> rhs(static_cast<size_t>(control_points()), 0.0);
  for (int64_t f = 0; f < frames_; ++f) {
    const double weight = weights[static_cast<size_t>(f)];
    if (weight == 0.0) continue;
    const double wy = weight * y[static_cast<size_t>(f)];
    const double* b = row(f);
    for (int a = 0; a <= p; ++a) rhs[static_cast<size_t>(first(f) + a)] += wy * b[a];
  }
  return rhs;
}

std::vector<double> BSplineDesign::Evaluate(absl::Span<const double> coefficients) const {
  const int p = degree();
  std::vector<double> out(static_cast<size_t>(frames_));
  for (int64_t f = 0; f < frames_; ++f) {
    const double* b = row(f);
    const double* c = coefficients.data() + first(f);
    double sum = 0.0;
    for (int a = 0; a <= p; ++a) sum += b[a] * c[a];
    out[static_cast<size_t>(f)] = sum;
  }
  return out;
}

std::optional<PenalizedSolution> SolvePenalized(const BSplineDesign& design,
                                                absl::Span<const double> weights,
                                                absl::Span<const double> y, int order,
                                                double lambda, bool with_effective_dof) {
  const int p = design.degree();
  const int64_t m = design.control_points();
  const int w = lambda > 0.0 ? std::max(p, order) : p;
  const std::vector<double> gram = design.Gram(weights, w);
  std::vector<double> system = gram;
  if (lambda > 0.0) AddDifferencePenalty(system, m, w, order, lambda);
  // The floor is relative to the data's diagonal, not the penalized one: the pivots that carry
  // the penalty's null space (the fitted polynomial) depend on the data only.
  double max_diagonal = 0.0;
  for (int64_t i = 0; i < m; ++i)
    max_diagonal = std::max(max_diagonal, gram[static_cast<size_t>(i * (w + 1))]);
  std::optional<BandLdlt> solver =
      BandLdlt::Factor(system, m, w, kBSplineSingularPivot * max_diagonal);
  if (!solver.has_value()) return std::nullopt;
  PenalizedSolution out;
  out.coefficients = design.Rhs(weights, y);
  solver->Solve(out.coefficients.data(), 1);
  if (with_effective_dof) {
    // trace(A^-1 G) = sum_ij Z(i, j) G(j, i), G banded within A's band: Z's band suffices.
    const std::vector<double> z = solver->InverseBand();
    double trace = 0.0;
    for (int64_t j = 0; j < m; ++j) {
      for (int d = 0; d <= w && j + d < m; ++d) {
        const double product =
            z[static_cast<size_t>(j * (w + 1) + d)] * gram[static_cast<size_t>(j * (w + 1) + d)];
        trace += d == 0 ? product : 2.0 * product;
      }
    }
    out.effective_dof = trace;
  }
  return out;
}

}  // namespace smoothd
