#include "server/offline_filter.h"

#include <string>
#include <utility>

#include "core/signal/gaps.h"
#include "server/filters/registry.h"
#include "server/status.h"

namespace smoothd::server {
namespace {

void CompleteReports(const ResolvedFilter& filter, const ClipView* clip, OfflineResult& result) {
  const std::string gap_fill(FilterOf(filter).gap_fill(filter));
  for (v1::ChannelResult& r : result.reports) r.set_gap_fill(gap_fill);
  if (result.gaps_listed || clip == nullptr) return;
  const std::vector<std::vector<Gap>> gaps = FindGaps(*clip);
  for (size_t c = 0; c < result.reports.size(); ++c) AddGaps(gaps[c], result.reports[c]);
}

}  // namespace

void AddGaps(const std::vector<Gap>& gaps, v1::ChannelResult& out) {
  for (const Gap& gap : gaps) {
    v1::Gap* g = out.add_gaps();
    g->set_first_frame(gap.first);
    g->set_frame_count(gap.count);
    g->set_filled(true);
  }
}

absl::StatusOr<OfflineResult> RunOffline(const ResolvedFilter& filter, const ClipView& clip,
                                         absl::string_view prefix) {
  absl::StatusOr<OfflineResult> result = FilterOf(filter).Run(filter, clip);
  if (!result.ok()) return Prefixed(prefix, result.status());
  result->reports.resize(static_cast<size_t>(clip.channels));
  CompleteReports(filter, &clip, *result);
  return result;
}

absl::StatusOr<OfflineResult> FinishAccumulated(const ResolvedFilter& filter,
                                                ClipAccumulator& accumulator,
                                                absl::string_view prefix) {
  absl::StatusOr<OfflineResult> result = accumulator.Finish();
  if (!result.ok()) return Prefixed(prefix, result.status());
  CompleteReports(filter, nullptr, *result);
  return result;
}

}  // namespace smoothd::server
