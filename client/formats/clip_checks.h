// Checks every writer makes of the clip it is given, so each names the problem the same way.
#ifndef SMOOTHD_CLIENT_FORMATS_CLIP_CHECKS_H_
#define SMOOTHD_CLIENT_FORMATS_CLIP_CHECKS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "client/formats/mocap_clip.h"

namespace smoothd::client {

// samples.size() == frames x channels, frames >= 0, and a finite frame rate > 0.
absl::Status CheckClipShape(const MocapClip& clip, const std::string& path);

// For formats without a missing value (BVH, AMC): the first NaN or infinite sample, named by
// frame (1-based, as the files number them) and channel.
absl::Status CheckAllFinite(const MocapClip& clip, const std::string& path,
                            absl::string_view format);

// The clip's channel names are `expected` (the ones the layout was read with), in order.
absl::Status CheckChannelNames(const MocapClip& clip, const std::vector<std::string>& expected,
                               const std::string& path);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_CLIP_CHECKS_H_
