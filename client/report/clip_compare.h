// Two files of one clip, the original and a smoothed one, measured as smoothd measures a call:
// a ClipSummary with each channel's metrics (core/signal/metrics.h: the same differences
// before and after, so a filled gap is not counted) and gaps, and each rotation group's
// geodesic metrics (core/signal/rotation.h). For `smoothctl report IN OUT`, where no server
// call made the smoothed file.
#ifndef SMOOTHD_CLIENT_REPORT_CLIP_COMPARE_H_
#define SMOOTHD_CLIENT_REPORT_CLIP_COMPARE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "client/formats/mocap_clip.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

// INVALID_ARGUMENT unless `smoothed` has the original's channels (names, in order) and frame
// count, naming the first difference. `groups` are measured as rotations (their channels'
// results name them); `review_threshold` is %SM1's, as the server's --review_threshold.
absl::StatusOr<v1::ClipSummary> CompareClips(const MocapClip& original, const MocapClip& smoothed,
                                             const std::vector<v1::RotationGroup>& groups,
                                             double review_threshold);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_REPORT_CLIP_COMPARE_H_
