#include "server/stream_session.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "server/metrics_proto.h"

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
            "the stream", request.frames().sequence()));
      }
      absl::Status s = OnFrames(request.frames(), *response.mutable_frames());
      answered = s.ok();
      return s;
    }
    case v1::StreamFilterRequest::MESSAGE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrFormat("request %d: empty; set config or frames", requests_ + (configured_ ? 1 : 0)));
}

absl::Status StreamSession::OnConfig(const v1::StreamConfig& config) {
  if (config.frame_rate() < 0.0 || !std::isfinite(config.frame_rate())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "config.frame_rate = %g: must be a finite number >= 0 (0 = not known)",
        config.frame_rate()));
  }
  if (config.has_review_max_pct_sm1() && !std::isfinite(config.review_max_pct_sm1())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "config.review_max_pct_sm1 = %g: must be finite", config.review_max_pct_sm1()));
  }
  absl::StatusOr<ChannelPlan> plan =
      PlanChannels(config.channels(), config.filter(), config.overrides(), FilterUse::kStreaming,
                   limits_.max_channels, "config");
  if (!plan.ok()) return plan.status();
  const size_t channels = static_cast<size_t>(config.channels_size());
  filters_per_channel_.resize(channels);
  filter_names_.resize(channels);
  std::vector<std::string> group_names;
  for (const ChannelGroup& group : plan->groups) {
    const std::string name(group.filter.name());
    if (std::find(group_names.begin(), group_names.end(), name) == group_names.end()) {
      group_names.push_back(name);
    }
    for (int64_t c : group.channels) {
      ChannelFilter& slot = filters_per_channel_[static_cast<size_t>(c)];
      filter_names_[static_cast<size_t>(c)] = std::string(group.filter.name());
      switch (group.filter.kind) {
        case FilterKind::kKalman: {
          absl::StatusOr<ScalarKalman> k = ScalarKalman::Create(group.filter.kalman);
          if (!k.ok()) return k.status();
          slot = *std::move(k);
          break;
        }
        case FilterKind::kMovingAverage: {
          absl::StatusOr<TrailingMovingAverage> ma =
              TrailingMovingAverage::Create(group.filter.moving_average.window);
          if (!ma.ok()) return ma.status();
          slot = *std::move(ma);
          break;
        }
        default:
          slot = PassThrough{};
      }
    }
  }
  for (const v1::Channel& channel : config.channels()) names_.push_back(channel.name());
  metrics_.resize(channels);
  thresholds_.max_pct_sm1 = config.has_review_max_pct_sm1() ? config.review_max_pct_sm1()
                                                            : ReviewThresholds{}.max_pct_sm1;
  filters_ = absl::StrJoin(group_names, "+");
  configured_ = true;
  return absl::OkStatus();
}

absl::Status StreamSession::OnFrames(const v1::StreamFrames& frames, v1::StreamFrames& out) {
  const int64_t channels = this->channels();
  const int64_t values = frames.samples_size();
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
  const double* in = frames.samples().data();
  for (int64_t i = 0; i < values; ++i) {
    if (std::isinf(in[i])) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "frames (sequence %d): sample of frame %d, channel \"%s\" is %s: samples must be "
          "finite (NaN marks a missing sample)", frames.sequence(), i / channels,
          names_[static_cast<size_t>(i % channels)], in[i] > 0 ? "+Inf" : "-Inf"));
    }
  }
  // Validated whole before any filter state moves: a rejected request changes nothing.
  out.set_sequence(frames.sequence());
  out.set_timestamp(frames.timestamp());
  out.set_frame_count(count);
  out.mutable_samples()->Resize(static_cast<int>(values), 0.0);
  double* dst = out.mutable_samples()->mutable_data();
  for (int64_t i = 0; i < values; ++i) {
    const size_t c = static_cast<size_t>(i % channels);
    dst[i] = std::visit([x = in[i]](auto& filter) { return filter.Filter(x); },
                        filters_per_channel_[c]);
    metrics_[c].Add(in[i], dst[i]);
  }
  frames_ += count;
  ++requests_;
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
    if (m.needs_review) ++flagged;
  }
  summary.set_channels_needing_review(flagged);
  return summary;
}

}  // namespace smoothd::server
