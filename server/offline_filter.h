// A resolved filter's run over a group of channels, through its descriptor, and the reports
// every filter's run completes the same way: how the gaps were filled, and the gaps themselves
// where the filter did not list them.
#ifndef SMOOTHD_SERVER_OFFLINE_FILTER_H_
#define SMOOTHD_SERVER_OFFLINE_FILTER_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/signal/clip.h"
#include "core/signal/gaps.h"
#include "server/filters/filter.h"

namespace smoothd::server {

// Appends `gaps` to the report, each marked filled (the session clears it where the output is
// NaN).
void AddGaps(const std::vector<Gap>& gaps, v1::ChannelResult& out);

// `prefix` goes before core's errors ("header.filter.").
absl::StatusOr<OfflineResult> RunOffline(const ResolvedFilter& filter, const ClipView& clip,
                                         absl::string_view prefix);

// The same for a fit made as the chunks arrived: its result, once every frame is in.
absl::StatusOr<OfflineResult> FinishAccumulated(const ResolvedFilter& filter,
                                                ClipAccumulator& accumulator,
                                                absl::string_view prefix);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_OFFLINE_FILTER_H_
