// The B-spline design matrix B of a clip (one row a frame, p + 1 non-zero values a row), kept
// in its compact form, and the weighted, penalized normal equations built from it:
//   (B^T W B + lambda D_k^T D_k) c = B^T W y.
// The building block of every per-channel B-spline variant: P-splines (lambda > 0), the robust
// fit (IRLS weights), and the choice of the number of control points (one fit per candidate).
// The plain multi-channel fit of the paper is BSplineAccumulator (bspline_fit.h), which needs no
// per-channel weights and so shares one matrix between channels.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_DESIGN_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_DESIGN_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/types/span.h"
#include "core/linalg/band_ldlt.h"
#include "core/spline/bspline_basis.h"

namespace smoothd {

// A pivot of a B-spline's normal matrix at or below this fraction of its largest diagonal entry
// is numerically singular (BSplineParams::kSingularPivot, the fits' floor).
constexpr double kBSplineSingularPivot = 1e-10;

class BSplineDesign {
 public:
  // Frames 0 .. frames - 1 at t = f / frame_rate, on `knots` (which must cover them).
  BSplineDesign(KnotVector knots, int64_t frames, double frame_rate);

  const KnotVector& knots() const { return knots_; }
  int degree() const { return knots_.degree(); }
  int64_t control_points() const { return knots_.control_points(); }
  int64_t frames() const { return frames_; }

  // The first non-zero basis function of frame f, and its p + 1 values.
  int64_t first(int64_t f) const { return first_[static_cast<size_t>(f)]; }
  const double* row(int64_t f) const { return values_.data() + f * (degree() + 1); }

  // The lower band (half-bandwidth w >= p) of B^T W B, BandLdlt's layout. weights[f] >= 0,
  // one per frame; a weight of 0 leaves the frame out.
  std::vector<double> Gram(absl::Span<const double> weights, int w) const;

  // B^T W y; frames with weight 0 are skipped, so y may be NaN there.
  std::vector<double> Rhs(absl::Span<const double> weights, absl::Span<const double> y) const;

  // B c at every frame.
  std::vector<double> Evaluate(absl::Span<const double> coefficients) const;

 private:
  KnotVector knots_;
  int64_t frames_;
  std::vector<int64_t> first_;
  std::vector<double> values_;  // frames x (p + 1).
};

// Solves the weighted normal equations with a difference penalty of order `order` (lambda may
// be 0) for one channel: nullopt when the matrix is singular (a pivot at or below
// kBSplineSingularPivot of the largest diagonal entry of B^T W B). The penalty is on the clamped
// coefficients, whose spacing is uneven near the ends: a tiny regularizer, not a smoother
// (pspline.h penalizes Eilers & Marx's extended-knot coefficients, which keep a polynomial of
// degree < order unchanged; bspline_fit.h's gap penalties act on the curve itself). With
// `hat_diagonal_trace`, also returns trace((B^T W B + lambda P)^-1 B^T W B): the effective degrees
// of freedom, for GCV.
struct PenalizedSolution {
  std::vector<double> coefficients;
  double effective_dof = 0.0;  // Only when asked for.
};
std::optional<PenalizedSolution> SolvePenalized(const BSplineDesign& design,
                                                absl::Span<const double> weights,
                                                absl::Span<const double> y, int order,
                                                double lambda, bool with_effective_dof);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_DESIGN_H_
