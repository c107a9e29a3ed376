#include "core/spline/bspline_smoother.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace smoothd {
const ParamTable<BSplineSmootherParams>& BSplineSmootherParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<BSplineSmootherParams>(BSplineParamTable().name(),
                                                    BSplineParamTable().description());
    t->AddNested(
        "", [](auto& p) -> auto& { return p.fit; }, BSplineParamTable());
    t->Add(
        "control_points_per_second", [](auto& p) -> auto& { return p.control_points_per_second; },
        ParamSpec()
            .Range(Above(0.0))
            .Doc("Control points per second of clip, rounded (instead of control_points).")
            .Limits("at most one per sample of the clip")
            .Default("not set"));
    t->AddNested(
        "auto_control_points", [](auto& p) -> auto& { return p.auto_control_points; },
        AutoControlPointsParamTable());
    t->AddNested(
        "robust", [](auto& p) -> auto& { return p.robust; }, RobustParamTable());
    t->Add(
        "derivatives", [](auto& p) -> auto& { return p.derivatives; }, CurveDerivativesSpec());
    return t;
  }();
  return *table;
}

absl::Status ValidateBSplineSmootherParams(const BSplineSmootherParams& params) {
  if (absl::Status s = BSplineSmootherParamTable().Check(params); !s.ok()) return s;
  const int given = (params.fit.control_points != 0 ? 1 : 0) +
                    (params.control_points_per_second.has_value() ? 1 : 0) +
                    (params.auto_control_points.has_value() ? 1 : 0);
  if (given == 0) {
    return absl::InvalidArgumentError(
        "bspline.control_points: required (or control_points_per_second, or "
        "auto_control_points)");
  }
  if (given > 1) {
    return absl::InvalidArgumentError(
        "bspline.control_points: give one of control_points, control_points_per_second and "
        "auto_control_points");
  }
  if (params.robust.has_value() && params.auto_control_points.has_value()) {
    return absl::InvalidArgumentError(
        "bspline.robust: needs control_points or control_points_per_second, not "
        "auto_control_points");
  }
  BSplineParams fit = params.fit;
  if (fit.control_points == 0) fit.control_points = fit.degree + 1;  // Checked per clip.
  if (absl::Status s = ValidateBSplineParams(fit); !s.ok()) return s;
  if (params.auto_control_points.has_value()) {
    if (absl::Status s = ValidateAutoControlPointsParams(*params.auto_control_points); !s.ok()) {
      return Prefixed("bspline.", s);
    }
  }
  if (params.robust.has_value()) {
    if (absl::Status s = ValidateRobustParams(*params.robust); !s.ok()) {
      return Prefixed("bspline.", s);
    }
  }
  return absl::OkStatus();
}

absl::Status ResolveControlPointsPerSecond(BSplineSmootherParams& params, int64_t frames,
                                           double frame_rate) {
  if (!params.control_points_per_second.has_value()) return absl::OkStatus();
  const double seconds = static_cast<double>(frames) / frame_rate;
  const int64_t m = std::llround(*params.control_points_per_second * seconds);
  params.fit.control_points = std::max<int64_t>(m, params.fit.degree + 1);
  if (params.fit.control_points > frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "bspline.control_points_per_second = %g gives %d control points for the clip's %d "
        "frames (%.3f s): at most one per sample",
        *params.control_points_per_second, params.fit.control_points, frames, seconds));
  }
  return absl::OkStatus();
}

}  // namespace smoothd
