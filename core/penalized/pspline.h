// The P-spline (Eilers & Marx 1996, "Flexible smoothing with B-splines and penalties", Stat.
// Sci. 11: 89-121; cited by the paper as [14]): a B-spline with many equally spaced knots and a
// difference penalty on its coefficients, per channel
//   c minimizes sum_j w_j (y_j - (B c)_j)^2 + lambda |D_d c|^2,
//   (B^T W B + lambda D_d^T D_d) c = B^T W y,
// w_j = 0 at a missing (NaN) sample, 1 elsewhere. The knots only need to be dense enough to
// follow the signal; the penalty, not their number, sets the smoothness.
//
// The coefficients the penalty sees are Eilers & Marx's: those of the B-splines on equally
// spaced knots that continue p spans past either end of the clip. For them D_d c = 0 exactly
// when the curve is a polynomial of degree < d (d <= p + 1), so no lambda changes such a curve.
// The same penalty on the clamped basis of KnotVector::ClampedUniform (SolvePenalized) lacks
// that null space: a straight line's clamped coefficients are not equally spaced within p spans
// of an end (the Greville abscissae crowd there), so the penalty bends lines at the ends
// (measured: off by 0.064 on a line from 1 to 11, n = 600, m = 153). Both bases span the same
// splines on the clip's interval, so the fit is made in the extended coefficients and returned
// on the clamped knots: c_clamped = T c_extended, T the identity but for p columns at each end.
//
// Solved as least squares, not from the normal equations (B^T W B + lambda D^T D) c = B^T W y,
// whose condition number is the square of the problem's: the data's rows W^1/2 B are reduced
// once per missing-sample pattern to R0 (Givens QR, band_qr.h), and each lambda adds the
// penalty's rows to R0's. Only the coefficients the samples reach are unknowns: beyond them
// only the penalty acts, and the coefficients continue the fit's end polynomial of degree
// d - 1. (From the normal equations, a line was bent by 0.03 of its 600 at d = 2, lambda = 1e12,
// and by 20 at d = 4 with 180 missing frames at the clip's end.)
//
// Cost: B^T W B and R0 once per missing-sample pattern, O(n p^2); each lambda then costs
// O(m w^2) (w = max(p, d)) for the QR, tr H and the residual sum of squares (from the normal
// equations, |y - B c|^2 = y^T W y - 2 c^T B^T W y + c^T B^T W B c, on mean-centred samples,
// with c from the QR), plus O(n p^2) for LOO's h_jj = w_j b_j^T A^-1 b_j (BandLdlt::InverseBand
// of R's factors).
#ifndef SMOOTHD_CORE_PENALIZED_PSPLINE_H_
#define SMOOTHD_CORE_PENALIZED_PSPLINE_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/linalg/difference_penalty.h"
#include "core/params/param_table.h"
#include "core/penalized/lambda_search.h"
#include "core/signal/clip.h"
#include "core/spline/bspline_basis.h"
#include "core/spline/bspline_curve.h"

namespace smoothd {

struct PSplineParams {
  int degree = 3;  // p, 1..kMaxBSplineDegree: cubic, as Eilers & Marx and the paper (p = 3).
  // m, control points; 0 chooses DefaultPSplineControlPoints. Otherwise degree + 1 <= m <= frames.
  int64_t control_points = 0;
  // d, 1..kMaxDifferenceOrder: 2, Eilers & Marx's usual choice (the null space is the lines).
  int penalty_order = 2;
  // Fixed lambda, in (0, kMaxLambda]. It weighs the coefficient differences against the data's
  // B^T W B, whose diagonal grows with the samples per knot span, so a lambda means different
  // smoothing for different m: compare fits by effective_dof. When absent, each channel's lambda
  // is chosen by `criterion` over [kMinLambda, kMaxLambda] (lambda_search.h).
  std::optional<double> lambda;
  LambdaCriterion criterion = LambdaCriterion::kGcv;
  // The curve's derivatives the caller evaluates besides it (per second): 0, 1 (velocity) or 2
  // (and acceleration). The fit does not depend on it.
  int derivatives = 0;

  // The default knot spacing: 40 spans a second, one knot every 3 frames at the paper's 120 Hz
  // (denser than Ruppert's 2002 default of one knot per 4 samples, capped there at 35 knots for
  // one smooth curve, which a long clip is not). In seconds rather than frames so that it does
  // not depend on the frame rate. Human movement has most of its power below 6-10 Hz (Winter,
  // "Biomechanics and Motor Control of Human Movement"); at lambda -> 0 (plain least squares)
  // a cubic on knots 1/40 s apart follows a 5 / 8 / 10 / 12 Hz sine within 0.06 / 0.5 / 1.4 /
  // 3.6 % (max error, scipy make_lsq_spline, 120 Hz). Denser knots only cost time: the penalty
  // sets the smoothness.
  static constexpr double kDefaultKnotsPerSecond = 40.0;
};

// The parameters' table (core/params/param_table.h): "pspline".
const ParamTable<PSplineParams>& PSplineParamTable();

// Checks the table's ranges (the degree 1..7, control_points >= 0, the penalty order 1..4, the
// lambda finite in (0, kMaxLambda], the criterion, derivatives 0..2) and control_points 0 or
// >= degree + 1; messages name the field.
absl::Status ValidatePSplineParams(const PSplineParams& params);

// ceil(duration x kDefaultKnotsPerSecond) knot spans, i.e. that + degree control points,
// within [degree + 1, frames] (duration = (frames - 1) / frame_rate).
int64_t DefaultPSplineControlPoints(int degree, int64_t frames, double frame_rate);

struct PSplineFit {
  // m x channels coefficients on one clamped knot vector over [0, (frames - 1) / frame_rate]:
  // evaluates the output and its derivatives (bspline_curve.h).
  BSplineCurve curve;
  std::vector<double> lambda;         // Per channel: chosen, or the given one.
  std::vector<double> effective_dof;  // Per channel: tr H = tr((B^T W B + lambda P)^-1 B^T W B).
  std::vector<double> score;          // Per channel: the criterion at lambda.
  int64_t control_points = 0;         // m (the default's value when it was 0).
};

// Fits every channel. Channels with the same missing samples share B^T W B and, for a fixed
// lambda or on the search's coarse grid, its factorization. Each channel needs at least d + 1
// valid samples; the clip needs at least degree + 1 frames.
absl::StatusOr<PSplineFit> FitPSpline(const ClipView& clip, const PSplineParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_PENALIZED_PSPLINE_H_
