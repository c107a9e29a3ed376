#include "server/rotation_set.h"

#include <cmath>
#include <string>
#include <utility>

#include "proto/core_proto.h"
#include "server/stream_state.h"

namespace smoothd::server {

RotationSet::RotationSet(RotationPlan plan)
    : plan_(std::move(plan)), codec_(plan_.spec), metrics_(plan_.spec) {}

RotationSet RotationSet::Copy() const {
  RotationSet copy(plan_);
  copy.codec_ = codec_;
  copy.metrics_ = metrics_;
  for (const auto& stream : streams_) copy.streams_.push_back(stream->Clone());
  return copy;
}

std::vector<double> RotationSet::Encode(const double* input, int64_t frames) {
  std::vector<double> encoded(static_cast<size_t>(frames * kComponents));
  for (int64_t f = 0; f < frames; ++f) {
    codec_.Encode(input + f * width(), encoded.data() + f * kComponents);
  }
  return encoded;
}

void RotationSet::Decode(const FrameMatrix& filtered, const double* input, int64_t frames,
                         double* out) {
  for (int64_t f = 0; f < frames; ++f) {
    const double* in = input + f * width();
    double* o = out + f * width();
    codec_.Decode(filtered.data() + f * kComponents, in, o);
    metrics_.Add(in, o);
  }
}

void RotationSet::SetStreams(std::vector<std::unique_ptr<ChannelStream>> streams) {
  streams_ = std::move(streams);
}

void RotationSet::Filter(const double* in, double t, double* out) {
  std::array<double, kComponents> components;
  codec_.Encode(in, components.data());
  for (size_t k = 0; k < components.size(); ++k) {
    components[k] = streams_[k]->Filter(components[k], t);
  }
  codec_.Decode(components.data(), in, out);
  metrics_.Add(in, out);
}

v1::RotationResult RotationSet::Result(const ReviewThresholds& thresholds,
                                       const std::vector<std::string>& channel_names) const {
  v1::RotationResult result;
  result.set_name(plan_.name);
  for (int64_t c : plan_.channels) result.add_channels(channel_names[static_cast<size_t>(c)]);
  ToProto(metrics_.Finish(thresholds), *result.mutable_metrics());
  return result;
}

void RotationSet::Save(internal::RotationGroupState& out) const {
  for (const auto& stream : streams_) stream->Save(*out.add_components());
  SaveRotationCodec(codec_.state(), *out.mutable_codec());
  SaveRotationMetrics(metrics_.state(), *out.mutable_metrics());
}

absl::Status RotationSet::Restore(const internal::RotationGroupState& in) {
  if (in.components_size() != static_cast<int>(streams_.size())) {
    return absl::InvalidArgumentError("a rotation group's filters differ");
  }
  std::vector<std::unique_ptr<ChannelStream>> streams;
  for (size_t k = 0; k < streams_.size(); ++k) {
    streams.push_back(streams_[k]->Clone());
    if (absl::Status s = streams.back()->Restore(in.components(static_cast<int>(k))); !s.ok()) {
      return s;
    }
  }
  absl::StatusOr<RotationCodec::State> codec = LoadRotationCodec(in.codec());
  if (!codec.ok()) return codec.status();
  RotationCodec restored_codec(plan_.spec);
  if (absl::Status s = restored_codec.Restore(*codec); !s.ok()) return s;
  absl::StatusOr<RotationMetricsAccumulator::State> metrics = LoadRotationMetrics(in.metrics());
  if (!metrics.ok()) return metrics.status();
  RotationMetricsAccumulator restored_metrics(plan_.spec);
  if (absl::Status s = restored_metrics.Restore(*metrics); !s.ok()) return s;
  streams_ = std::move(streams);
  codec_ = std::move(restored_codec);
  metrics_ = std::move(restored_metrics);
  return absl::OkStatus();
}

}  // namespace smoothd::server
