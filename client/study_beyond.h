// `smoothctl study`, beyond the paper: the methods smoothd added (most cited by the paper), each
// with its automatic or default parameters, on the same channel as Tables 4-7. One more
// SmoothClip call, so that a server without them still gives Tables 4-7.
#ifndef SMOOTHD_CLIENT_STUDY_BEYOND_H_
#define SMOOTHD_CLIENT_STUDY_BEYOND_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "client/connection.h"
#include "client/study_table.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

struct BeyondConfig {
  std::string method;  // The row's label.
  v1::FilterSpec filter;
};

// B-spline with m by GCV and by the %SM1 band, P-spline and Whittaker (GCV), Butterworth 6 Hz,
// Savitzky-Golay, 1-euro, constant-velocity RTS, and a robust (Huber) B-spline with m = 100
// clipped to the channel's `valid_samples`.
std::vector<BeyondConfig> BeyondConfigs(int64_t valid_samples);

// What the Beyond-the-paper call gave: its configurations and result, or why it failed.
struct Beyond {
  std::vector<BeyondConfig> configs;
  std::optional<ClipResult> result;
  std::string error;
  v1::Capabilities caps;  // For the defaults' labels; empty, they say "server defaults".
};

inline constexpr char kBeyondTitle[] =
    "Beyond the paper. Other methods on the same channel, each with its automatic or default "
    "parameters";

// One row per configuration: method, the parameter it used (what the server chose, or its
// defaults per `caps`), %SM1, %SM2, RMS deviation, review.
StudyTable MakeBeyondTable(const std::vector<BeyondConfig>& configs, const v1::ClipSummary& summary,
                           const v1::Capabilities& caps);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_STUDY_BEYOND_H_
