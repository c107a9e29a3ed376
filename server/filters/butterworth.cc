// FilterSpec.butterworth: the zero-phase Butterworth low-pass, scipy's filtfilt(butter(...))
// (core/filters/butterworth.h). Offline only.
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

class Butterworth final : public TypedFilter<v1::Butterworth, ButterworthParams> {
 public:
  Butterworth()
      : TypedFilter(v1::FilterSpec::kButterworthFieldNumber,
                    "the zero-phase Butterworth runs backward over whole clips",
                    ButterworthParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "interpolation"; }

  // The cutoff against the Nyquist frequency, once the frame rate is known.
  absl::Status Prepare(ResolvedFilter& filter, const ClipShape& clip) const override {
    return ValidateButterworthParams(Of(filter), clip.frame_rate);
  }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterButterworth(clip, Of(filter)));
  }

 protected:
  // Before the frame rate is known: everything but the cutoff's bound by it.
  absl::Status Validate(const ButterworthParams& params) const override {
    return ValidateButterworthParams(params, kMaxFrameRate);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<ButterworthParams>() {
  static const Butterworth* const filter = new Butterworth;
  return *filter;
}

}  // namespace smoothd::server
