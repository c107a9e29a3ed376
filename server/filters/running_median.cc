// FilterSpec.running_median: the centered running median for spike removal
// (core/filters/running_median.h). Offline only: its window is centered.
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

class RunningMedian final : public TypedFilter<v1::RunningMedian, RunningMedianParams> {
 public:
  RunningMedian()
      : TypedFilter(v1::FilterSpec::kRunningMedianFieldNumber,
                    "the running median's window is centered", RunningMedianParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "window"; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterRunningMedian(clip, Of(filter)));
  }

 protected:
  absl::Status Validate(const RunningMedianParams& params) const override {
    return ValidateRunningMedianParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<RunningMedianParams>() {
  static const RunningMedian* const filter = new RunningMedian;
  return *filter;
}

}  // namespace smoothd::server
