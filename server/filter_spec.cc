#include "server/filter_spec.h"
#include "absl/strings/string_view.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/status.h"

namespace smoothd::server {
namespace {

absl::Status Invalid(absl::string_view field, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(field, ".", what));
}

absl::Status OfflineOnly(absl::string_view field, absl::string_view filter, absl::string_view why) {
  return Invalid(field, absl::StrCat(filter, ": ", why,
                                     "; use SmoothClip, or a causal filter "
                                     "(kalman, constant_velocity, one_euro, moving_average, none) "
                                     "here"));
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
        return Invalid(field,
                       "moving_average.type = WINDOW_TYPE_CENTERED: a stream needs a "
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
        return Invalid(field,
                       "moving_average.convention = CONVENTION_PAPER: the paper's in-place "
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

absl::Status CheckDerivatives(int derivatives, absl::string_view field, absl::string_view name) {
  if (derivatives < 0 || derivatives > 2) {
    return Invalid(
        field, absl::StrFormat(
                   "%s.derivatives = %d: must be 0 (none), 1 (velocity) or 2 (and acceleration)",
                   name, derivatives));
  }
  return absl::OkStatus();
}

absl::StatusOr<AutoControlPointsParams> ConvertAutoControlPoints(const v1::AutoControlPoints& spec,
                                                                 absl::string_view field) {
  AutoControlPointsParams params;
  switch (spec.criterion()) {
    case v1::CONTROL_POINT_CRITERION_UNSPECIFIED:
    case v1::CONTROL_POINT_CRITERION_GCV:
      params.criterion = ControlPointCriterion::kGcv;
      break;
    case v1::CONTROL_POINT_CRITERION_SM1_BAND:
      params.criterion = ControlPointCriterion::kSm1Band;
      break;
    default:
      return Invalid(
          field,
          absl::StrFormat("bspline.auto_control_points.criterion = %d: not a ControlPointCriterion",
                          static_cast<int>(spec.criterion())));
  }
  if (spec.has_min_pct_sm1()) params.min_pct_sm1 = spec.min_pct_sm1();
  if (spec.has_max_pct_sm1()) params.max_pct_sm1 = spec.max_pct_sm1();
  params.min_control_points = spec.min_control_points();
  params.max_control_points = spec.max_control_points();
  if (absl::Status s = ValidateAutoControlPointsParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, ".bspline."), s);
  }
  return params;
}

absl::StatusOr<RobustParams> ConvertRobust(const v1::Robust& spec, absl::string_view field) {
  RobustParams params;
  switch (spec.loss()) {
    case v1::ROBUST_LOSS_UNSPECIFIED:
    case v1::ROBUST_LOSS_HUBER:
      params.loss = RobustLoss::kHuber;
      break;
    case v1::ROBUST_LOSS_TUKEY:
      params.loss = RobustLoss::kTukey;
      break;
    default:
      return Invalid(field, absl::StrFormat("bspline.robust.loss = %d: not a RobustLoss",
                                            static_cast<int>(spec.loss())));
  }
  if (spec.has_tuning()) params.tuning = spec.tuning();
  if (spec.has_max_iterations()) params.max_iterations = spec.max_iterations();
  if (absl::Status s = ValidateRobustParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, ".bspline."), s);
  }
  return params;
}

absl::Status ConvertBSpline(const v1::BSpline& spec, absl::string_view field, ResolvedFilter& out) {
  BSplineParams& params = out.bspline;
  if (spec.has_degree()) params.degree = spec.degree();
  if (spec.has_gap_penalty()) params.gap_penalty = spec.gap_penalty();
  if (spec.has_gap_curvature_weight()) params.gap_curvature_weight = spec.gap_curvature_weight();
  switch (spec.control_case()) {
    case v1::BSpline::kControlPoints:
      params.control_points = spec.control_points();
      break;
    case v1::BSpline::kControlPointsPerSecond: {
      const double per_second = spec.control_points_per_second();
      if (!std::isfinite(per_second) || per_second <= 0.0) {
        return Invalid(
            field,
            absl::StrFormat("bspline.control_points_per_second = %g: must be a finite number > 0",
                            per_second));
      }
      out.control_points_per_second = per_second;
      params.control_points = params.degree + 1;  // Validated for now, resolved per clip.
      break;
    }
    case v1::BSpline::kAutoControlPoints: {
      absl::StatusOr<AutoControlPointsParams> a =
          ConvertAutoControlPoints(spec.auto_control_points(), field);
      if (!a.ok()) return a.status();
      out.auto_control_points = *a;
      params.control_points = params.degree + 1;  // Validated for now, chosen per channel.
      break;
    }
    case v1::BSpline::CONTROL_NOT_SET:
      return Invalid(field,
                     "bspline.control_points: required (or control_points_per_second, "
                     "or auto_control_points)");
  }
  if (spec.has_robust()) {
    if (out.auto_control_points.has_value()) {
      return Invalid(field,
                     "bspline.robust: needs control_points or control_points_per_second, "
                     "not auto_control_points");
    }
    absl::StatusOr<RobustParams> r = ConvertRobust(spec.robust(), field);
    if (!r.ok()) return r.status();
    out.robust = *r;
  }
  if (absl::Status s = CheckDerivatives(spec.derivatives(), field, "bspline"); !s.ok()) return s;
  out.derivatives = spec.derivatives();
  if (absl::Status s = ValidateBSplineParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  if (out.control_points_per_second.has_value()) params.control_points = 0;
  return absl::OkStatus();
}

absl::StatusOr<LambdaCriterion> ConvertCriterion(v1::LambdaCriterion criterion,
                                                 absl::string_view field) {
  switch (criterion) {
    case v1::LAMBDA_CRITERION_UNSPECIFIED:
    case v1::LAMBDA_CRITERION_GCV:
      return LambdaCriterion::kGcv;
    case v1::LAMBDA_CRITERION_LEAVE_ONE_OUT:
      return LambdaCriterion::kLeaveOneOut;
    default:
      return Invalid(field, absl::StrFormat("criterion = %d: not a LambdaCriterion",
                                            static_cast<int>(criterion)));
  }
}

absl::Status ConvertPSpline(const v1::PSpline& spec, absl::string_view field, ResolvedFilter& out) {
  PSplineParams& params = out.pspline;
  if (spec.has_degree()) params.degree = spec.degree();
  params.control_points = spec.control_points();
  if (spec.has_penalty_order()) params.penalty_order = spec.penalty_order();
  if (spec.has_lambda()) params.lambda = spec.lambda();
  absl::StatusOr<LambdaCriterion> c =
      ConvertCriterion(spec.criterion(), absl::StrCat(field, ".pspline"));
  if (!c.ok()) return c.status();
  params.criterion = *c;
  if (absl::Status s = CheckDerivatives(spec.derivatives(), field, "pspline"); !s.ok()) return s;
  out.derivatives = spec.derivatives();
  if (absl::Status s = ValidatePSplineParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  return absl::OkStatus();
}

absl::Status ConvertWhittaker(const v1::Whittaker& spec, absl::string_view field,
                              WhittakerParams& params) {
  if (spec.has_order()) params.order = spec.order();
  if (spec.has_lambda()) params.lambda = spec.lambda();
  absl::StatusOr<LambdaCriterion> c =
      ConvertCriterion(spec.criterion(), absl::StrCat(field, ".whittaker"));
  if (!c.ok()) return c.status();
  params.criterion = *c;
  if (absl::Status s = ValidateWhittakerParams(params); !s.ok()) {
    return Prefixed(absl::StrCat(field, "."), s);
  }
  return absl::OkStatus();
}

}  // namespace

absl::string_view ResolvedFilter::name() const {
  switch (kind) {
    case FilterKind::kNone:
      return "none";
    case FilterKind::kMovingAverage:
      return "moving_average";
    case FilterKind::kBSpline:
      return "bspline";
    case FilterKind::kKalman:
      return "kalman";
    case FilterKind::kPSpline:
      return "pspline";
    case FilterKind::kWhittaker:
      return "whittaker";
    case FilterKind::kButterworth:
      return "butterworth";
    case FilterKind::kSavitzkyGolay:
      return "savitzky_golay";
    case FilterKind::kOneEuro:
      return "one_euro";
    case FilterKind::kConstantVelocity:
      return "constant_velocity";
  }
  return "none";
}

absl::string_view ResolvedFilter::gap_fill() const {
  switch (kind) {
    case FilterKind::kNone:
      return "none";
    case FilterKind::kMovingAverage:
      return "window";
    case FilterKind::kBSpline:
    case FilterKind::kPSpline:
      return "spline";
    case FilterKind::kKalman:
      return "prediction";
    case FilterKind::kWhittaker:
      return "penalty";
    case FilterKind::kButterworth:
    case FilterKind::kSavitzkyGolay:
      return "interpolation";
    case FilterKind::kOneEuro:
      return "hold";
    case FilterKind::kConstantVelocity:
      return forward_only ? "prediction" : "smoother";
  }
  return "none";
}

bool ResolvedFilter::needs_frame_rate() const {
  return kind == FilterKind::kOneEuro || kind == FilterKind::kConstantVelocity;
}

absl::StatusOr<ResolvedFilter> ResolveFilter(const v1::FilterSpec& spec, FilterUse use,
                                             absl::string_view field) {
  ResolvedFilter out;
  switch (spec.filter_case()) {
    case v1::FilterSpec::FILTER_NOT_SET:
      return absl::InvalidArgumentError(absl::StrCat(
          field,
          ": required (one of none, moving_average, bspline, kalman, pspline, whittaker, "
          "butterworth, savitzky_golay, one_euro, constant_velocity)"));
    case v1::FilterSpec::kNone:
      out.kind = FilterKind::kNone;
      return out;
    case v1::FilterSpec::kMovingAverage: {
      out.kind = FilterKind::kMovingAverage;
      absl::StatusOr<MovingAverageParams> p =
          ConvertMovingAverage(spec.moving_average(), use, field);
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
        return OfflineOnly(field, "bspline", "a B-spline fits whole clips");
      }
      out.kind = FilterKind::kBSpline;
      if (absl::Status s = ConvertBSpline(spec.bspline(), field, out); !s.ok()) return s;
      return out;
    }
    case v1::FilterSpec::kPspline:
      if (use == FilterUse::kStreaming)
        return OfflineOnly(field, "pspline", "a P-spline fits whole clips");
      out.kind = FilterKind::kPSpline;
      if (absl::Status s = ConvertPSpline(spec.pspline(), field, out); !s.ok()) return s;
      return out;
    case v1::FilterSpec::kWhittaker:
      if (use == FilterUse::kStreaming) {
        return OfflineOnly(field, "whittaker", "the Whittaker smoother solves for whole clips");
      }
      out.kind = FilterKind::kWhittaker;
      if (absl::Status s = ConvertWhittaker(spec.whittaker(), field, out.whittaker); !s.ok()) {
        return s;
      }
      return out;
    case v1::FilterSpec::kButterworth: {
      if (use == FilterUse::kStreaming) {
        return OfflineOnly(field, "butterworth",
                           "the zero-phase Butterworth runs backward over whole clips");
      }
      out.kind = FilterKind::kButterworth;
      const v1::Butterworth& b = spec.butterworth();
      if (b.has_order()) out.butterworth.order = b.order();
      if (b.has_cutoff_hz()) out.butterworth.cutoff_hz = b.cutoff_hz();
      // Against the Nyquist frequency once the frame rate is known; here the rest.
      if (absl::Status s = ValidateButterworthParams(out.butterworth, kMaxFrameRate); !s.ok()) {
        return Prefixed(absl::StrCat(field, "."), s);
      }
      return out;
    }
    case v1::FilterSpec::kSavitzkyGolay: {
      if (use == FilterUse::kStreaming) {
        return OfflineOnly(field, "savitzky_golay", "Savitzky-Golay's window is centered");
      }
      out.kind = FilterKind::kSavitzkyGolay;
      const v1::SavitzkyGolay& g = spec.savitzky_golay();
      if (g.has_window()) out.savitzky_golay.window = g.window();
      if (g.has_polyorder()) out.savitzky_golay.polyorder = g.polyorder();
      // Against the clip's length once it is known; here the rest.
      if (absl::Status s =
              ValidateSavitzkyGolayParams(out.savitzky_golay, std::numeric_limits<int64_t>::max());
          !s.ok()) {
        return Prefixed(absl::StrCat(field, "."), s);
      }
      return out;
    }
    case v1::FilterSpec::kOneEuro: {
      out.kind = FilterKind::kOneEuro;
      const v1::OneEuro& e = spec.one_euro();
      if (e.has_min_cutoff()) out.one_euro.min_cutoff = e.min_cutoff();
      if (e.has_beta()) out.one_euro.beta = e.beta();
      if (e.has_d_cutoff()) out.one_euro.d_cutoff = e.d_cutoff();
      if (absl::Status s = ValidateOneEuroParams(out.one_euro); !s.ok()) {
        return Prefixed(absl::StrCat(field, "."), s);
      }
      return out;
    }
    case v1::FilterSpec::kConstantVelocity: {
      out.kind = FilterKind::kConstantVelocity;
      const v1::ConstantVelocityKalman& k = spec.constant_velocity();
      if (k.has_measurement_noise())
        out.constant_velocity.measurement_noise = k.measurement_noise();
      if (k.has_process_noise()) out.constant_velocity.process_noise = k.process_noise();
      if (k.forward_only() && use == FilterUse::kStreaming) {
        return Invalid(field,
                       "constant_velocity.forward_only: streams are always forward only; "
                       "leave it unset");
      }
      out.forward_only = k.forward_only() || use == FilterUse::kStreaming;
      if (absl::Status s = ValidateConstantVelocityParams(out.constant_velocity); !s.ok()) {
        return Prefixed(absl::StrCat(field, "."), s);
      }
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
        "frames (%.3f s): at most one per sample",
        field, *filter.control_points_per_second, filter.bspline.control_points, frames, seconds));
  }
  return absl::OkStatus();
}

}  // namespace smoothd::server
