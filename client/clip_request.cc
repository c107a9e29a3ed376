#include "client/clip_request.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "client/formats/file_io.h"

namespace smoothd::client {

namespace {

std::string FormatValues() {
  std::string values;
  for (const ClipFormatInfo& info : ClipFormats()) {
    absl::StrAppend(&values, values.empty() ? "" : "|", info.name);
  }
  return values;
}

absl::StatusOr<std::optional<ClipFormat>> NamedFormat(const Args& args, const std::string& flag) {
  if (!args.Has(flag)) return std::optional<ClipFormat>();
  const std::optional<ClipFormat> format = FormatFromName(args.Get(flag));
  if (!format) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", flag, " \"", args.Get(flag), "\": expected ", FormatNames()));
  }
  return format;
}

}  // namespace

std::vector<FlagSpec> ClipInputFlags() {
  return {
      {"asf", "FILE", "AMC input: the skeleton.", "beside the AMC (11_01.amc -> 11.asf)", false},
      {"frame-rate", "HZ", "CSV input without a time column: its frame rate.", "120"},
      {"in-format", FormatValues(), "Format of IN (needed when IN is - and --format is not IN's).",
       "IN's extension; for - (stdin), --format", false}};
}

absl::StatusOr<MocapClip> ReadClipFromFlags(const std::string& path, const Args& args) {
  ReadOptions options;
  options.asf_path = args.Get("asf");
  if (args.Has("frame-rate")) {
    absl::StatusOr<double> rate = args.GetDouble("frame-rate");
    if (!rate.ok()) return rate.status();
    options.csv_frame_rate = *rate;
  }
  absl::StatusOr<std::optional<ClipFormat>> format = NamedFormat(args, "in-format");
  if (!format.ok()) return format.status();
  if (!*format && path == kStdioPath) {
    format = NamedFormat(args, "format");
    if (!format.ok()) return format.status();
  }
  return ReadClip(path, options, *format);
}

std::vector<FlagSpec> ClipOutputFlags(bool gaps) {
  std::vector<FlagSpec> flags = {{"format", FormatValues(),
                                  "Format of OUT (and of IN when IN is -).",
                                  "OUT's extension, else IN's format", false}};
  if (gaps) {
    flags.push_back({"keep-gaps", "",
                     "Leave the input's gaps missing in OUT (C3D: occluded, residual -1) instead "
                     "of writing the filter's fill.",
                     ""});
  }
  return flags;
}

absl::StatusOr<std::optional<ClipFormat>> OutputFormatFromFlags(const std::string& out,
                                                                const Args& args) {
  if (out == kStdioPath && args.Has("json")) {
    return absl::InvalidArgumentError(
        "--json prints to stdout, where OUT - writes the clip: give OUT a file, or leave out "
        "--json (the table goes to stderr)");
  }
  absl::StatusOr<std::optional<ClipFormat>> format = NamedFormat(args, "format");
  if (!format.ok() || format->has_value()) return format;
  return FormatFromPath(out);
}

void KeepGaps(const MocapClip& input, std::vector<double>& smoothed) {
  for (size_t i = 0; i < smoothed.size() && i < input.samples.size(); ++i) {
    if (std::isnan(input.samples[i])) smoothed[i] = input.samples[i];
  }
}

namespace {

// The fields ClipHeader and StreamConfig share: channels, frame rate, filter, overrides, review,
// raw rotations.
template <typename Message>
Message Describe(const MocapClip& clip, const FilterChoice& filter) {
  Message message;
  for (const MocapChannel& c : clip.channels) {
    v1::Channel* channel = message.add_channels();
    channel->set_name(c.name);
    channel->set_kind(c.kind);
  }
  message.set_frame_rate(clip.frame_rate);
  *message.mutable_filter() = filter.filter;
  for (const v1::ChannelOverride& o : filter.overrides) *message.add_overrides() = o;
  if (filter.has_review_threshold) message.set_review_max_pct_sm1(filter.review_threshold);
  message.set_raw_rotations(filter.raw_rotations);
  return message;
}

}  // namespace

v1::ClipHeader MakeClipHeader(const MocapClip& clip, const FilterChoice& filter) {
  v1::ClipHeader header = Describe<v1::ClipHeader>(clip, filter);
  header.set_frame_count(clip.frames);
  return header;
}

v1::StreamConfig MakeStreamConfig(const MocapClip& clip, const FilterChoice& filter) {
  return Describe<v1::StreamConfig>(clip, filter);
}

namespace {

// `values` (frames x kept.size()) spread over `width` channels, NaN in the others.
std::vector<double> Spread(const std::vector<double>& values, const std::vector<size_t>& kept,
                           size_t width) {
  if (values.empty()) return values;
  const size_t frames = values.size() / kept.size();
  std::vector<double> out(frames * width, NAN);
  for (size_t f = 0; f < frames; ++f) {
    for (size_t k = 0; k < kept.size(); ++k) out[f * width + kept[k]] = values[f * kept.size() + k];
  }
  return out;
}

}  // namespace

absl::StatusOr<ClipFileResult> SmoothClipFile(const Connection& connection, const MocapClip& clip,
                                              const FilterChoice& filter, absl::Duration timeout,
                                              const std::function<void(int64_t)>& progress,
                                              const RetryPolicy& retry) {
  const size_t width = clip.channels.size();
  std::vector<bool> seen(width, false);
  for (size_t i = 0; i < clip.samples.size(); ++i) {
    if (!std::isnan(clip.samples[i])) seen[i % width] = true;
  }
  ClipFileResult out;
  std::vector<size_t> kept;
  for (size_t c = 0; c < width; ++c) {
    if (seen[c]) {
      kept.push_back(c);
    } else {
      out.unsmoothed.push_back(clip.channels[c].name);
    }
  }
  if (kept.size() == width) {
    absl::StatusOr<ClipResult> result = SmoothClip(connection, MakeClipHeader(clip, filter),
                                                   clip.samples, timeout, {}, progress, retry);
    if (!result.ok()) return result.status();
    out.result = *std::move(result);
    return out;
  }
  if (kept.empty()) {
    return absl::InvalidArgumentError("no channel has a sample: there is nothing to smooth");
  }
  MocapClip sent;
  sent.frame_rate = clip.frame_rate;
  sent.frames = clip.frames;
  for (size_t c : kept) sent.channels.push_back(clip.channels[c]);
  sent.samples.reserve(static_cast<size_t>(clip.frames) * kept.size());
  for (int64_t f = 0; f < clip.frames; ++f) {
    for (size_t c : kept) sent.samples.push_back(clip.samples[f * width + c]);
  }
  absl::StatusOr<ClipResult> result = SmoothClip(connection, MakeClipHeader(sent, filter),
                                                 sent.samples, timeout, {}, progress, retry);
  if (!result.ok()) return result.status();
  out.result = *std::move(result);
  out.result.samples = Spread(out.result.samples, kept, width);
  out.result.velocity = Spread(out.result.velocity, kept, width);
  out.result.acceleration = Spread(out.result.acceleration, kept, width);
  return out;
}

absl::Status WriteDerivativeCsv(const MocapClip& clip, const std::vector<double>& values,
                                const std::string& path) {
  MocapClip out;
  out.format = ClipFormat::kCsv;
  out.channels = clip.channels;
  out.frame_rate = clip.frame_rate;
  out.frames = clip.frames;
  out.samples = values;
  return WriteClip(out, path, ClipFormat::kCsv);
}

}  // namespace smoothd::client
