// ASF (Acclaim skeleton file), as far as an AMC motion and a drawing of it need: each segment's
// degrees of freedom in the order its AMC line gives values, the angle unit, and the geometry
// (direction, length, axis, hierarchy) that forward kinematics needs (client/formats/skeleton.h).
#ifndef SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_
#define SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace smoothd::client {

struct AsfSegment {
  std::string name;               // "root", "lfemur".
  std::vector<std::string> dofs;  // As the ASF writes them: root "TX" .. "RZ", bones "rx" .. "l".
  std::string parent;             // From :hierarchy; empty for the root (and an unlinked bone).
  std::array<double, 3> direction = {0, 0, 0};  // Unit vector, in the skeleton's global frame.
  double length = 0.0;                          // In the file's length unit.
  // The bone's local frame: Euler angles (the angle unit) about `axis_order`'s axes, extrinsic
  // (the Acclaim convention, as the dofs are). The root's is its "orientation" and "axis".
  std::array<double, 3> axis = {0, 0, 0};
  std::string axis_order = "XYZ";
};

struct AsfSkeleton {
  std::string path;
  bool degrees = true;  // ":units angle deg" (the Acclaim default) or "rad".
  std::array<double, 3> root_position = {0, 0, 0};  // ":root position".
  std::vector<AsfSegment> segments;                 // root first, then the bones in file order.

  const AsfSegment* Find(const std::string& name) const;
};

// Errors are INVALID_ARGUMENT "PATH:LINE: what was expected", NOT_FOUND for a missing file.
absl::StatusOr<AsfSkeleton> ReadAsf(const std::string& path);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_
