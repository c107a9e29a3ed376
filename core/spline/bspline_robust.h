// A robust least-squares B-spline: the paper's fit (Section 2.2, Eq. 4) with each sample's
// weight chosen by iteratively reweighted least squares (IRLS), so that marker glitches (the
// "outliers" of the paper's introduction) do not pull the curve.
//
// Each iteration: the residuals r_j = y_j - C(t_j) of the current fit, the robust scale
// s = 1.4826 median|r - median(r)| (the MAD, consistent for Gaussian noise), the weights
// w_j = psi(u_j) / u_j of u_j = r_j / (c s), and the weighted fit (B^T W B) P = B^T W y
// (SolvePenalized). Huber: w = min(1, 1 / |u|); Tukey's biweight: w = (1 - u^2)^2 for |u| < 1,
// else 0. The iteration stops when the weights repeat exactly (a fixed point), or when the
// largest coefficient change is at most `tolerance` times the largest coefficient.
//
// Start: Huber's loss is convex, so it starts from the ordinary LS fit (FitBSpline). Tukey's is
// not: from the LS fit, whose curve a burst of spikes has pulled, it may lock onto the
// pulled curve, rejecting the good samples beside the burst. It starts from the converged Huber
// fit (c = 1.345, the same max_iterations and tolerance) instead, as in the usual two-step
// M-estimation (Huber's robust start, then the redescending estimator).
//
// Gaps and empty spans: weights are 0 at missing samples; where a gap empties a knot span, or
// the gaps or the rejected samples (Tukey's zero weights) leave the weighted normal matrix
// singular or a basis function barely supported (BSplineParams::kSingularPivot, kWeakSupport),
// the fit adds FitBSpline's gap penalties (GapPenaltyBand: the curvature of the curve across
// the missing frames, and the small floor); a channel without missing samples whose rejected
// samples do that gets the floor alone (rejected samples are not gaps).
//
// Scale 0: when at least half the residuals are exactly equal (an exact fit of most samples),
// the MAD is 0. It is floored at 1e-12 max|y|: the samples the curve does fit stay at weight
// 1 and the others are outliers of an exact fit; when every residual is within the floor the
// fit is exact and the iteration stops.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_ROBUST_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_ROBUST_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"

namespace smoothd {

enum class RobustLoss { kHuber, kTukey };

struct RobustParams {
  RobustLoss loss = RobustLoss::kHuber;
  // c, in units of the robust scale; 0: the constants of 95 % asymptotic efficiency under
  // Gaussian noise (Holland & Welsch 1977; Huber 1981), kHuberTuning or kTukeyTuning.
  double tuning = 0.0;
  // Weighted solves, per stage (Tukey: also for its Huber start). IRLS converges linearly, and
  // slowly on real mocap, whose residuals are not Gaussian: on 11_01 root RZ Huber needs 65
  // passes at m = 100 and 122 at m = 200 to the tolerance below (104 and 192 to 1e-8); the
  // synthetic spike tests take 15-35.
  int max_iterations = 200;
  // Relative change of the coefficients (max norm) that ends the iteration: 1e-6 of the
  // largest coefficient is far below the noise (on a channel of +-100 degrees, 1e-4 degrees
  // against a noise of 0.2); 1e-8 would double the passes for changes of 1e-6 degrees.
  double tolerance = 1e-6;

  static constexpr double kHuberTuning = 1.345;
  static constexpr double kTukeyTuning = 4.685;
  static constexpr int kMaxIterations = 1000;
  double EffectiveTuning() const {
    if (tuning > 0.0) return tuning;
    return loss == RobustLoss::kHuber ? kHuberTuning : kTukeyTuning;
  }
};

// The parameters' table (core/params/param_table.h): "robust" (tolerance is not a row: no
// request sets it).
const ParamTable<RobustParams>& RobustParamTable();

// Checks the table's ranges (the loss, tuning finite >= 0, 1 <= max_iterations <=
// kMaxIterations) and 0 < tolerance < 1.
absl::Status ValidateRobustParams(const RobustParams& params);

struct RobustChoice {  // Per channel.
  int iterations = 0;  // Weighted solves made (Tukey: including its Huber start's).
  // Samples of the final fit that the loss discounts: weight < 0.5 for Huber (|r| > 2 c s,
  // i.e. beyond 2.69 s: 0.7 % of Gaussian noise), weight 0 for Tukey (|r| >= c s, 4.685 s:
  // 3e-6 of Gaussian noise). Missing samples are not counted.
  int64_t outliers = 0;
  double scale = 0.0;      // s of the final fit's residuals (1.4826 MAD), before any floor.
  bool converged = false;  // Stopped by the tolerance or a fixed point, not max_iterations.
};

struct BSplineRobustFit {
  std::vector<ChannelSpline> channels;  // residual_rms is unweighted, over the valid samples.
  std::vector<RobustChoice> robust;
};

// Fits every channel with params.control_points (fixed) and the robust loss. When no sample
// is ever down-weighted the result is FitBSpline's, coefficient for coefficient.
absl::StatusOr<BSplineRobustFit> FitBSplineRobust(const ClipView& clip, const BSplineParams& params,
                                                  const RobustParams& robust);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_ROBUST_H_
