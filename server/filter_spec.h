// proto FilterSpec -> core parameters, validated, with the field path in every message.
#ifndef SMOOTHD_SERVER_FILTER_SPEC_H_
#define SMOOTHD_SERVER_FILTER_SPEC_H_

#include <cstdint>
#include <optional>
#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "core/bspline_fit.h"
#include "core/kalman.h"
#include "core/moving_average.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

enum class FilterKind { kNone, kMovingAverage, kBSpline, kKalman };

// Where a filter runs: SmoothClip (whole clips) or StreamFilter (causal, sample by sample).
enum class FilterUse { kOffline, kStreaming };

struct ResolvedFilter {
  FilterKind kind = FilterKind::kNone;
  MovingAverageParams moving_average;
  KalmanParams kalman;
  BSplineParams bspline;  // control_points is 0 until ResolveControlPoints when per second.
  std::optional<double> control_points_per_second;
  int derivatives = 0;  // B-spline: 0, 1 or 2.

  // "none", "moving_average", "bspline", "kalman": the FilterSpec field name.
  absl::string_view name() const;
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
