// What every file-reader target checks of a clip it read: a consistent shape, and that writing
// it back and reading that again gives the same channels and every sample bit for bit (README:
// "Reading then writing without smoothing gives back every value exactly").
#ifndef SMOOTHD_TESTS_FUZZ_READER_CHECKS_H_
#define SMOOTHD_TESTS_FUZZ_READER_CHECKS_H_

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/formats/mocap_clip.h"
#include "tests/fuzz/fuzz_util.h"

namespace smoothd::fuzz {

inline void CheckShape(const client::MocapClip& clip, bool missing_allowed) {
  SMOOTHD_FUZZ_CHECK(clip.frames >= 0, "");
  SMOOTHD_FUZZ_CHECK(
      clip.samples.size() == static_cast<size_t>(clip.frames) * clip.channels.size(),
      absl::StrCat(clip.samples.size(), " samples, ", clip.frames, " x ", clip.channels.size()));
  SMOOTHD_FUZZ_CHECK(std::isfinite(clip.frame_rate) && clip.frame_rate > 0,
                     absl::StrCat("frame rate ", clip.frame_rate));
  SMOOTHD_FUZZ_CHECK(clip.layout != nullptr, "a clip read from a file keeps its layout");
  for (size_t i = 0; i < clip.samples.size(); ++i) {
    const double v = clip.samples[i];
    SMOOTHD_FUZZ_CHECK(!std::isinf(v), absl::StrCat("sample ", i, " is infinite"));
    SMOOTHD_FUZZ_CHECK(missing_allowed || !std::isnan(v), absl::StrCat("sample ", i, " is NaN"));
  }
}

// Writes `clip` to `path` in its own format, reads it back with `read`, compares.
inline void CheckRoundTrip(const client::MocapClip& clip, const std::string& path,
                           const std::function<absl::StatusOr<client::MocapClip>()>& read) {
  // Known finding: ReadCsv keeps a bare '\r' inside a header cell in the channel's name,
  // which WriteCsv then refuses ("holds a comma or line break").
  if (!Strict() && clip.format == client::ClipFormat::kCsv) {
    for (const client::MocapChannel& c : clip.channels) {
      if (c.name.find('\r') != std::string::npos) return;
    }
    // Known finding: a one-column clip whose last sample is missing is written as a blank
    // last line, which reads back as no row (or none at all without a final line break).
    if (clip.channels.size() == 1 && !clip.samples.empty() && std::isnan(clip.samples.back())) {
      return;
    }
  }
  const absl::Status written = client::WriteClip(clip, path);
  SMOOTHD_FUZZ_CHECK(written.ok(), written.ToString());
  const absl::StatusOr<client::MocapClip> again = read();
  SMOOTHD_FUZZ_CHECK(again.ok(), again.status().ToString());
  SMOOTHD_FUZZ_CHECK(again->channels.size() == clip.channels.size(),
                     absl::StrCat(again->channels.size(), " != ", clip.channels.size()));
  for (size_t c = 0; c < clip.channels.size(); ++c) {
    SMOOTHD_FUZZ_CHECK(
        again->channels[c].name == clip.channels[c].name,
        absl::StrCat("\"", again->channels[c].name, "\" != \"", clip.channels[c].name, "\""));
    SMOOTHD_FUZZ_CHECK(again->channels[c].kind == clip.channels[c].kind, clip.channels[c].name);
  }
  SMOOTHD_FUZZ_CHECK(again->frames == clip.frames,
                     absl::StrCat(again->frames, " != ", clip.frames));
  SMOOTHD_FUZZ_CHECK(again->frame_rate == clip.frame_rate,
                     absl::StrCat(again->frame_rate, " != ", clip.frame_rate));
  for (size_t i = 0; i < clip.samples.size(); ++i) {
    SMOOTHD_FUZZ_CHECK(
        SameSample(again->samples[i], clip.samples[i]),
        absl::StrCat("sample ", i, ": ", again->samples[i], " != ", clip.samples[i]));
  }
  std::remove(path.c_str());
}

}  // namespace smoothd::fuzz

#endif  // SMOOTHD_TESTS_FUZZ_READER_CHECKS_H_
