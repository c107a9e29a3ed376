// FilterSpec.kalman: the paper's scalar Kalman filter (Section 2.3), offline and in streams
// (core/filters/kalman.h).
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

struct KalmanCodec {
  static void Save(const ScalarKalman::State& k, internal::ChannelState& out) {
    internal::KalmanState* state = out.mutable_kalman();
    state->set_estimate(k.estimate);
    state->set_estimate_error(k.estimate_error);
    state->set_gain(k.gain);
    state->set_started(k.started);
  }
  static std::optional<ScalarKalman::State> Load(const internal::ChannelState& in) {
    if (!in.has_kalman()) return std::nullopt;
    const internal::KalmanState& k = in.kalman();
    return ScalarKalman::State{k.estimate(), k.estimate_error(), k.gain(), k.started()};
  }
};

class KalmanFilter final : public TypedFilter<v1::Kalman, KalmanParams> {
 public:
  KalmanFilter() : TypedFilter(v1::FilterSpec::kKalmanFieldNumber, "", KalmanParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "prediction"; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    return FramesResult(FilterKalman(clip, Of(filter)));
  }

  bool runs_causally(const ResolvedFilter&) const override { return true; }

  absl::StatusOr<std::unique_ptr<ChannelStream>> Stream(const ResolvedFilter& filter,
                                                        double /*frame_rate*/) const override {
    return MakeStream<KalmanCodec>(ScalarKalman::Create(Of(filter)));
  }

 protected:
  absl::Status Validate(const KalmanParams& params) const override {
    return ValidateKalmanParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<KalmanParams>() {
  static const KalmanFilter* const filter = new KalmanFilter;
  return *filter;
}

}  // namespace smoothd::server
