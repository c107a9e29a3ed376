// FilterSpec.one_euro: the 1-euro filter (Casiez, Roussel & Vogel 2012), offline and in streams
// (core/filters/one_euro.h). It needs the frame rate.
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

struct OneEuroCodec {
  static void Save(const OneEuroFilter::State& e, internal::ChannelState& out) {
    internal::OneEuroState* state = out.mutable_one_euro();
    state->set_value(e.value);
    state->set_derivative(e.derivative);
    state->set_frequency(e.frequency);
    state->set_last_time(e.last_time);
    state->set_started(e.started);
    state->set_has_time(e.has_time);
  }
  static std::optional<OneEuroFilter::State> Load(const internal::ChannelState& in) {
    if (!in.has_one_euro()) return std::nullopt;
    const internal::OneEuroState& e = in.one_euro();
    return OneEuroFilter::State{e.value(),     e.derivative(), e.frequency(),
                                e.last_time(), e.started(),    e.has_time()};
  }
};

class OneEuro final : public TypedFilter<v1::OneEuro, OneEuroParams> {
 public:
  OneEuro() : TypedFilter(v1::FilterSpec::kOneEuroFieldNumber, "", OneEuroParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "hold"; }
  bool needs_frame_rate(const ResolvedFilter&) const override { return true; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterOneEuro(clip, Of(filter)));
  }

  bool runs_causally(const ResolvedFilter&) const override { return true; }

  absl::StatusOr<std::unique_ptr<ChannelStream>> Stream(const ResolvedFilter& filter,
                                                        double frame_rate) const override {
    return MakeStream<OneEuroCodec>(OneEuroFilter::Create(Of(filter), frame_rate));
  }

 protected:
  absl::Status Validate(const OneEuroParams& params) const override {
    return ValidateOneEuroParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<OneEuroParams>() {
  static const OneEuro* const filter = new OneEuro;
  return *filter;
}

}  // namespace smoothd::server
