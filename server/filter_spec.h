// proto FilterSpec -> core parameters, validated, with the field path in every message.
#ifndef SMOOTHD_SERVER_FILTER_SPEC_H_
#define SMOOTHD_SERVER_FILTER_SPEC_H_

#include <cstdint>
#include <optional>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "core/filters/butterworth.h"
#include "core/filters/kalman.h"
#include "core/filters/kalman_cv.h"
#include "core/filters/moving_average.h"
#include "core/filters/one_euro.h"
#include "core/filters/savitzky_golay.h"
#include "core/penalized/lambda_search.h"
#include "core/penalized/pspline.h"
#include "core/penalized/whittaker.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

// One per FilterSpec field.
enum class FilterKind {
  kNone,
  kMovingAverage,
  kBSpline,
  kKalman,
  kPSpline,
  kWhittaker,
  kButterworth,
  kSavitzkyGolay,
  kOneEuro,
  kConstantVelocity,
};

// Where a filter runs: SmoothClip (whole clips) or StreamFilter (causal, sample by sample).
enum class FilterUse { kOffline, kStreaming };

struct ResolvedFilter {
  FilterKind kind = FilterKind::kNone;
  MovingAverageParams moving_average;
  KalmanParams kalman;
  BSplineParams bspline;  // control_points is 0 until ResolveControlPoints when per second.
  std::optional<double> control_points_per_second;
  std::optional<AutoControlPointsParams> auto_control_points;  // B-spline: m chosen per channel.
  std::optional<RobustParams> robust;                          // B-spline: IRLS.
  int derivatives = 0;                                         // B-spline, P-spline: 0, 1 or 2.
  PSplineParams pspline;
  WhittakerParams whittaker;
  ButterworthParams butterworth;
  SavitzkyGolayParams savitzky_golay;
  OneEuroParams one_euro;
  ConstantVelocityParams constant_velocity;
  bool forward_only = false;  // constant_velocity offline: no RTS smoother.

  // The FilterSpec field name: "none", "moving_average", "bspline", ...
  absl::string_view name() const;

  // Whether the filter needs the clip's frame rate to mean anything in a stream.
  bool needs_frame_rate() const;

  // How the filter treats a missing sample: ChannelResult.gap_fill.
  absl::string_view gap_fill() const;
};

// Converts and validates `spec`; `field` is its path in the request ("header.filter"), used
// as the prefix of every error message.
absl::StatusOr<ResolvedFilter> ResolveFilter(const v1::FilterSpec& spec, FilterUse use,
                                             absl::string_view field);

// Sets bspline.control_points from control_points_per_second and the clip's length
// (frames / frame_rate seconds), rounded, at least degree + 1. A no-op for absolute counts.
absl::Status ResolveControlPoints(ResolvedFilter& filter, int64_t frames, double frame_rate,
                                  absl::string_view field);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_FILTER_SPEC_H_
