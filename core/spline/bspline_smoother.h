// The least-squares B-spline as the service offers it (FilterSpec.bspline): the paper's fit
// (BSplineParams, bspline_fit.h) with its number of control points m given, given per second of
// clip, or chosen per channel (bspline_auto.h); optionally robust (bspline_robust.h); and the
// derivatives wanted besides the curve.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_SMOOTHER_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_SMOOTHER_H_

#include <cstdint>
#include <optional>

#include "absl/status/status.h"
#include "core/params/param_table.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"

namespace smoothd {

struct BSplineSmootherParams {
  // The fit. fit.control_points is m when given; 0 until ResolveControlPointsPerSecond sets it
  // from control_points_per_second; 0 when auto_control_points chooses it per channel.
  BSplineParams fit;
  // m per second of clip, rounded to the nearest whole number (at least degree + 1).
  std::optional<double> control_points_per_second;
  // m chosen per channel. Exactly one of fit.control_points, control_points_per_second and
  // auto_control_points gives m.
  std::optional<AutoControlPointsParams> auto_control_points;
  // A robust fit (IRLS); needs m given or per second.
  std::optional<RobustParams> robust;
  // The curve's derivatives the caller evaluates besides it (per second): 0, 1 (velocity) or 2
  // (and acceleration).
  int derivatives = 0;
};

// The parameters' table (core/params/param_table.h): "bspline": the fit's rows, then how m is
// given, the robust fit's and the derivatives.
const ParamTable<BSplineSmootherParams>& BSplineSmootherParamTable();

// Checks the table's ranges, that m is given exactly one way ("bspline.control_points:
// required (or control_points_per_second, or auto_control_points)"), a robust fit's m is not
// chosen, the fit (ValidateBSplineParams, with degree + 1 standing for an m not given yet), the
// choice's and the robust fit's own checks.
absl::Status ValidateBSplineSmootherParams(const BSplineSmootherParams& params);

// With control_points_per_second: sets fit.control_points for a clip of `frames` frames at
// `frame_rate` (frames / frame_rate seconds), rounded, at least degree + 1, and refuses more than
// one per sample. A no-op otherwise.
absl::Status ResolveControlPointsPerSecond(BSplineSmootherParams& params, int64_t frames,
                                           double frame_rate);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_SMOOTHER_H_
