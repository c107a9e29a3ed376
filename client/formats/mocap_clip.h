// A motion-capture clip as read from a file: channels, samples, and what the writer needs to
// give back the same file (hierarchy, comments, layout) with the samples replaced.
#ifndef SMOOTHD_CLIENT_FORMATS_MOCAP_CLIP_H_
#define SMOOTHD_CLIENT_FORMATS_MOCAP_CLIP_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

enum class ClipFormat { kBvh, kAmc, kCsv };

struct MocapChannel {
  std::string name;  // As the file names it: "Hips.Zrotation", "root.RZ", a CSV header.
  v1::ChannelKind kind = v1::CHANNEL_KIND_OTHER;
};

// Format-specific content kept for writing back (defined by each format's reader).
struct ClipLayout {
  virtual ~ClipLayout() = default;
};

struct MocapClip {
  ClipFormat format = ClipFormat::kCsv;
  std::vector<MocapChannel> channels;
  double frame_rate = 120.0;
  int64_t frames = 0;
  std::vector<double> samples;               // frames x channels, frame-major; NaN = missing.
  std::shared_ptr<const ClipLayout> layout;  // Null for a clip not read from a file.
};

struct ReadOptions {
  std::string asf_path;  // AMC: the skeleton; empty = found beside the AMC file.
  // CSV without a time column: the frame rate (a time column, if present, sets it).
  double csv_frame_rate = 120.0;
};

// By extension: .bvh, .amc, .csv (case-insensitive).
std::optional<ClipFormat> FormatFromPath(const std::string& path);

// Reads a clip. Errors are INVALID_ARGUMENT "FILE:LINE: what was expected" for malformed
// content, NOT_FOUND for a missing file (or skeleton).
absl::StatusOr<MocapClip> ReadClip(const std::string& path, const ReadOptions& options = {});

// Writes `clip` in `format` (default: the clip's own). The same format as read preserves all
// that was not smoothed (hierarchy, offsets, comments, channel order, frame time); CSV can be
// written from any clip; BVH or AMC from a clip of another format is an error.
absl::Status WriteClip(const MocapClip& clip, const std::string& path,
                       std::optional<ClipFormat> format = std::nullopt);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_MOCAP_CLIP_H_
