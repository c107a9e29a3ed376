#include "client/formats/clip_checks.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "absl/strings/str_cat.h"

namespace smoothd::client {

absl::Status CheckClipShape(const MocapClip& clip, const std::string& path) {
  if (clip.frames < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("write ", path, ": clip.frames = ", clip.frames, " is negative"));
  }
  const size_t expected = static_cast<size_t>(clip.frames) * clip.channels.size();
  if (clip.samples.size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("write ", path, ": clip.samples has ", clip.samples.size(),
                     " values, expected frames x channels = ", clip.frames, " x ",
                     clip.channels.size(), " = ", expected));
  }
  if (!std::isfinite(clip.frame_rate) || clip.frame_rate <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "write ", path, ": clip.frame_rate = ", clip.frame_rate, " must be finite and > 0"));
  }
  return absl::OkStatus();
}

absl::Status CheckAllFinite(const MocapClip& clip, const std::string& path,
                            absl::string_view format) {
  const size_t channels = clip.channels.size();
  for (size_t i = 0; i < clip.samples.size(); ++i) {
    if (std::isfinite(clip.samples[i])) continue;
    return absl::InvalidArgumentError(
        absl::StrCat("write ", path, ": frame ", i / channels + 1, ", channel '",
                     clip.channels[i % channels].name, "' is ", clip.samples[i], ": ", format,
                     " has no missing value; fill the gap (e.g. smooth with the B-spline) first"));
  }
  return absl::OkStatus();
}

absl::Status CheckChannelNames(const MocapClip& clip, const std::vector<std::string>& expected,
                               const std::string& path) {
  if (clip.channels.size() != expected.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("write ", path, ": the clip has ", clip.channels.size(),
                     " channels, the file it was read from has ", expected.size()));
  }
  for (size_t c = 0; c < expected.size(); ++c) {
    if (clip.channels[c].name != expected[c]) {
      return absl::InvalidArgumentError(
          absl::StrCat("write ", path, ": channel ", c, " is '", clip.channels[c].name,
                       "', the file it was read from has '", expected[c], "' there"));
    }
  }
  return absl::OkStatus();
}

}  // namespace smoothd::client
