// FilterSpec.savitzky_golay: Savitzky-Golay smoothing, scipy's savgol_filter(mode='interp')
// (core/filters/savitzky_golay.h). Offline only: its window is centered.
#include <cstdint>
#include <limits>

#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

class SavitzkyGolay final : public TypedFilter<v1::SavitzkyGolay, SavitzkyGolayParams> {
 public:
  SavitzkyGolay()
      : TypedFilter(v1::FilterSpec::kSavitzkyGolayFieldNumber,
                    "Savitzky-Golay's window is centered", SavitzkyGolayParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "interpolation"; }

  // The window against the clip's length, once it is known.
  absl::Status Prepare(ResolvedFilter& filter, const ClipShape& clip) const override {
    if (clip.frames == 0) return absl::OkStatus();
    return ValidateSavitzkyGolayParams(Of(filter), clip.frames);
  }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterSavitzkyGolay(clip, Of(filter)));
  }

 protected:
  // Before the clip's length is known: everything but the window's bound by it.
  absl::Status Validate(const SavitzkyGolayParams& params) const override {
    return ValidateSavitzkyGolayParams(params, std::numeric_limits<int64_t>::max());
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<SavitzkyGolayParams>() {
  static const SavitzkyGolay* const filter = new SavitzkyGolay;
  return *filter;
}

}  // namespace smoothd::server
