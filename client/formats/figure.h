// What a clip's motion looks like: the points to draw per frame (a skeleton's joints, a
// capture's markers) as forward kinematics of the clip's channels, for smoothctl report, whose
// page evaluates it (client/report/report_figure.js, tested against scipy in tests/cli/report_test.py).
//
// One rule serves every format. A node's world rotation is its parent's times its own
//   R = R_parent * pre * R(op_1) * R(op_2) * ... * post   (each op a rotation about x, y or z by
//                                                          a channel's value times its scale)
// and its origin is
//   p = p_parent + R_parent * translation + (offset_in_own_frame ? R : R_parent) * offset,
// translation the sum of its translation ops (a channel's value along x, y or z). A root's
// parent is the identity at the origin.
//   BVH: a node per joint and End Site; offset the OFFSET, ops the CHANNELS in their order
//        (intrinsic Euler angles, degrees), R_parent carrying the offset.
//   ASF/AMC: a node per segment at the end of its bone; pre = C, post = C^-1 with C the axis
//        (extrinsic, so the ops are the rotation dofs last first), offset = length * direction,
//        turned by the bone's own rotation (as the Acclaim format and CMU's amc2bvh do).
//   C3D, TRC and any clip with "NAME.X", "NAME.Y", "NAME.Z" position channels: a root node per
//        marker, translated by its three channels.
#ifndef SMOOTHD_CLIENT_FORMATS_FIGURE_H_
#define SMOOTHD_CLIENT_FORMATS_FIGURE_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/formats/mocap_clip.h"

namespace smoothd::client {

struct FigureOp {
  int channel = 0;     // Index into MocapClip::channels.
  int axis = 0;        // 0 = x, 1 = y, 2 = z.
  double scale = 1.0;  // Rotations: to radians (pi / 180 for degrees).
};

struct FigureNode {
  std::string name;
  int parent = -1;  // An earlier node, or -1.
  std::array<double, 3> offset = {0, 0, 0};
  std::array<double, 9> pre = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // Row-major.
  std::array<double, 9> post = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<FigureOp> rotations, translations;
};

struct Figure {
  enum class Kind { kNone, kSkeleton, kMarkers };
  Kind kind = Kind::kNone;
  bool offset_in_own_frame = false;  // ASF/AMC.
  int up_axis = 1;                   // The vertical axis: y for BVH, ASF/AMC, TRC; z for C3D.
  std::vector<FigureNode> nodes;     // Parents before children.
};

// The figure of `clip`: its skeleton (BVH, ASF/AMC), else its markers (position channel
// triples), else Kind::kNone. Errors are a skeleton the file's layout describes but that
// cannot be drawn (an ASF hierarchy with a cycle), naming the segment.
absl::StatusOr<Figure> FigureOf(const MocapClip& clip);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_FIGURE_H_
