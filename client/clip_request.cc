#include "client/clip_request.h"

namespace smoothd::client {

std::vector<FlagSpec> ClipInputFlags() {
  return {
      {"asf", "FILE", "AMC input: the skeleton.", "beside the AMC (11_01.amc -> 11.asf)", false},
      {"frame-rate", "HZ", "CSV input without a time column: its frame rate.", "120"}};
}

absl::StatusOr<MocapClip> ReadClipFromFlags(const std::string& path, const Args& args) {
  ReadOptions options;
  options.asf_path = args.Get("asf");
  if (args.Has("frame-rate")) {
    absl::StatusOr<double> rate = args.GetDouble("frame-rate");
    if (!rate.ok()) return rate.status();
    options.csv_frame_rate = *rate;
  }
  return ReadClip(path, options);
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
