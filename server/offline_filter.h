// Runs one resolved filter over a whole clip (a group of channels that share it) and says, per
// channel, what it did: the dispatch from FilterKind to core, and core's per-channel choices
// into ChannelResult fields. No math here.
#ifndef SMOOTHD_SERVER_OFFLINE_FILTER_H_
#define SMOOTHD_SERVER_OFFLINE_FILTER_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/signal/clip.h"
#include "core/spline/bspline_curve.h"
#include "core/spline/bspline_fit.h"
#include "server/filter_spec.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

struct OfflineResult {
  // Exactly one of these holds the output.
  std::optional<BSplineFit> fit;             // The paper's B-spline: one knot vector.
  std::optional<BSplineCurve> curve;         // The P-spline: one knot vector.
  std::vector<BSplineCurve> channel_curves;  // Chosen or robust B-splines: one per channel.
  FrameMatrix output;                        // Every other filter: frames x channels.

  // Per channel: the ChannelResult fields the filter sets (control points, lambda, choices,
  // gaps and how they were filled); the name, filter and metrics are the session's.
  std::vector<v1::ChannelResult> reports;

  // Frames [first, first + count) of the output, or of its derivative (1 or 2, per second;
  // splines only).
  FrameMatrix Rows(int64_t first, int64_t count, double frame_rate, int derivative = 0) const;
};

// `field` prefixes core's errors ("header.filter.").
absl::StatusOr<OfflineResult> RunOffline(const ResolvedFilter& filter, const ClipView& clip,
                                         absl::string_view field);

// The reports of the paper's B-spline (also fitted as chunks arrive, by the session).
std::vector<v1::ChannelResult> ReportsOfFit(const BSplineFit& fit, int64_t control_points);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_OFFLINE_FILTER_H_
