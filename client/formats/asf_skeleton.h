// ASF (Acclaim skeleton file), as far as an AMC motion needs it: each segment's degrees of
// freedom in the order its AMC line gives values, and the angle unit.
#ifndef SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_
#define SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace smoothd::client {

struct AsfSegment {
  std::string name;               // "root", "lfemur".
  std::vector<std::string> dofs;  // As the ASF writes them: root "TX" .. "RZ", bones "rx" .. "l".
};

struct AsfSkeleton {
  std::string path;
  bool degrees = true;               // ":units angle deg" (the Acclaim default) or "rad".
  std::vector<AsfSegment> segments;  // root first, then the bones in file order.

  const AsfSegment* Find(const std::string& name) const;
};

// Errors are INVALID_ARGUMENT "PATH:LINE: what was expected", NOT_FOUND for a missing file.
absl::StatusOr<AsfSkeleton> ReadAsf(const std::string& path);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FORMATS_ASF_SKELETON_H_
