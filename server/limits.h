// The limits one smoothd process enforces; set by flags (server/main.cc), reported by
// GetCapabilities.
#ifndef SMOOTHD_SERVER_LIMITS_H_
#define SMOOTHD_SERVER_LIMITS_H_

#include <cstdint>
#include <string>

#include "absl/time/time.h"

namespace smoothd::server {

struct ServerLimits {
  // frames x channels of one SmoothClip: 100 M samples is 800 MB of doubles, 2.2 hours of a
  // 132-channel clip at 120 Hz.
  int64_t max_clip_samples = 100'000'000;
  int64_t max_channels = 4096;
  int64_t max_message_bytes = 16 << 20;  // Of one request (gRPC's receive limit).
  int64_t max_concurrent_streams = 128;  // SmoothClip + StreamFilter calls at once.
  // A stream that neither sends a request nor takes a response for this long is cancelled.
  absl::Duration idle_timeout = absl::Seconds(60);
  // What the calls in flight may hold together (server/memory_budget.h): 0 = no budget (the
  // in-process tests' default; smoothd always sets one). `memory_budget_source` says how it
  // was chosen, for GetCapabilities and the log.
  int64_t memory_budget = 0;
  std::string memory_budget_source;
  // How long a SmoothClip that does not fit waits for room before it is refused.
  absl::Duration memory_wait = absl::Seconds(2);
};

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_LIMITS_H_
