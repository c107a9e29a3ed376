#include "absl/strings/string_view.h"
#include "server/filter_spec.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/status.h"

namespace smoothd::server {
namespace {

absl::Status Invalid(absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ".", what));
}

absl::StatusOr<MovingAverageParams> ConvertMovingAverage(const v1::MovingAverage& spec,
                                                         FilterUse use, absl::string_view field) {
  MovingAverageParams params;
  if (use == FilterUse::kStreaming) params.type = MovingAverageWindow::kTrailing;
  if (spec.has_window()) params.window = spec.window();
  switch (spec.type()) {
    case v1::WINDOW_TYPE_UNSPECIFIED:
      break;
    case v1::WINDOW_TYPE_CENTERED:
      if (use == FilterUse::kStreaming) {
        return Invalid(field, "moving_average.type = WINDOW_TYPE_CENTERED: a stream needs a "
                              "causal window, WINDOW_TYPE_TRAILING");
      }
      params.type = MovingAverageWindow::kCentered;
      break;
    case v1::WINDOW_TYPE_TRAILING:
      params.type = MovingAverageWindow::kTrailing;
      break;
    default:
      return Invalid(field, absl::StrFormat("moving_average.type = %d: not a WindowType",
                                            static_cast<int>(spec.type())));
  }
  switch (spec.convention()) {
    case v1::CONVENTION_UNSPECIFIED:
    case v1::CONVENTION_TEXTBOOK:
      params.convention = MovingAverageConvention::kTextbook;
      break;
    case v1::CONVENTION_PAPER:
      if (use == FilterUse::kStreaming) {
        return Invalid(field, "moving_average.convention = CONVENTION_PAPER: the paper's in-place "
                              "average is offline only; a stream uses CONVENTION_TEXTBOOK");
      }
      params.convention = MovingAverageConvention::kPaper;
      break;
    default:
      return Invalid(field, absl::StrFormat("moving_average.convention = %d: not a Convention",
                                            static_cast<int>(spec.convention())));
  }
  if (absl::Status s = ValidateMovingAverageParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  return params;
}

absl::StatusOr<KalmanParams> ConvertKalman(const v1::Kalman& spec, absl::string_view field) {
  KalmanParams params;
  if (spec.has_measurement_error()) params.measurement_error = spec.measurement_error();
  if (spec.has_initial_estimate_error()) {
    params.initial_estimate_error = spec.initial_estimate_error();
  }
  if (spec.has_process_noise()) params.process_noise = spec.process_noise();
  if (spec.has_adaptive_process_noise()) {
    params.adaptive_process_noise = spec.adaptive_process_noise();
  }
  if (spec.has_initial_estimate()) params.initial_estimate = spec.initial_estimate();
  switch (spec.convention()) {
    case v1::CONVENTION_UNSPECIFIED:
    case v1::CONVENTION_TEXTBOOK:
      params.convention = KalmanConvention::kTextbook;
      break;
    case v1::CONVENTION_PAPER:
      params.convention = KalmanConvention::kPaper;
      break;
    default:
      return Invalid(field, absl::StrFormat("kalman.convention = %d: not a Convention",
                                            static_cast<int>(spec.convention())));
  }
  if (absl::Status s = ValidateKalmanParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  return params;
}

absl::Status ConvertBSpline(const v1::BSpline& spec, absl::string_view field,
                            ResolvedFilter& out) {
  BSplineParams& params = out.bspline;
  if (spec.has_degree()) params.degree = spec.degree();
  if (spec.has_gap_penalty()) params.gap_penalty = spec.gap_penalty();
  switch (spec.control_case()) {
    case v1::BSpline::kControlPoints:
      params.control_points = spec.control_points();
      break;
    case v1::BSpline::kControlPointsPerSecond: {
      const double per_second = spec.control_points_per_second();
      if (!std::isfinite(per_second) || per_second <= 0.0) {
        return Invalid(field, absl::StrFormat(
            "bspline.control_points_per_second = %g: must be a finite number > 0", per_second));
      }
      out.control_points_per_second = per_second;
      params.control_points = params.degree + 1;  // Validated for now, resolved per clip.
      break;
    }
    case v1::BSpline::CONTROL_NOT_SET:
      return Invalid(field, "bspline.control_points: required (or control_points_per_second)");
  }
  if (spec.derivatives() < 0 || spec.derivatives() > 2) {
    return Invalid(field, absl::StrFormat(
        "bspline.derivatives = %d: must be 0 (none), 1 (velocity) or 2 (and acceleration)",
        spec.derivatives()));
  }
  out.derivatives = spec.derivatives();
  if (absl::Status s = ValidateBSplineParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  if (out.control_points_per_second.has_value()) params.control_points = 0;
  return absl::OkStatus();
}

}  // namespace

absl::string_view ResolvedFilter::name() const {
  switch (kind) {
    case FilterKind::kNone: return "none";
    case FilterKind::kMovingAverage: return "moving_average";
    case FilterKind::kBSpline: return "bspline";
    case FilterKind::kKalman: return "kalman";
  }
  return "none";
}

absl::StatusOr<ResolvedFilter> ResolveFilter(const v1::FilterSpec& spec, FilterUse use,
                                             absl::string_view field) {
  ResolvedFilter out;
  switch (spec.filter_case()) {
    case v1::FilterSpec::FILTER_NOT_SET:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": required (one of none, moving_average, bspline, kalman)"));
    case v1::FilterSpec::kNone:
      out.kind = FilterKind::kNone;
      return out;
    case v1::FilterSpec::kMovingAverage: {
      out.kind = FilterKind::kMovingAverage;
      absl::StatusOr<MovingAverageParams> p = ConvertMovingAverage(spec.moving_average(), use, field);
      if (!p.ok()) return p.status();
      out.moving_average = *p;
      return out;
    }
    case v1::FilterSpec::kKalman: {
      out.kind = FilterKind::kKalman;
      absl::StatusOr<KalmanParams> p = ConvertKalman(spec.kalman(), field);
      if (!p.ok()) return p.status();
      out.kalman = *p;
      return out;
    }
    case v1::FilterSpec::kBspline: {
      if (use == FilterUse::kStreaming) {
        return Invalid(field, "bspline: a B-spline fits whole clips; use SmoothClip, or a causal "
                              "filter (kalman, moving_average, none) here");
      }
      out.kind = FilterKind::kBSpline;
      if (absl::Status s = ConvertBSpline(spec.bspline(), field, out); !s.ok()) return s;
      return out;
    }
  }
  return absl::InvalidArgumentError(absl::StrCat(field, ": unknown filter"));
}

absl::Status ResolveControlPoints(ResolvedFilter& filter, int64_t frames, double frame_rate,
                                  absl::string_view field) {
  if (filter.kind != FilterKind::kBSpline || !filter.control_points_per_second.has_value()) {
    return absl::OkStatus();
  }
  const double seconds = static_cast<double>(frames) / frame_rate;
  const int64_t m = std::llround(*filter.control_points_per_second * seconds);
  filter.bspline.control_points = std::max<int64_t>(m, filter.bspline.degree + 1);
  if (filter.bspline.control_points > frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.bspline.control_points_per_second = %g gives %d control points for the clip's %d "
        "frames (%.3f s): at most one per sample", field, *filter.control_points_per_second,
        filter.bspline.control_points, frames, seconds));
  }
  return absl::OkStatus();
}

}  // namespace smoothd::server
