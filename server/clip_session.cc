#include "server/clip_session.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/signal/angles.h"
#include "core/signal/gaps.h"
#include "proto/wire_samples.h"
#include "proto/core_proto.h"
#include "server/offline_filter.h"
#include "server/release_pages.h"
#include "server/rotation_plan.h"
#include "server/rotation_set.h"
#include "server/status.h"
#include "server/stream_gaps.h"

namespace smoothd::server {
namespace {

// A response chunk's bytes besides its samples: tags, lengths, first_frame, frame_count (at
// most 46 bytes for three packed arrays), rounded up.
constexpr int64_t kResponseFramingBytes = 64;

}  // namespace

// The channels that share one filter, and what the filter needs of them.
struct ClipSession::Group {
  ChannelGroup plan;
  int64_t width() const { return static_cast<int64_t>(plan.channels.size()); }
  const Filter& filter() const { return FilterOf(plan.filter); }
  // A filter that fits as the chunks arrive (a plain B-spline whose clip length is declared)
  // keeps no samples; every other filter keeps its channels' samples (frame-major, width() a
  // frame).
  std::unique_ptr<ClipAccumulator> accumulator;
  std::vector<double> input;
  std::vector<int64_t> rotations;  // Columns unwrapped before smoothing, wrapped back after.
  // With the accumulator, or answered as the frames arrive: per entry of `rotations`, its
  // unwrapping as the frames arrived.
  std::vector<TurnLog> turn_logs;
  std::vector<bool> is_rotation;            // Per column: listed in `rotations`.
  std::vector<MetricsAccumulator> metrics;  // Per channel of the group.
  std::optional<OfflineResult> result;      // After smoothing.
  // With rotations, when the filter gives a curve: the raw input, and its wrap, run chunk by
  // chunk as the curve is evaluated and sent. A filter that gives frames has its output
  // wrapped back in place, whole.
  std::vector<double> raw;
  std::optional<ColumnRewrap> rewrap;
  // Answered as the frames arrive: per column, its filter and its gaps so far.
  std::vector<std::unique_ptr<ChannelStream>> streams;
  std::vector<StreamGaps> gaps;
  std::vector<int64_t> rotation_of;  // Per column: its entry of `rotations`, or -1.
  // Answered as the frames arrive: per entry of `rotations`, the frames before this one are
  // settled (their wrap known).
  std::vector<int64_t> settled;
  // A rotation group's channels (plan.rotation >= 0): smoothed as one rotation, never
  // accumulated; answered as they arrive through its own 4 component filters.
  std::unique_ptr<RotationSet> rotation;
};

ClipSession::ClipSession(const ServerLimits& limits) : limits_(limits) {}
ClipSession::~ClipSession() = default;

std::string ClipSession::filters() const {
  std::vector<std::string> names;
  for (const auto& group : groups_) {
    const std::string name(group->filter().name());
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  return absl::StrJoin(names, "+");
}

absl::Status ClipSession::OnRequest(const v1::SmoothClipRequest& request) {
  switch (request.message_case()) {
    case v1::SmoothClipRequest::kHeader:
      if (has_header_) {
        return absl::FailedPreconditionError(
            "header: sent again; a clip has one header, in its first request");
      }
      return OnHeader(request.header());
    case v1::SmoothClipRequest::kFrames:
      if (!has_header_) {
        return absl::FailedPreconditionError(
            "frames: sent before the header; the first request must carry the clip header");
      }
      return OnFrames(request.frames());
    case v1::SmoothClipRequest::MESSAGE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      absl::StrFormat("request %d: empty; set header or frames", chunks_ + (has_header_ ? 1 : 0)));
}

absl::Status ClipSession::OnHeader(const v1::ClipHeader& header) {
  if (!(header.frame_rate() >= kMinFrameRate && header.frame_rate() <= kMaxFrameRate)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("header.frame_rate = %g: must be between %g and %g frames per second",
                        header.frame_rate(), kMinFrameRate, kMaxFrameRate));
  }
  if (header.frame_count() < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "header.frame_count = %d: must be >= 0 (0 = not known)", header.frame_count()));
  }
  if (header.response_chunk_frames() < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("header.response_chunk_frames = %d: must be >= 0 (0 = the server chooses)",
                        header.response_chunk_frames()));
  }
  if (absl::Status s =
          wire::CheckResponseEncoding(header.response_encoding(), "header.response_encoding");
      !s.ok()) {
    return s;
  }
  if (header.has_review_max_pct_sm1() && !std::isfinite(header.review_max_pct_sm1())) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "header.review_max_pct_sm1 = %g: must be finite", header.review_max_pct_sm1()));
  }
  absl::StatusOr<ChannelPlan> plan =
      PlanChannels(header.channels(), header.filter(), header.overrides(), FilterUse::kOffline,
                   limits_.max_channels, "header");
  if (!plan.ok()) return plan.status();
  absl::StatusOr<std::vector<RotationPlan>> rotations =
      PlanRotations(header.rotation_groups(), header.channels(), *plan, "header");
  if (!rotations.ok()) return rotations.status();
  const int64_t channels = header.channels_size();
  if (header.frame_count() > 0 && header.frame_count() > limits_.max_clip_samples / channels) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "header.frame_count = %d: %d frames x %d channels exceed the server's limit of %d "
        "samples a clip",
        header.frame_count(), header.frame_count(), channels, limits_.max_clip_samples));
  }
  for (const v1::Channel& channel : header.channels()) channel_names_.push_back(channel.name());
  group_of_ = plan->group_of;
  column_in_group_.assign(static_cast<size_t>(channels), 0);
  valid_.assign(static_cast<size_t>(channels), 0);
  for (ChannelGroup& planned : plan->groups) {
    auto group = std::make_unique<Group>();
    group->plan = std::move(planned);
    for (size_t k = 0; k < group->plan.channels.size(); ++k) {
      column_in_group_[static_cast<size_t>(group->plan.channels[k])] = static_cast<int64_t>(k);
    }
    if (group->plan.rotation >= 0) {
      group->rotation =
          std::make_unique<RotationSet>((*rotations)[static_cast<size_t>(group->plan.rotation)]);
    }
    group->metrics.resize(group->plan.channels.size());
    group->is_rotation.assign(group->plan.channels.size(), false);
    if (!header.raw_rotations()) {
      for (size_t k = 0; k < group->plan.channels.size(); ++k) {
        const int c = static_cast<int>(group->plan.channels[k]);
        if (header.channels(c).kind() == v1::CHANNEL_KIND_ROTATION_DEGREES) {
          group->rotations.push_back(static_cast<int64_t>(k));
          group->is_rotation[k] = true;
        }
      }
    }
    const Filter& filter = group->filter();
    const std::string prefix = absl::StrCat(group->plan.field, ".");
    derivatives_ = std::max(derivatives_, filter.derivatives(group->plan.filter));
    const ClipShape shape{header.frame_rate(), header.frame_count()};
    if (absl::Status s = filter.Prepare(group->plan.filter, shape); !s.ok()) {
      return Prefixed(prefix, s);
    }
    if (group->rotation == nullptr) {  // A rotation's frames are converted whole (Smooth).
      absl::StatusOr<std::unique_ptr<ClipAccumulator>> accumulator =
          filter.Accumulate(group->plan.filter, shape, group->width());
      if (!accumulator.ok()) return Prefixed(prefix, accumulator.status());
      group->accumulator = *std::move(accumulator);
    }
    if (group->accumulator != nullptr) group->turn_logs.resize(group->rotations.size());
    groups_.push_back(std::move(group));
  }
  answers_early_ = std::all_of(groups_.begin(), groups_.end(), [](const auto& group) {
    return group->filter().runs_causally(group->plan.filter);
  });
  if (answers_early_) {
    for (auto& group : groups_) {
      wraps_answers_ = wraps_answers_ || !group->rotations.empty();
      group->settled.assign(group->rotations.size(), 0);
      group->turn_logs.resize(group->rotations.size());
      group->rotation_of.assign(static_cast<size_t>(group->width()), -1);
      for (size_t r = 0; r < group->rotations.size(); ++r) {
        group->rotation_of[static_cast<size_t>(group->rotations[r])] = static_cast<int64_t>(r);
      }
      const int64_t filtered =
          group->rotation != nullptr ? RotationSet::kComponents : group->width();
      for (int64_t k = 0; k < filtered; ++k) {
        absl::StatusOr<std::unique_ptr<ChannelStream>> stream =
            group->filter().Stream(group->plan.filter, header.frame_rate());
        if (!stream.ok()) return Prefixed(absl::StrCat(group->plan.field, "."), stream.status());
        group->streams.push_back(*std::move(stream));
      }
      if (group->rotation != nullptr) group->rotation->SetStreams(std::move(group->streams));
      group->gaps.assign(static_cast<size_t>(group->width()), StreamGaps{});
      for (StreamGaps& gaps : group->gaps) gaps.max_listed = SIZE_MAX;  // A clip lists them all.
      group->result.emplace();
      group->result->reports.resize(static_cast<size_t>(group->width()));
      const std::string gap_fill(group->filter().gap_fill(group->plan.filter));
      for (v1::ChannelResult& report : group->result->reports) report.set_gap_fill(gap_fill);
      for (int64_t k : group->rotations) {
        group->result->reports[static_cast<size_t>(k)].set_unwrapped(true);
      }
    }
  }
  if (header.response_chunk_frames() > 0) {
    const int64_t arrays = 1 + derivatives_;
    const int64_t bytes =
        header.response_chunk_frames() * channels * arrays * 8 + kResponseFramingBytes;
    if (bytes > limits_.max_message_bytes) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "header.response_chunk_frames = %d: chunks of %d bytes would exceed the server's "
          "max_message_bytes = %d",
          header.response_chunk_frames(), bytes, limits_.max_message_bytes));
    }
  }
  thresholds_.max_pct_sm1 = header.has_review_max_pct_sm1() ? header.review_max_pct_sm1()
                                                            : ReviewThresholds{}.max_pct_sm1;
  response_encoding_ = header.response_encoding();
  header_ = header;
  header_.clear_channels();  // Kept in channel_names_ and the plan.
  has_header_ = true;
  return absl::OkStatus();
}

absl::Status ClipSession::OnFrames(const v1::FrameChunk& chunk) {
  ++chunks_;
  const int64_t channels = this->channels();
  absl::StatusOr<wire::WireSamples> wire = wire::WireSamples::Read(
      chunk.samples(), chunk.raw_samples(), chunk.raw_encoding(),
      [&] { return absl::StrFormat("frames (chunk %d)", chunks_); }, &decoded_);
  if (!wire.ok()) return wire.status();
  const absl::Span<const double> all = wire->values();
  const int64_t values = static_cast<int64_t>(all.size());
  if (values == 0) return absl::OkStatus();  // An empty chunk carries nothing.
  if (response_encoding_ == v1::SAMPLE_ENCODING_UNSPECIFIED) {
    response_encoding_ = wire->encoding();  // Answered as the first frames came.
  }
  if (values % channels != 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("frames (chunk %d): %d samples are not a whole number of %d-channel frames",
                        chunks_, values, channels));
  }
  const int64_t count = values / channels;
  const int64_t declared = header_.frame_count();
  if (declared > 0 && frames_ + count > declared) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frames (chunk %d): brings the clip to %d frames, more than header.frame_count = %d",
        chunks_, frames_ + count, declared));
  }
  if (frames_ + count > limits_.max_clip_samples / channels) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "frames (chunk %d): %d frames x %d channels exceed the server's limit of %d samples a "
        "clip",
        chunks_, frames_ + count, channels, limits_.max_clip_samples));
  }
  const double* samples = all.data();
  for (int64_t i = 0; i < values; ++i) {
    const double v = samples[i];
    if (std::isnan(v)) continue;
    if (std::isinf(v)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "frames (chunk %d): sample of frame %d, channel \"%s\" is %s: samples must be finite "
          "(NaN marks a missing sample)",
          chunks_, frames_ + i / channels, channel_names_[static_cast<size_t>(i % channels)],
          v > 0 ? "+Inf" : "-Inf"));
    }
    ++valid_[static_cast<size_t>(i % channels)];
  }
  if (answers_early_) {
    const size_t at = answered_.size();
    answered_.resize(at + static_cast<size_t>(values));
    for (auto& group : groups_) AnswerFrames(*group, samples, count, answered_.data() + at);
    frames_ += count;
    QueueAnswered();
    return absl::OkStatus();
  }
  std::vector<double> gathered;
  for (auto& group : groups_) {
    absl::Span<const double> mine = all;
    if (group->width() != channels) {  // Only this group's columns.
      gathered.resize(static_cast<size_t>(count * group->width()));
      for (int64_t f = 0; f < count; ++f) {
        for (int64_t k = 0; k < group->width(); ++k) {
          gathered[static_cast<size_t>(f * group->width() + k)] =
              samples[f * channels + group->plan.channels[static_cast<size_t>(k)]];
        }
      }
      mine = gathered;
    }
    if (group->accumulator != nullptr) {
      if (!group->rotations.empty()) {  // Unwrapped as they arrive: the fit keeps no samples.
        std::vector<double>& unwrapped = gathered;
        if (mine.data() != gathered.data()) unwrapped.assign(mine.begin(), mine.end());
        for (size_t r = 0; r < group->rotations.size(); ++r) {
          const int64_t k = group->rotations[r];
          for (int64_t f = 0; f < count; ++f) {
            double& x = unwrapped[static_cast<size_t>(f * group->width() + k)];
            x = group->turn_logs[r].Unwrap(frames_ + f, x);
          }
        }
        mine = unwrapped;
      }
      if (absl::Status s = group->accumulator->AddFrames(mine); !s.ok()) return s;
      for (size_t i = 0; i < mine.size(); ++i) {
        group->metrics[i % group->metrics.size()].AddBefore(mine[i]);
      }
    } else {
      if (group->input.empty() && header_.frame_count() > 0) {  // Grown once, not doubled.
        group->input.reserve(static_cast<size_t>(header_.frame_count() * group->width()));
      }
      group->input.insert(group->input.end(), mine.begin(), mine.end());
    }
  }
  frames_ += count;
  return absl::OkStatus();
}

// Frame by frame, each column's filter given its sample: the output goes where the frame's
// channel is in `out` (frames of every channel), with the metrics and the gaps as they go.
void ClipSession::AnswerFrames(Group& group, const double* samples, int64_t count, double* out) {
  const int64_t channels = this->channels();
  const double rate = header_.frame_rate();
  const std::vector<int64_t>& columns = group.plan.channels;
  double x_rotation[4], y_rotation[4];  // A rotation group's frame.
  for (int64_t f = 0; f < count; ++f) {
    const int64_t frame = frames_ + f;
    const double t = FrameTime(frame, rate);
    const double* in = samples + f * channels;
    double* o = out + f * channels;
    if (group.rotation != nullptr) {
      for (size_t k = 0; k < columns.size(); ++k) {
        const int64_t r = group.rotation_of[k];
        x_rotation[k] = r < 0
                            ? in[columns[k]]
                            : group.turn_logs[static_cast<size_t>(r)].Unwrap(frame, in[columns[k]]);
      }
      group.rotation->Filter(x_rotation, t, y_rotation);
      for (size_t k = 0; k < columns.size(); ++k) {
        o[columns[k]] = y_rotation[k];
        group.metrics[k].Add(x_rotation[k], y_rotation[k]);
        group.gaps[k].Add(frame, std::isnan(x_rotation[k]), !std::isnan(y_rotation[k]));
      }
      continue;
    }
    for (size_t k = 0; k < columns.size(); ++k) {
      const int64_t r = group.rotation_of[k];  // Unwrapped as it arrives; wrapped back as sent.
      const double x = r < 0
                           ? in[columns[k]]
                           : group.turn_logs[static_cast<size_t>(r)].Unwrap(frame, in[columns[k]]);
      const double y = group.streams[k]->Filter(x, t);
      o[columns[k]] = y;
      group.metrics[k].Add(x, y);
      group.gaps[k].Add(frame, std::isnan(x), !std::isnan(y));
    }
  }
}

// Errors core would report by column index are caught here, by channel name.
absl::Status ClipSession::CheckChannels(const Group& group) const {
  for (int64_t c : group.plan.channels) {
    if (absl::Status s =
            group.filter().CheckChannel(group.plan.filter, valid_[static_cast<size_t>(c)],
                                        channel_names_[static_cast<size_t>(c)]);
        !s.ok()) {
      return Prefixed(absl::StrCat(group.plan.field, "."), s);
    }
  }
  return absl::OkStatus();
}

absl::Status ClipSession::Smooth(Group& group) {
  const std::string prefix = absl::StrCat(group.plan.field, ".");
  if (absl::Status s = CheckChannels(group); !s.ok()) return s;
  if (group.accumulator != nullptr) {
    absl::StatusOr<OfflineResult> result =
        FinishAccumulated(group.plan.filter, *group.accumulator, prefix);
    if (!result.ok()) return result.status();
    group.result.emplace(*std::move(result));
    for (int64_t k : group.rotations) {
      group.result->reports[static_cast<size_t>(k)].set_unwrapped(true);
    }
    return absl::OkStatus();
  }
  const int64_t width = group.width();
  const double rate = header_.frame_rate();
  if (!group.rotations.empty()) {
    group.raw = group.input;
    UnwrapDegreesColumns(group.input.data(), frames_, width, group.rotations);
  }
  absl::StatusOr<OfflineResult> result =
      group.rotation != nullptr
          ? SmoothRotation(group)
          : RunOffline(group.plan.filter, ClipView{group.input, frames_, width, rate}, prefix);
  if (!result.ok()) return result.status();
  group.result.emplace(*std::move(result));
  if (!group.rotations.empty()) {
    for (int64_t k : group.rotations) {
      group.result->reports[static_cast<size_t>(k)].set_unwrapped(true);
    }
    if (group.result->output.size() == 0) {  // A curve: wrapped back chunk by chunk as sent.
      group.rewrap.emplace(group.raw.data(), frames_, width, group.rotations);
      return absl::OkStatus();
    }
    // The output wrapped back where it is; the rotation channels' metrics are of the
    // unwrapped signals: taken before the wrap.
    FrameMatrix& out = group.result->output;
    TakeRotationMetrics(group, 0, frames_, out.data());
    RewrapDegreesColumns(group.raw.data(), out.data(), frames_, width, group.rotations);
    std::vector<double>().swap(group.raw);
  }
  return absl::OkStatus();
}

// A rotation group: its frames through the filter as a quaternion's 4 components, the output
// converted back to the group's channels; each channel reports the first component's choices
// (control points, lambda) and its own gaps.
absl::StatusOr<OfflineResult> ClipSession::SmoothRotation(Group& group) {
  const double rate = header_.frame_rate();
  RotationSet& rotation = *group.rotation;
  std::vector<double> encoded = rotation.Encode(group.input.data(), frames_);
  absl::StatusOr<OfflineResult> filtered =
      RunOffline(group.plan.filter, ClipView{encoded, frames_, RotationSet::kComponents, rate},
                 absl::StrCat(group.plan.field, "."));
  if (!filtered.ok()) return filtered.status();
  std::vector<double>().swap(encoded);
  OfflineResult result;
  result.output = FrameMatrix(frames_, group.width());
  {
    const FrameMatrix components = filtered->output.size() > 0 ? std::move(filtered->output)
                                                               : filtered->Rows(0, frames_, rate);
    rotation.Decode(components, group.input.data(), frames_, result.output.data());
  }
  const std::vector<std::vector<Gap>> gaps =
      FindGaps(ClipView{group.input, frames_, group.width(), rate});
  for (int64_t k = 0; k < group.width(); ++k) {
    v1::ChannelResult report = filtered->reports.front();
    report.clear_gaps();
    AddGaps(gaps[static_cast<size_t>(k)], report);
    result.reports.push_back(std::move(report));
  }
  result.gaps_listed = true;
  return result;
}

absl::Status ClipSession::Complete(const std::function<bool()>& cancelled) {
  if (completed_) return absl::FailedPreconditionError("the clip was completed already");
  if (!has_header_) {
    return absl::FailedPreconditionError(
        "header: missing; the first request must carry the clip header");
  }
  if (frames_ == 0) {
    return absl::InvalidArgumentError("frames: the clip has no frames; at least one is needed");
  }
  if (header_.frame_count() > 0 && frames_ != header_.frame_count()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "frames: %d frames were sent but header.frame_count = %d", frames_, header_.frame_count()));
  }
  for (size_t c = 0; c < valid_.size(); ++c) {
    if (valid_[c] == 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("frames: channel \"%s\" has no valid sample (all %d are NaN)",
                          channel_names_[c], frames_));
    }
  }
  for (auto& group : groups_) {
    if (absl::Status s =
            group->filter().Prepare(group->plan.filter, {header_.frame_rate(), frames_});
        !s.ok()) {
      return Prefixed(absl::StrCat(group->plan.field, "."), s);
    }
    if (cancelled && cancelled()) return absl::CancelledError("cancelled before smoothing ended");
    if (answers_early_) {
      if (absl::Status s = CheckChannels(*group); !s.ok()) return s;
      for (size_t k = 0; k < group->gaps.size(); ++k) {
        for (v1::Gap& gap : group->gaps[k].listed) {
          *group->result->reports[k].add_gaps() = std::move(gap);
        }
      }
    } else if (absl::Status s = Smooth(*group); !s.ok()) {
      return s;
    }
  }
  completed_ = true;
  return absl::OkStatus();
}

bool ClipSession::Next(v1::SmoothClipResponse& response) {
  if (!ready_.empty()) {
    response = std::move(ready_.front());
    ready_.pop_front();
    return true;
  }
  if (!completed_ || summarized_) return false;
  if (sent_frames_ < frames_) {
    if (answers_early_) {
      AnsweredChunk(std::min(ChunkFrames(), frames_ - sent_frames_), response);
      // The frames sent are not read again.
      ReleasePages(answered_.data(),
                   answered_.data() + (sent_frames_ - answered_first_) * channels());
    } else {
      NextFrames(response);
    }
    return true;
  }
  response.Clear();
  *response.mutable_summary() = Summary();
  summarized_ = true;
  return true;
}

absl::Status ClipSession::Finish(Sender send, const std::function<bool()>& cancelled) {
  if (absl::Status s = Complete(cancelled); !s.ok()) return s;
  v1::SmoothClipResponse response;
  while (Next(response)) {
    if (!send(response)) {
      return absl::CancelledError(summarized_ ? "client went away before the summary"
                                              : "client went away while frames were sent");
    }
  }
  return absl::OkStatus();
}

// The rotation columns' metrics, of the unwrapped input and output, for frames [first, first +
// count): `out` holds them, the group's width a frame.
void ClipSession::TakeRotationMetrics(Group& group, int64_t first, int64_t count,
                                      const double* out) {
  const int64_t width = group.width();
  for (int64_t f = 0; f < count; ++f) {
    const double* before = group.input.data() + (first + f) * width;
    for (int64_t k : group.rotations) {
      const double after = out[f * width + k];
      group.metrics[static_cast<size_t>(k)].Add(before[k], after);
      if (std::isnan(before[k]) && std::isnan(after)) MarkUnfilled(group, k, first + f);
    }
  }
}

void ClipSession::MarkUnfilled(Group& group, int64_t column, int64_t frame) {
  // Gaps are few and in frame order; the output is NaN in one only where the filter had
  // nothing to go on (a moving average's window of missing samples, a stream's start).
  auto& gaps = *group.result->reports[static_cast<size_t>(column)].mutable_gaps();
  auto after = std::upper_bound(gaps.begin(), gaps.end(), frame, [](int64_t f, const v1::Gap& gap) {
    return f < gap.first_frame();
  });
  if (after == gaps.begin()) return;
  v1::Gap& gap = *std::prev(after);
  if (frame < gap.first_frame() + gap.frame_count()) gap.set_filled(false);
}

int64_t ClipSession::HeldBytes(int64_t frames) const {
  if (channels() == 0) return 0;  // Before the header: nothing held yet.
  constexpr int64_t kDouble = sizeof(double);
  int64_t per_frame = 0;
  for (const auto& group : groups_) {
    int64_t per_sample = 0;
    if (answers_early_) {
      per_sample = kDouble;  // answered_: the frames filtered, until they are given out.
    } else {
      const bool accumulating = group->accumulator != nullptr;
      per_sample = group->filter().working_bytes_per_sample(group->plan.filter, accumulating);
      if (!accumulating) per_sample += kDouble;              // input.
      if (!group->rotations.empty()) per_sample += kDouble;  // raw, for the rewrap.
      // A rotation's 4 components, in and out of the filter, for its 3 channels.
      if (group->rotation != nullptr) per_sample = per_sample * 4 / 3 + 3 * kDouble;
    }
    per_frame += per_sample * group->width();
  }
  // Answered as they arrive, the frames given out as responses are no longer the session's
  // (the service counts the responses waiting to be written).
  const int64_t kept = answers_early_ ? std::max<int64_t>(0, frames - sent_frames_) : frames;
  // Responses: kQueued being made or written and as many kept to be refilled (service.cc),
  // each of ChunkFrames() frames of every array.
  constexpr int64_t kPerChannel = 1024;  // Names, plans, metrics, reports.
  return kept * per_frame + 4 * ResponseBytes(std::min(frames, ChunkFrames())) +
         channels() * kPerChannel;
}

int64_t ClipSession::ResponseBytes() const {
  return channels() == 0 ? 0 : ResponseBytes(ChunkFrames());
}

int64_t ClipSession::ResponseBytes(int64_t frames) const {
  const v1::SampleEncoding encoding = response_encoding_ == v1::SAMPLE_ENCODING_UNSPECIFIED
                                          ? v1::SAMPLE_ENCODING_FLOAT64_LE
                                          : response_encoding_;
  return frames * channels() * (1 + derivatives_) * wire::ValueBytes(encoding) +
         kResponseFramingBytes;
}

int64_t ClipSession::FramesIn(const v1::FrameChunk& chunk) const {
  const int64_t channels = this->channels();
  if (channels == 0) return 0;
  const int64_t values = chunk.samples_size() > 0
                             ? chunk.samples_size()
                             : static_cast<int64_t>(chunk.raw_samples().size()) /
                                   std::max<int64_t>(1, wire::ValueBytes(chunk.raw_encoding()));
  return values / channels;
}

ChannelsByFilter ClipSession::channels_by_filter() const {
  ChannelsByFilter out;
  for (const auto& group : groups_) CountChannels(out, group->filter().name(), group->width());
  return out;
}

int64_t ClipSession::ChunkFrames() const {
  if (header_.response_chunk_frames() > 0) return header_.response_chunk_frames();
  const int64_t arrays = 1 + derivatives_;
  const int64_t budget = std::min<int64_t>(int64_t{1} << 20, limits_.max_message_bytes);
  return std::max<int64_t>(1, (budget - kResponseFramingBytes) /
                                  (wire::ValueBytes(response_encoding_) * channels() * arrays));
}

// The frames answered as they arrived, while they still do, a response each ChunkFrames(): those
// whose rotations are settled (TurnLog::SettledFrames: wrapped back the same whatever the rest
// of their channels), in frame order; the others wait for more frames, or the clip's end.
void ClipSession::QueueAnswered() {
  const int64_t channels = this->channels();
  const int64_t chunk = ChunkFrames();
  const int64_t have = answered_first_ + static_cast<int64_t>(answered_.size()) / channels;
  int64_t ready = have;
  for (auto& group : groups_) {
    for (size_t r = 0; r < group->rotations.size(); ++r) {
      int64_t& settled = group->settled[r];  // Each column's own progress: settled stays so.
      if (settled < have) {
        const int64_t c = group->plan.channels[static_cast<size_t>(group->rotations[r])];
        settled += group->turn_logs[r].SettledFrames(
            settled, have - settled, answered_.data() + (settled - answered_first_) * channels + c,
            channels);
      }
      ready = std::min(ready, settled);
    }
  }
  while (ready - sent_frames_ >= chunk) AnsweredChunk(chunk, ready_.emplace_back());
  // The frames sent go once they are at least half of what is kept (a column that waits keeps
  // the rest: moved down a few times, not a chunk at a time).
  const int64_t sent = sent_frames_ - answered_first_;
  if (sent > 0 && 2 * sent >= have - answered_first_) {
    answered_.erase(answered_.begin(), answered_.begin() + sent * channels);
    answered_first_ = sent_frames_;
  }
}

// Frames [first, first + count) in `response`, in the response encoding: their ClipFrames,
// whose arrays the caller writes (a response that held frames before keeps its buffers).
v1::ClipFrames* ClipSession::StartChunk(int64_t first, int64_t count,
                                        v1::SmoothClipResponse& response) const {
  if (!response.has_frames()) response.Clear();
  v1::ClipFrames* out = response.mutable_frames();
  out->set_first_frame(first);
  out->set_frame_count(count);
  if (response_encoding_ != v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
    out->set_raw_encoding(response_encoding_);
  }
  return out;
}

// The next `count` answered frames as a response, their rotation columns wrapped back.
void ClipSession::AnsweredChunk(int64_t count, v1::SmoothClipResponse& response) {
  const int64_t channels = this->channels();
  absl::Span<const double> frames =
      absl::MakeConstSpan(answered_.data() + (sent_frames_ - answered_first_) * channels,
                          static_cast<size_t>(count * channels));
  if (wraps_answers_) {
    chunk_samples_.assign(frames.begin(), frames.end());
    for (const auto& group : groups_) {
      for (size_t r = 0; r < group->rotations.size(); ++r) {
        const int64_t c = group->plan.channels[static_cast<size_t>(group->rotations[r])];
        group->turn_logs[r].RewrapFrames(sent_frames_, count, chunk_samples_.data() + c, channels);
      }
    }
    frames = chunk_samples_;
  }
  v1::ClipFrames* out = StartChunk(sent_frames_, count, response);
  wire::WriteSamples(frames, response_encoding_,
                     {out->mutable_samples(), out->mutable_raw_samples()});
  sent_frames_ += count;
}

// The next chunk of a clip smoothed whole, its input and output released up to its last frame.
void ClipSession::NextFrames(v1::SmoothClipResponse& response) {
  const int64_t channels = this->channels();
  const int64_t chunk_frames = ChunkFrames();
  const double rate = header_.frame_rate();
  const int64_t first = sent_frames_;
  const int64_t count = std::min(chunk_frames, frames_ - first);
  v1::ClipFrames* out = StartChunk(first, count, response);
  // The chunk is gathered frame-major, then written in the response's encoding.
  std::vector<double>& samples = chunk_samples_;
  std::vector<double>* derivatives = chunk_derivatives_;
  const wire::SampleFields derivative_fields[2] = {
      {out->mutable_velocity(), out->mutable_raw_velocity()},
      {out->mutable_acceleration(), out->mutable_raw_acceleration()}};
  samples.assign(static_cast<size_t>(count * channels), 0.0);
  for (int d = 0; d < derivatives_; ++d) {
    derivatives[d].assign(static_cast<size_t>(count * channels), NAN);
  }
  for (auto& group : groups_) {
    const int64_t width = group->width();
    const std::vector<int64_t>& columns = group->plan.channels;
    const OfflineResult& result = *group->result;
    // A buffered group's whole output when there is one (the filter's frames), else this
    // chunk's rows of the curve (their rotations wrapped back here, their metrics taken first).
    const FrameMatrix* whole =
        group->accumulator == nullptr && result.output.size() > 0 ? &result.output : nullptr;
    FrameMatrix rows = whole == nullptr ? result.Rows(first, count, rate) : FrameMatrix();
    if (group->rewrap.has_value()) {
      TakeRotationMetrics(*group, first, count, rows.data());
      group->rewrap->Rewrap(first, count, rows.data());
    }
    const int64_t row0 = whole == nullptr ? 0 : first;
    const FrameMatrix& values = whole == nullptr ? rows : *whole;
    const int group_derivatives =
        group->rotation != nullptr ? 0 : group->filter().derivatives(group->plan.filter);
    for (int d = 1; d <= group_derivatives; ++d) {  // A rotation's are NaN (RotationGroup).
      const FrameMatrix dr = result.Rows(first, count, rate, d);
      double* dst = derivatives[d - 1].data();
      for (int64_t f = 0; f < count; ++f) {
        for (int64_t k = 0; k < width; ++k) dst[f * channels + columns[k]] = dr(f, k);
      }
    }
    double* dst = samples.data();
    // The accumulator's rotation columns, wrapped back from their turn logs.
    if (group->accumulator != nullptr) {
      for (size_t r = 0; r < group->rotations.size(); ++r) {
        const int64_t k = group->rotations[r];
        double* column = dst + columns[static_cast<size_t>(k)];
        for (int64_t f = 0; f < count; ++f) column[f * channels] = values(row0 + f, k);
        group->turn_logs[r].RewrapFrames(first, count, column, channels);
      }
    }
    for (int64_t f = 0; f < count; ++f) {
      const double* out = values.data() + (row0 + f) * width;
      double* frame = dst + f * channels;
      for (int64_t k = 0; k < width; ++k) {
        const double after = out[k];
        const bool rotation = group->is_rotation[static_cast<size_t>(k)];
        MetricsAccumulator& metrics = group->metrics[static_cast<size_t>(k)];
        if (group->accumulator != nullptr) {  // Rotation columns: written above.
          if (!rotation) frame[columns[static_cast<size_t>(k)]] = after;
          metrics.AddAfter(after);
          continue;
        }
        frame[columns[static_cast<size_t>(k)]] = after;
        if (rotation) continue;  // Wrapped back, its metrics taken before (Smooth).
        const double before = group->input[static_cast<size_t>((first + f) * width + k)];
        metrics.Add(before, after);
        if (std::isnan(before) && std::isnan(after)) MarkUnfilled(*group, k, first + f);
      }
    }
    // Up to this chunk's last frame, neither is read again.
    const int64_t end = (first + count) * width;
    if (!group->input.empty()) ReleasePages(group->input.data(), group->input.data() + end);
    if (!group->raw.empty()) ReleasePages(group->raw.data(), group->raw.data() + end);
    if (whole != nullptr) ReleasePages(whole->data(), whole->data() + end);
  }
  wire::WriteSamples(samples, response_encoding_,
                     {out->mutable_samples(), out->mutable_raw_samples()});
  for (int d = 0; d < derivatives_; ++d) {
    wire::WriteSamples(derivatives[d], response_encoding_, derivative_fields[d]);
  }
  sent_frames_ += count;
}

v1::ClipSummary ClipSession::Summary() const {
  v1::ClipSummary summary;
  summary.set_frames(frames_);
  summary.set_channels(channels());
  for (int64_t c = 0; c < channels(); ++c) summary.add_results();
  int64_t flagged = 0;
  double max_pct = 0.0;
  for (const auto& group : groups_) {
    for (size_t k = 0; k < group->plan.channels.size(); ++k) {
      const int64_t c = group->plan.channels[k];
      MetricsAccumulator metrics = group->metrics[k];
      if (!group->result->residual_rms.empty()) {
        metrics.SetResidualRms(group->result->residual_rms[k]);
      }
      const ChannelMetrics m = metrics.Finish(thresholds_);
      v1::ChannelResult* result = summary.mutable_results(static_cast<int>(c));
      *result = group->result->reports[k];
      result->set_name(channel_names_[static_cast<size_t>(c)]);
      result->set_filter(std::string(group->filter().name()));
      ToProto(m, *result->mutable_metrics());
      if (group->rotation != nullptr) result->set_rotation_group(group->rotation->plan().name);
      if (m.needs_review) ++flagged;
      max_pct = std::max(max_pct, m.pct_sm1);
    }
  }
  std::vector<const Group*> rotations;
  for (const auto& group : groups_) {
    if (group->rotation != nullptr) rotations.push_back(group.get());
  }
  std::sort(rotations.begin(), rotations.end(),
            [](const Group* a, const Group* b) { return a->plan.rotation < b->plan.rotation; });
  for (const Group* group : rotations) {
    *summary.add_rotations() = group->rotation->Result(thresholds_, channel_names_);
  }
  summary.set_channels_needing_review(flagged);
  summary.set_max_pct_sm1(max_pct);
  return summary;
}

}  // namespace smoothd::server
