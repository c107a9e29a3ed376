// From a mocap file to a SmoothClip or StreamFilter request, and derivatives back to a file.
#ifndef SMOOTHD_CLIENT_CLIP_REQUEST_H_
#define SMOOTHD_CLIENT_CLIP_REQUEST_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/args.h"
#include "client/filter_flags.h"
#include "client/formats/mocap_clip.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

// --asf FILE and --frame-rate HZ: how to read IN.
std::vector<FlagSpec> ClipInputFlags();
absl::StatusOr<MocapClip> ReadClipFromFlags(const std::string& path, const Args& args);

// The header of a SmoothClip call for `clip` (channels, rate, frame count) with `filter`.
v1::ClipHeader MakeClipHeader(const MocapClip& clip, const FilterChoice& filter);

// The configuration of a StreamFilter call for `clip`'s channels.
v1::StreamConfig MakeStreamConfig(const MocapClip& clip, const FilterChoice& filter);

// Writes per-second derivatives (frames x channels, frame-major) as CSV with clip's channels.
absl::Status WriteDerivativeCsv(const MocapClip& clip, const std::vector<double>& values,
                                const std::string& path);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_CLIP_REQUEST_H_
