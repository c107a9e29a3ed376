// BVH (Biovision hierarchy): a HIERARCHY of joints with CHANNELS, then MOTION with one line of
// values per frame. Channels are named "JOINT.CHANNEL" ("Hips.Zrotation"), in the order the
// hierarchy declares them, which is the order of the values on a motion line. A joint whose
// CHANNELS line names three rotations about different axes is a rotation group (MocapClip::
// rotation_groups): intrinsic Euler angles in the line's order ("Zrotation Xrotation
// Yrotation" is "ZXY"), in degrees, named after the joint.
//
// The frame count is the number of motion lines present, whatever "Frames:" says: Blender's
// importer (io_anim_bvh, import_bvh.py) parses "Frames:" but then reads every non-blank line
// after "Frame Time:" as a frame, and so do we (blank lines are skipped, as Blender does). The
// count read is kept in the layout; the writer writes the true count of the frames it writes.
#ifndef SMOOTHD_CLIENT_FORMATS_BVH_FORMAT_H_
#define SMOOTHD_CLIENT_FORMATS_BVH_FORMAT_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/formats/mocap_clip.h"

namespace smoothd::client {

// What a BVH writer gives back unchanged: the text through "MOTION", the frame lines' labels,
// and the layout of a motion line.
struct BvhLayout : ClipLayout {
  // The hierarchy as read, for drawing it (client/formats/figure.h): each ROOT, JOINT and End
  // Site ("JOINT.end") in file order, with its parent (an earlier joint; -1 for a ROOT), its
  // OFFSET and the clip channels its CHANNELS line declares, in that order.
  struct Joint {
    std::string name;
    int parent = -1;
    std::array<double, 3> offset = {0, 0, 0};
    std::vector<size_t> channels;
  };
  std::vector<Joint> joints;

  std::vector<std::string> header_lines;  // "HIERARCHY" .. "MOTION", verbatim.
  std::string frames_label = "Frames:";   // The "Frames:" line up to its number.
  int64_t declared_frames = 0;            // What "Frames:" said (may differ from the lines read).
  std::string frame_time_line;            // Verbatim; rewritten only if the frame rate changes.
  std::string frame_time_label = "Frame Time:";
  double frame_rate = 0.0;    // 1 / Frame Time, as read.
  std::string motion_indent;  // Leading whitespace of the first motion line.
  std::vector<std::string> channel_names;
  std::string eol = "\n";
  bool final_eol = true;  // Whether the file's last line was terminated.
};

// Errors are INVALID_ARGUMENT "PATH:LINE: what was expected".
absl::StatusOr<MocapClip> ReadBvh(const std::string& path);

// `clip` must carry a BvhLayout with the same channels. BVH has no missing value: a NaN or
// infinite sample is an INVALID_ARGUMENT naming its frame (1-based) and channel.
absl::Status WriteBvh(const MocapClip& clip, const std::string& path);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_BVH_FORMAT_H_
