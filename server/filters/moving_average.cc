// FilterSpec.moving_average: the paper's moving average (Section 2.1), offline with a centered or
// trailing window, in a stream with a trailing one (core/filters/moving_average.h).
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

struct MovingAverageCodec {
  static void Save(const TrailingMovingAverage::State& m, internal::ChannelState& out) {
    internal::MovingAverageState* state = out.mutable_moving_average();
    state->mutable_ring()->Add(m.ring.begin(), m.ring.end());
    state->set_next(m.next);
    state->set_sum(m.sum);
    state->set_compensation(m.compensation);
  }
  static std::optional<TrailingMovingAverage::State> Load(const internal::ChannelState& in) {
    if (!in.has_moving_average()) return std::nullopt;
    const internal::MovingAverageState& m = in.moving_average();
    TrailingMovingAverage::State s;
    s.ring.assign(m.ring().begin(), m.ring().end());
    s.next = m.next();
    s.sum = m.sum();
    s.compensation = m.compensation();
    return s;
  }
};

class MovingAverageFilter final : public TypedFilter<v1::MovingAverage, MovingAverageParams> {
 public:
  MovingAverageFilter()
      : TypedFilter(v1::FilterSpec::kMovingAverageFieldNumber, "", MovingAverageParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "window"; }

  // Checked here too, for a clip answered as it arrives (runs_causally), which Run never sees.
  absl::Status Prepare(ResolvedFilter& filter, const ClipShape& clip) const override {
    return clip.frames > 0 ? CheckMovingAverageWindow(Of(filter), clip.frames) : absl::OkStatus();
  }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterMovingAverage(clip, Of(filter)));
  }

  // A trailing textbook window is a stream's; a centered or the paper's in-place one is not.
  bool runs_causally(const ResolvedFilter& filter) const override {
    return Of(filter).type == MovingAverageWindow::kTrailing &&
           Of(filter).convention == MovingAverageConvention::kTextbook;
  }

  absl::StatusOr<std::unique_ptr<ChannelStream>> Stream(const ResolvedFilter& filter,
                                                        double /*frame_rate*/) const override {
    return MakeStream<MovingAverageCodec>(TrailingMovingAverage::Create(Of(filter).window));
  }

 protected:
  // A stream's window is causal: trailing unless the request says otherwise (and then refused).
  MovingAverageParams Defaults(FilterUse use) const override {
    MovingAverageParams params;
    if (use == FilterUse::kStreaming) params.type = MovingAverageWindow::kTrailing;
    return params;
  }
  absl::Status Adjust(const v1::MovingAverage& spec, FilterUse use,
                      MovingAverageParams& /*params*/) const override {
    if (use != FilterUse::kStreaming) return absl::OkStatus();
    if (spec.type() == v1::WINDOW_TYPE_CENTERED) {
      return absl::InvalidArgumentError(
          "moving_average.type = WINDOW_TYPE_CENTERED: a stream needs a causal window, "
          "WINDOW_TYPE_TRAILING");
    }
    if (spec.convention() == v1::CONVENTION_PAPER) {
      return absl::InvalidArgumentError(
          "moving_average.convention = CONVENTION_PAPER: the paper's in-place average is offline "
          "only; a stream uses CONVENTION_TEXTBOOK");
    }
    return absl::OkStatus();
  }
  absl::Status Validate(const MovingAverageParams& params) const override {
    return ValidateMovingAverageParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<MovingAverageParams>() {
  static const MovingAverageFilter* const filter = new MovingAverageFilter;
  return *filter;
}

}  // namespace smoothd::server
