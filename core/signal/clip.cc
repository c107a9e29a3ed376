#include "core/signal/clip.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_format.h"

namespace smoothd {

absl::Status ValidateClipShape(int64_t frames, int64_t channels, double frame_rate) {
  if (frames <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("clip.frames = %d: a clip needs at least one frame", frames));
  }
  if (channels <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("clip.channels = %d: a clip needs at least one channel", channels));
  }
  if (!(frame_rate >= kMinFrameRate && frame_rate <= kMaxFrameRate)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("clip.frame_rate = %g: must be between %g and %g frames per second",
                        frame_rate, kMinFrameRate, kMaxFrameRate));
  }
  return absl::OkStatus();
}

absl::Status InfiniteSampleError(int64_t frame, int64_t channel, double value) {
  return absl::InvalidArgumentError(absl::StrFormat(
      "clip sample at frame %d, channel %d is %s: samples must be finite (NaN marks a missing "
      "sample)",
      frame, channel, value > 0 ? "+Inf" : "-Inf"));
}

absl::Status ValidateClip(const ClipView& clip) {
  if (absl::Status s = ValidateClipShape(clip.frames, clip.channels, clip.frame_rate); !s.ok()) {
    return s;
  }
  if (static_cast<int64_t>(clip.samples.size()) != clip.frames * clip.channels) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "clip.samples has %d values, expected frames x channels = %d x %d = %d",
        clip.samples.size(), clip.frames, clip.channels, clip.frames * clip.channels));
  }
  // Frame by frame: a frame of finite samples (the usual case) is checked in one pass, and
  // marks every channel as having a valid sample.
  std::vector<char> has_valid(static_cast<size_t>(clip.channels), 0);
  bool all_have_valid = false;
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double* row = clip.samples.data() + f * clip.channels;
    double probe = 0.0;  // NaN if any sample is NaN or +-Inf.
    for (int64_t c = 0; c < clip.channels; ++c) probe += row[c] * 0.0;
    if (!std::isnan(probe)) {
      if (!all_have_valid) std::fill(has_valid.begin(), has_valid.end(), 1);
      all_have_valid = true;
      continue;
    }
    for (int64_t c = 0; c < clip.channels; ++c) {
      if (std::isinf(row[c])) return InfiniteSampleError(f, c, row[c]);
      if (!std::isnan(row[c])) has_valid[static_cast<size_t>(c)] = 1;
    }
  }
  for (int64_t c = 0; c < clip.channels; ++c) {
    if (!has_valid[static_cast<size_t>(c)]) {
      return absl::InvalidArgumentError(
          absl::StrFormat("clip channel %d has no valid sample: every one of its %d samples is NaN",
                          c, clip.frames));
    }
  }
  return absl::OkStatus();
}

}  // namespace smoothd
