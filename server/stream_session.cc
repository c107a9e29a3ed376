#include "server/stream_session.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "proto/wire_samples.h"
#include "proto/core_proto.h"
#include "server/rotation_plan.h"
#include "server/status.h"
#include "server/stream_state.h"
#include "smoothd/internal/stream_state.pb.h"

namespace smoothd::server {

absl::Status StreamSession::OnRequest(const v1::StreamFilterRequest& request,
                                      v1::StreamFilterResponse& response, bool& answered) {
  answered = false;
  switch (request.message_case()) {
    case v1::StreamFilterRequest::kConfig:
      if (configured_) {
        return absl::FailedPreconditionError(
            "config: sent again; a stream is configured once, by its first request");
      }
      return OnConfig(request.config());
    case v1::StreamFilterRequest::kFrames: {
      if (!configured_) {
        return absl::FailedPreconditionError(absl::StrFormat(
            "frames (sequence %d): sent before the config; the first request must configure "
            "the stream",
            request.frames().sequence()));
      }
      absl::Status s = OnFrames(request.frames(), *response.mutable_frames());
      answered = s.ok();
      return s;
    }
    case v1::StreamFilterRequest::MESSAGE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(absl::StrFormat("request %d: empty; set config or frames",
                                                    requests_ + (configured_ ? 1 : 0)));
}

absl::Status StreamSession::OnConfig(const v1::StreamConfig& config) {
  if (config.frame_rate() < 0.0 || !std::isfinite(config.frame_rate())) {
    return absl::InvalidArgumentError(
        absl::StrFormat("config.frame_rate = %g: must be a finite number >= 0 (0 = not known)",
                        config.frame_rate()));
  }
  if (absl::Status s =
          wire::CheckResponseEncoding(config.response_encoding(), "config.response_encoding");
      !s.ok()) {
    return s;
  }
  if (config.has_review_max_pct_sm1() && !std::isfinite(config.review_max_pct_sm1())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "config.review_max_pct_sm1 = %g: must be finite", config.review_max_pct_sm1()));
  }
  absl::StatusOr<ChannelPlan> plan =
      PlanChannels(config.channels(), config.filter(), config.overrides(), FilterUse::kStreaming,
                   limits_.max_channels, "config");
  if (!plan.ok()) return plan.status();
  absl::StatusOr<std::vector<RotationPlan>> rotations =
      PlanRotations(config.rotation_groups(), config.channels(), *plan, "config");
  if (!rotations.ok()) return rotations.status();
  const size_t channels = static_cast<size_t>(config.channels_size());
  rotation_of_.assign(channels, -1);
  for (RotationPlan& rotation : *rotations) {
    for (int64_t c : rotation.channels) {
      rotation_of_[static_cast<size_t>(c)] = static_cast<int64_t>(rotations_.size());
    }
    rotations_.emplace_back(std::move(rotation));
  }
  streams_.resize(channels);
  filter_names_.resize(channels);
  gap_fill_.resize(channels);
  gaps_.resize(channels);
  std::vector<std::string> group_names;
  for (const ChannelGroup& group : plan->groups) {
    const Filter& filter = FilterOf(group.filter);
    const std::string name(filter.name());
    if (std::find(group_names.begin(), group_names.end(), name) == group_names.end()) {
      group_names.push_back(name);
    }
    for (int64_t c : group.channels) {
      if (filter.needs_frame_rate(group.filter) && config.frame_rate() == 0.0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "config.frame_rate = 0: the %s filter of channel \"%s\" needs the frame rate "
            "(frames per second, > 0)",
            name, config.channels(static_cast<int>(c)).name()));
      }
      absl::StatusOr<std::unique_ptr<ChannelStream>> stream =
          filter.Stream(group.filter, config.frame_rate());
      if (!stream.ok()) return Prefixed(absl::StrCat(group.field, "."), stream.status());
      streams_[static_cast<size_t>(c)] = *std::move(stream);
      filter_names_[static_cast<size_t>(c)] = name;
      gap_fill_[static_cast<size_t>(c)] = std::string(filter.gap_fill(group.filter));
    }
    if (group.rotation >= 0) {  // Its 4 component filters (its channels' stay unused).
      std::vector<std::unique_ptr<ChannelStream>> components;
      for (int64_t k = 0; k < RotationSet::kComponents; ++k) {
        absl::StatusOr<std::unique_ptr<ChannelStream>> stream =
            filter.Stream(group.filter, config.frame_rate());
        if (!stream.ok()) return Prefixed(absl::StrCat(group.field, "."), stream.status());
        components.push_back(*std::move(stream));
      }
      rotations_[static_cast<size_t>(group.rotation)].SetStreams(std::move(components));
    }
  }
  for (const v1::Channel& channel : config.channels()) {
    names_.push_back(channel.name());
    const bool unwrap =
        !config.raw_rotations() && channel.kind() == v1::CHANNEL_KIND_ROTATION_DEGREES;
    angles_.push_back(unwrap ? std::optional<AngleUnwrapper>(AngleUnwrapper()) : std::nullopt);
  }
  frame_rate_ = config.frame_rate();
  response_encoding_ = config.response_encoding();
  metrics_.resize(channels);
  thresholds_.max_pct_sm1 = config.has_review_max_pct_sm1() ? config.review_max_pct_sm1()
                                                            : ReviewThresholds{}.max_pct_sm1;
  filters_ = absl::StrJoin(group_names, "+");
  if (config.resume_every() < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("config.resume_every = %d: must be >= 0 frames (0 = no resume tokens)",
                        config.resume_every()));
  }
  resume_every_ = config.resume_every();
  fingerprint_ = ConfigFingerprint(config);
  if (!config.resume_token().empty()) {
    if (absl::Status s = Resume(config.resume_token()); !s.ok()) return s;
  }
  configured_ = true;
  return absl::OkStatus();
}

std::string StreamSession::ResumeToken() const {
  internal::StreamState state;
  state.set_version(kStreamStateVersion);
  state.set_config_fingerprint(fingerprint_);
  state.set_frames(frames_);
  state.set_requests(requests_);
  for (size_t c = 0; c < names_.size(); ++c) {
    internal::ChannelState* channel = state.add_channels();
    streams_[c]->Save(*channel);
    if (angles_[c].has_value()) SaveAngles(angles_[c]->state(), *channel->mutable_angles());
    SaveGaps(gaps_[c], *channel->mutable_gaps());
    SaveMetrics(metrics_[c].state(), *channel->mutable_metrics());
  }
  for (const RotationSet& rotation : rotations_) rotation.Save(*state.add_rotations());
  return state.SerializeAsString();
}

absl::Status StreamSession::Resume(const std::string& token) {
  auto invalid = [](absl::string_view why) {
    return absl::InvalidArgumentError(absl::StrCat("config.resume_token: ", why));
  };
  internal::StreamState state;
  if (!state.ParseFromString(token)) return invalid("not a resume token");
  if (state.version() != kStreamStateVersion) {
    return invalid(absl::StrFormat("version %d, this server reads version %d", state.version(),
                                   kStreamStateVersion));
  }
  if (state.config_fingerprint() != fingerprint_) {
    return invalid("made by a stream with another config (channels or filters differ)");
  }
  if (state.channels_size() != static_cast<int>(names_.size()) ||
      state.rotations_size() != static_cast<int>(rotations_.size()) || state.frames() < 0 ||
      state.requests() < 0) {
    return invalid("does not fit this stream's channels");
  }
  // Restore into copies first, so that a bad token changes nothing.
  std::vector<std::unique_ptr<ChannelStream>> streams;
  for (const auto& stream : streams_) streams.push_back(stream->Clone());
  std::vector<std::optional<AngleUnwrapper>> angles = angles_;
  std::vector<StreamGaps> gaps = gaps_;
  std::vector<MetricsAccumulator> metrics = metrics_;
  for (size_t c = 0; c < names_.size(); ++c) {
    const internal::ChannelState& channel = state.channels(static_cast<int>(c));
    if (absl::Status s = streams[c]->Restore(channel); !s.ok()) return invalid(s.message());
    if (angles[c].has_value() != channel.has_angles()) {
      return invalid("a channel's rotation unwrapping differs");
    }
    if (angles[c].has_value()) {
      if (absl::Status s = angles[c]->Restore(LoadAngles(channel.angles())); !s.ok()) {
        return invalid(s.message());
      }
    }
    absl::StatusOr<StreamGaps> log = LoadGaps(channel.gaps(), state.frames());
    if (!log.ok()) return invalid(log.status().message());
    gaps[c] = *std::move(log);
    metrics[c].Restore(LoadMetrics(channel.metrics()));
  }
  std::vector<RotationSet> rotations;
  for (size_t r = 0; r < rotations_.size(); ++r) {
    rotations.push_back(rotations_[r].Copy());
    if (absl::Status s = rotations.back().Restore(state.rotations(static_cast<int>(r))); !s.ok()) {
      return invalid(s.message());
    }
  }
  rotations_ = std::move(rotations);
  streams_ = std::move(streams);
  angles_ = std::move(angles);
  gaps_ = std::move(gaps);
  metrics_ = std::move(metrics);
  frames_ = state.frames();
  requests_ = state.requests();
  return absl::OkStatus();
}

absl::Status StreamSession::OnFrames(const v1::StreamFrames& frames, v1::StreamFrames& out) {
  const int64_t channels = this->channels();
  absl::StatusOr<wire::WireSamples> wire = wire::WireSamples::Read(
      frames.samples(), frames.raw_samples(), frames.raw_encoding(),
      [&] { return absl::StrFormat("frames (sequence %d)", frames.sequence()); }, &decoded_);
  if (!wire.ok()) return wire.status();
  const absl::Span<const double> in = wire->values();
  const int64_t values = static_cast<int64_t>(in.size());
  if (values == 0 || values % channels != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frames (sequence %d): %d samples are not one or more whole %d-channel frames",
        frames.sequence(), values, channels));
  }
  const int64_t count = values / channels;
  if (frames.frame_count() != 0 && frames.frame_count() != count) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frames (sequence %d): frame_count = %d but the samples make %d frames of %d channels",
        frames.sequence(), frames.frame_count(), count, channels));
  }
  for (int64_t i = 0; i < values; ++i) {
    if (std::isinf(in[i])) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "frames (sequence %d): sample of frame %d, channel \"%s\" is %s: samples must be "
          "finite (NaN marks a missing sample)",
          frames.sequence(), i / channels, names_[static_cast<size_t>(i % channels)],
          in[i] > 0 ? "+Inf" : "-Inf"));
    }
  }
  // Validated whole before any filter state moves: a rejected request changes nothing.
  out.set_sequence(frames.sequence());
  out.set_timestamp(frames.timestamp());
  out.set_frame_count(count);
  output_.resize(static_cast<size_t>(values));
  double* dst = output_.data();
  double x_rotation[4], y_rotation[4];  // A rotation group's frame.
  for (int64_t f = 0; f < count; ++f) {
    const int64_t frame = frames_ + f;
    const double t = frame_rate_ > 0.0 ? FrameTime(frame, frame_rate_) : 0.0;
    for (int64_t c = 0; c < channels; ++c) {
      if (rotation_of_[static_cast<size_t>(c)] >= 0) continue;  // Below, with its group.
      const int64_t i = f * channels + c;
      std::optional<AngleUnwrapper>& angles = angles_[static_cast<size_t>(c)];
      const double x = angles.has_value() ? angles->Unwrap(in[i]) : in[i];
      const double y = streams_[static_cast<size_t>(c)]->Filter(x, t);
      // A rotation's metrics are of the unwrapped signals.
      metrics_[static_cast<size_t>(c)].Add(x, y);
      gaps_[static_cast<size_t>(c)].Add(frame, std::isnan(in[i]), !std::isnan(y));
      dst[i] = angles.has_value() ? angles->Rewrap(y) : y;
    }
    for (RotationSet& rotation : rotations_) {
      const std::vector<int64_t>& columns = rotation.plan().channels;
      for (size_t k = 0; k < columns.size(); ++k) {
        std::optional<AngleUnwrapper>& angles = angles_[static_cast<size_t>(columns[k])];
        const double raw = in[f * channels + columns[k]];
        x_rotation[k] = angles.has_value() ? angles->Unwrap(raw) : raw;
      }
      rotation.Filter(x_rotation, t, y_rotation);
      for (size_t k = 0; k < columns.size(); ++k) {
        const size_t c = static_cast<size_t>(columns[k]);
        metrics_[c].Add(x_rotation[k], y_rotation[k]);
        gaps_[c].Add(frame, std::isnan(x_rotation[k]), !std::isnan(y_rotation[k]));
        dst[f * channels + columns[k]] =
            angles_[c].has_value() ? angles_[c]->Rewrap(y_rotation[k]) : y_rotation[k];
      }
    }
  }
  const v1::SampleEncoding encoding =
      response_encoding_ != v1::SAMPLE_ENCODING_UNSPECIFIED ? response_encoding_ : wire->encoding();
  wire::WriteSamples(output_, encoding, {out.mutable_samples(), out.mutable_raw_samples()});
  if (encoding == v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
    out.clear_raw_encoding();
  } else {
    out.set_raw_encoding(encoding);
  }
  const int64_t before = frames_;
  frames_ += count;
  ++requests_;
  if (resume_every_ > 0 && frames_ / resume_every_ != before / resume_every_) {
    out.set_resume_token(ResumeToken());
  } else {
    out.clear_resume_token();
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::StreamSummary> StreamSession::Finish() const {
  if (!configured_) {
    return absl::FailedPreconditionError(
        "config: missing; the first request must configure the stream");
  }
  v1::StreamSummary summary;
  summary.set_frames(frames_);
  summary.set_requests(requests_);
  int64_t flagged = 0;
  for (size_t c = 0; c < names_.size(); ++c) {
    const ChannelMetrics m = metrics_[c].Finish(thresholds_);
    v1::ChannelResult* result = summary.add_results();
    result->set_name(names_[c]);
    result->set_filter(filter_names_[c]);
    ToProto(m, *result->mutable_metrics());
    result->set_unwrapped(angles_[c].has_value());
    result->set_gap_fill(gap_fill_[c]);
    for (const v1::Gap& gap : gaps_[c].listed) *result->add_gaps() = gap;
    result->set_gaps_not_listed(gaps_[c].not_listed);
    if (rotation_of_[c] >= 0) {
      result->set_rotation_group(rotations_[static_cast<size_t>(rotation_of_[c])].plan().name);
    }
    if (m.needs_review) ++flagged;
  }
  for (const RotationSet& rotation : rotations_) {
    *summary.add_rotations() = rotation.Result(thresholds_, names_);
  }
  summary.set_channels_needing_review(flagged);
  return summary;
}

int64_t StreamSession::HeldBytes(int64_t channels) {
  // A channel's filter state, unwrapper, gap list (StreamGaps lists at most max_listed) and
  // metrics: a few hundred bytes; a running median or moving average also keeps its window.
  constexpr int64_t kPerChannel = 4096;
  return channels * kPerChannel;
}

ChannelsByFilter StreamSession::channels_by_filter() const {
  ChannelsByFilter out;
  for (const std::string& name : filter_names_) CountChannels(out, name, 1);
  return out;
}

}  // namespace smoothd::server
