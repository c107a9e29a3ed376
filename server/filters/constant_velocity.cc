// FilterSpec.constant_velocity: the constant-velocity Kalman filter; offline followed by its
// Rauch-Tung-Striebel smoother unless forward_only, in streams forward only
// (core/filters/kalman_cv.h). It needs the frame rate.
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

struct ConstantVelocityCodec {
  static void Save(const ConstantVelocityKalman::State& k, internal::ChannelState& out) {
    internal::ConstantVelocityState* state = out.mutable_constant_velocity();
    state->set_position(k.position);
    state->set_velocity(k.velocity);
    state->set_position_variance(k.position_variance);
    state->set_covariance(k.covariance);
    state->set_velocity_variance(k.velocity_variance);
    state->set_frames_since_first(k.frames_since_first);
    state->set_started(k.started);
    state->set_velocity_known(k.velocity_known);
  }
  static std::optional<ConstantVelocityKalman::State> Load(const internal::ChannelState& in) {
    if (!in.has_constant_velocity()) return std::nullopt;
    const internal::ConstantVelocityState& k = in.constant_velocity();
    return ConstantVelocityKalman::State{
        k.position(),          k.velocity(),           k.position_variance(), k.covariance(),
        k.velocity_variance(), k.frames_since_first(), k.started(),           k.velocity_known()};
  }
};

class ConstantVelocity final
    : public TypedFilter<v1::ConstantVelocityKalman, ConstantVelocityParams> {
 public:
  ConstantVelocity()
      : TypedFilter(v1::FilterSpec::kConstantVelocityFieldNumber, "",
                    ConstantVelocityParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter& filter) const override {
    return Of(filter).forward_only ? "prediction" : "smoother";
  }
  bool needs_frame_rate(const ResolvedFilter&) const override { return true; }
  // Measured (bench/capacity.py, docs/operations.md): 48.7 bytes a sample with the input, the
  // smoothing pass back from the clip's end keeping every frame's state.
  int64_t working_bytes_per_sample(const ResolvedFilter&, bool) const override { return 48; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    if (Of(filter).forward_only) return FramesResult(FilterConstantVelocity(clip, Of(filter)));
    absl::StatusOr<ConstantVelocityFit> fit = FitConstantVelocity(clip, Of(filter));
    if (!fit.ok()) return fit.status();
    return FramesResult(std::move(fit->position));
  }

  // Forward only, the clip is filtered as a stream is; else smoothed back from its end.
  bool runs_causally(const ResolvedFilter& filter) const override {
    return Of(filter).forward_only;
  }

  absl::StatusOr<std::unique_ptr<ChannelStream>> Stream(const ResolvedFilter& filter,
                                                        double frame_rate) const override {
    return MakeStream<ConstantVelocityCodec>(
        ConstantVelocityKalman::Create(Of(filter), frame_rate));
  }

 protected:
  // A stream is the causal filter: forward only, and a request that says so is refused (there
  // is nothing to choose).
  absl::Status Adjust(const v1::ConstantVelocityKalman& spec, FilterUse use,
                      ConstantVelocityParams& params) const override {
    if (use != FilterUse::kStreaming) return absl::OkStatus();
    if (spec.forward_only()) {
      return absl::InvalidArgumentError(
          "constant_velocity.forward_only: streams are always forward only; leave it unset");
    }
    params.forward_only = true;
    return absl::OkStatus();
  }
  absl::Status Validate(const ConstantVelocityParams& params) const override {
    return ValidateConstantVelocityParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<ConstantVelocityParams>() {
  static const ConstantVelocity* const filter = new ConstantVelocity;
  return *filter;
}

}  // namespace smoothd::server
