// The filter flags shared by smooth, stream and batch: --filter and its parameters, and
// --channels / --per-channel, turned into the request's FilterSpec and ChannelOverrides.
#ifndef SMOOTHD_CLIENT_FILTER_FLAGS_H_
#define SMOOTHD_CLIENT_FILTER_FLAGS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/args.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

// --filter, --degree, --control-points, --control-points-per-second, --derivatives,
// --window, --window-type, --convention, --measurement-error, --initial-estimate-error,
// --process-noise, --adaptive-process-noise, --channels, --per-channel, --review-threshold.
// `default_filter` is "bspline" offline and "kalman" for streams.
std::vector<FlagSpec> FilterFlags(const std::string& default_filter);

struct FilterChoice {
  v1::FilterSpec filter;                       // For every channel not overridden.
  std::vector<v1::ChannelOverride> overrides;  // From --channels and --per-channel.
  bool has_review_threshold = false;
  double review_threshold = 30.0;
};

// Builds the spec from the flags. --channels A,B smooths only those channels (the others get
// `none`). --per-channel SELECTOR=FILTER[:key=value,...] (repeatable) gives other settings to
// a channel name or to a kind (kind:rotation, kind:position, kind:other), e.g.
//   --per-channel kind:position=bspline:control-points=200 --per-channel root.RZ=kalman
// where keys are the flag names above without dashes' prefix ("control-points", "window").
absl::StatusOr<FilterChoice> FilterFromFlags(const Args& args);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FILTER_FLAGS_H_
