#include "server/stream_session.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "server/metrics_proto.h"
#include "server/status.h"
#include "server/stream_state.h"
#include "smoothd/internal/stream_state.pb.h"

namespace smoothd::server {

namespace {

void SaveAngles(const AngleUnwrapper::State& s, internal::AngleState& out) {
  out.set_started(s.started);
  out.set_previous(s.previous);
  out.set_turns(s.turns);
  out.set_minimum(s.minimum);
  out.set_maximum(s.maximum);
}

absl::Status RestoreAngles(const internal::AngleState& s, AngleUnwrapper& angles) {
  return angles.Restore({s.started(), s.previous(), s.turns(), s.minimum(), s.maximum()});
}

}  // namespace

void StreamGaps::Add(int64_t frame, bool missing, bool filled) {
  if (!missing) {
    open = false;
    return;
  }
  if (!open) {
    open = true;
    if (listed.size() < kMaxListed) {
      v1::Gap& gap = listed.emplace_back();
      gap.set_first_frame(frame);
      gap.set_filled(true);
    } else {
      ++not_listed;
    }
  }
  if (not_listed > 0) return;  // The run going on is not listed.
  v1::Gap& gap = listed.back();
  gap.set_frame_count(gap.frame_count() + 1);
  if (!filled) gap.set_filled(false);
}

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
  gap_fill_.resize(channels);
  gaps_.resize(channels);
  std::vector<std::string> group_names;
  for (const ChannelGroup& group : plan->groups) {
    const std::string name(group.filter.name());
    if (std::find(group_names.begin(), group_names.end(), name) == group_names.end()) {
      group_names.push_back(name);
    }
    for (int64_t c : group.channels) {
      if (group.filter.needs_frame_rate() && config.frame_rate() == 0.0) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "config.frame_rate = 0: the %s filter of channel \"%s\" needs the frame rate "
            "(frames per second, > 0)",
            group.filter.name(), config.channels(static_cast<int>(c)).name()));
      }
      ChannelFilter& slot = filters_per_channel_[static_cast<size_t>(c)];
      filter_names_[static_cast<size_t>(c)] = std::string(group.filter.name());
      gap_fill_[static_cast<size_t>(c)] = std::string(group.filter.gap_fill());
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
        case FilterKind::kOneEuro: {
          absl::StatusOr<OneEuroFilter> euro =
              OneEuroFilter::Create(group.filter.one_euro, config.frame_rate());
          if (!euro.ok()) return Prefixed(absl::StrCat(group.field, "."), euro.status());
          slot = *std::move(euro);
          break;
        }
        case FilterKind::kConstantVelocity: {
          absl::StatusOr<ConstantVelocityKalman> cv =
              ConstantVelocityKalman::Create(group.filter.constant_velocity, config.frame_rate());
          if (!cv.ok()) return Prefixed(absl::StrCat(group.field, "."), cv.status());
          slot = *std::move(cv);
          break;
        }
        default:
          slot = PassThrough{};
      }
    }
  }
  for (const v1::Channel& channel : config.channels()) {
    names_.push_back(channel.name());
    const bool unwrap =
        !config.raw_rotations() && channel.kind() == v1::CHANNEL_KIND_ROTATION_DEGREES;
    angles_.push_back(unwrap ? std::optional<AngleUnwrapper>(AngleUnwrapper()) : std::nullopt);
  }
  frame_rate_ = config.frame_rate();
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
  auto series = [](const SmoothnessSeries& s, internal::SeriesState& out) {
    out.set_sm1(s.sm1);
    out.set_sm2(s.sm2);
    out.set_prev(s.prev);
    out.set_prev2(s.prev2);
  };
  for (size_t c = 0; c < names_.size(); ++c) {
    internal::ChannelState* channel = state.add_channels();
    std::visit(
        [&](const auto& filter) {
          using F = std::decay_t<decltype(filter)>;
          if constexpr (std::is_same_v<F, ScalarKalman>) {
            const ScalarKalman::State k = filter.state();
            internal::KalmanState* out = channel->mutable_kalman();
            out->set_estimate(k.estimate);
            out->set_estimate_error(k.estimate_error);
            out->set_gain(k.gain);
            out->set_started(k.started);
          } else if constexpr (std::is_same_v<F, TrailingMovingAverage>) {
            const TrailingMovingAverage::State m = filter.state();
            internal::MovingAverageState* out = channel->mutable_moving_average();
            out->mutable_ring()->Add(m.ring.begin(), m.ring.end());
            out->set_next(m.next);
            out->set_sum(m.sum);
            out->set_compensation(m.compensation);
          } else if constexpr (std::is_same_v<F, OneEuroFilter>) {
            const OneEuroFilter::State e = filter.state();
            internal::OneEuroState* out = channel->mutable_one_euro();
            out->set_value(e.value);
            out->set_derivative(e.derivative);
            out->set_frequency(e.frequency);
            out->set_last_time(e.last_time);
            out->set_started(e.started);
            out->set_has_time(e.has_time);
          } else if constexpr (std::is_same_v<F, ConstantVelocityKalman>) {
            const ConstantVelocityKalman::State k = filter.state();
            internal::ConstantVelocityState* out = channel->mutable_constant_velocity();
            out->set_position(k.position);
            out->set_velocity(k.velocity);
            out->set_position_variance(k.position_variance);
            out->set_covariance(k.covariance);
            out->set_velocity_variance(k.velocity_variance);
            out->set_frames_since_first(k.frames_since_first);
            out->set_started(k.started);
            out->set_velocity_known(k.velocity_known);
          } else {
            channel->set_none(true);
          }
        },
        filters_per_channel_[c]);
    if (angles_[c].has_value()) SaveAngles(angles_[c]->state(), *channel->mutable_angles());
    internal::GapLog* log = channel->mutable_gaps();
    for (const v1::Gap& gap : gaps_[c].listed) {
      internal::GapState* g = log->add_listed();
      g->set_first_frame(gap.first_frame());
      g->set_frame_count(gap.frame_count());
      g->set_filled(gap.filled());
    }
    log->set_not_listed(gaps_[c].not_listed);
    log->set_open(gaps_[c].open);
    const MetricsAccumulator::State m = metrics_[c].state();
    internal::MetricsState* out = channel->mutable_metrics();
    series(m.before, *out->mutable_before());
    series(m.after, *out->mutable_after());
    out->set_sum_sq_dev(m.sum_sq_dev);
    out->set_max_abs_dev(m.max_abs_dev);
    out->set_valid(m.valid);
  }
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
  if (state.channels_size() != static_cast<int>(names_.size()) || state.frames() < 0 ||
      state.requests() < 0) {
    return invalid("does not fit this stream's channels");
  }
  // Restore into copies first, so that a bad token changes nothing.
  std::vector<ChannelFilter> filters = filters_per_channel_;
  std::vector<std::optional<AngleUnwrapper>> angles = angles_;
  std::vector<StreamGaps> gaps = gaps_;
  std::vector<MetricsAccumulator> metrics = metrics_;
  auto series = [](const internal::SeriesState& s) {
    SmoothnessSeries out;
    out.sm1 = s.sm1();
    out.sm2 = s.sm2();
    out.prev = s.prev();
    out.prev2 = s.prev2();
    return out;
  };
  for (size_t c = 0; c < names_.size(); ++c) {
    const internal::ChannelState& channel = state.channels(static_cast<int>(c));
    absl::Status restored = std::visit(
        [&](auto& filter) -> absl::Status {
          using F = std::decay_t<decltype(filter)>;
          if constexpr (std::is_same_v<F, ScalarKalman>) {
            if (!channel.has_kalman()) return invalid("a channel's filter differs");
            const internal::KalmanState& k = channel.kalman();
            return filter.Restore({k.estimate(), k.estimate_error(), k.gain(), k.started()});
          } else if constexpr (std::is_same_v<F, TrailingMovingAverage>) {
            if (!channel.has_moving_average()) return invalid("a channel's filter differs");
            const internal::MovingAverageState& m = channel.moving_average();
            TrailingMovingAverage::State s;
            s.ring.assign(m.ring().begin(), m.ring().end());
            s.next = m.next();
            s.sum = m.sum();
            s.compensation = m.compensation();
            return filter.Restore(s);
          } else if constexpr (std::is_same_v<F, OneEuroFilter>) {
            if (!channel.has_one_euro()) return invalid("a channel's filter differs");
            const internal::OneEuroState& e = channel.one_euro();
            return filter.Restore({e.value(), e.derivative(), e.frequency(), e.last_time(),
                                   e.started(), e.has_time()});
          } else if constexpr (std::is_same_v<F, ConstantVelocityKalman>) {
            if (!channel.has_constant_velocity()) return invalid("a channel's filter differs");
            const internal::ConstantVelocityState& k = channel.constant_velocity();
            return filter.Restore({k.position(), k.velocity(), k.position_variance(),
                                   k.covariance(), k.velocity_variance(), k.frames_since_first(),
                                   k.started(), k.velocity_known()});
          } else {
            return channel.has_none() ? absl::OkStatus() : invalid("a channel's filter differs");
          }
        },
        filters[c]);
    if (!restored.ok()) return invalid(restored.message());
    if (angles[c].has_value() != channel.has_angles()) {
      return invalid("a channel's rotation unwrapping differs");
    }
    if (angles[c].has_value()) {
      if (absl::Status s = RestoreAngles(channel.angles(), *angles[c]); !s.ok()) {
        return invalid(s.message());
      }
    }
    const internal::GapLog& log = channel.gaps();
    if (static_cast<size_t>(log.listed_size()) > StreamGaps::kMaxListed || log.not_listed() < 0 ||
        (log.not_listed() > 0 && static_cast<size_t>(log.listed_size()) < StreamGaps::kMaxListed)) {
      return invalid("a channel's gap list is not one a stream keeps");
    }
    gaps[c] = StreamGaps{};
    for (const internal::GapState& g : log.listed()) {
      if (g.first_frame() < 0 || g.frame_count() < 1 ||
          g.first_frame() + g.frame_count() > state.frames()) {
        return invalid("a channel's gap lies outside the frames");
      }
      v1::Gap& gap = gaps[c].listed.emplace_back();
      gap.set_first_frame(g.first_frame());
      gap.set_frame_count(g.frame_count());
      gap.set_filled(g.filled());
    }
    gaps[c].not_listed = log.not_listed();
    gaps[c].open = log.open();
    const internal::MetricsState& m = channel.metrics();
    metrics[c].Restore(
        {series(m.before()), series(m.after()), m.sum_sq_dev(), m.max_abs_dev(), m.valid()});
  }
  filters_per_channel_ = std::move(filters);
  angles_ = std::move(angles);
  gaps_ = std::move(gaps);
  metrics_ = std::move(metrics);
  frames_ = state.frames();
  requests_ = state.requests();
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
          "finite (NaN marks a missing sample)",
          frames.sequence(), i / channels, names_[static_cast<size_t>(i % channels)],
          in[i] > 0 ? "+Inf" : "-Inf"));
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
    std::optional<AngleUnwrapper>& angles = angles_[c];
    const double x = angles.has_value() ? angles->Unwrap(in[i]) : in[i];
    const double t = frame_rate_ > 0.0 ? FrameTime(frames_ + i / channels, frame_rate_) : 0.0;
    const double y = std::visit(
        [x, t](auto& filter) {
          if constexpr (std::is_same_v<std::decay_t<decltype(filter)>, OneEuroFilter>) {
            return filter.Filter(x, t);
          } else {
            return filter.Filter(x);
          }
        },
        filters_per_channel_[c]);
    metrics_[c].Add(x, y);  // A rotation's metrics are of the unwrapped signals.
    gaps_[c].Add(frames_ + i / channels, std::isnan(in[i]), !std::isnan(y));
    dst[i] = angles.has_value() ? angles->Rewrap(y) : y;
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
    if (m.needs_review) ++flagged;
  }
  summary.set_channels_needing_review(flagged);
  return summary;
}

}  // namespace smoothd::server
