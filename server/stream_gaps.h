// A channel's gap report, one sample at a time: the first max_listed runs of missing samples
// listed, the later ones counted, so that a stream of any length keeps O(1) per channel (a
// clip answered as it arrives lists them all, as a clip's report does).
#ifndef SMOOTHD_SERVER_STREAM_GAPS_H_
#define SMOOTHD_SERVER_STREAM_GAPS_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

struct StreamGaps {
  static constexpr size_t kMaxListed = 1000;
  size_t max_listed = kMaxListed;
  std::vector<v1::Gap> listed;
  int64_t not_listed = 0;
  bool open = false;  // The last frame was missing: the last run goes on.

  // Frame `frame` was missing (or not); `filled`: the output has a value there.
  void Add(int64_t frame, bool missing, bool filled);
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_STREAM_GAPS_H_
