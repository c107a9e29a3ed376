#include "server/stream_gaps.h"

namespace smoothd::server {

void StreamGaps::Add(int64_t frame, bool missing, bool filled) {
  if (!missing) {
    open = false;
    return;
  }
  if (!open) {
    open = true;
    if (listed.size() < max_listed) {
      v1::Gap& gap = listed.emplace_back();
      gap.set_first_frame(frame);
      gap.set_filled(true);
    } else {
      ++not_listed;
    }
  }
  if (not_listed > 0) return;  // The run going on is not listed.
  v1::Gap& gap = listed.back();
  gap.set_frame_count(gap.frame_count() + 1);
  if (!filled) gap.set_filled(false);
}

}  // namespace smoothd::server
