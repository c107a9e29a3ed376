// The clients the reliability tests put a server under: live-capture StreamFilter streams and
// SmoothClip loops, each checking every answer it gets, so that "zero errors, every frame
// accounted for" is counted rather than assumed.
#ifndef SMOOTHD_TESTS_RELIABILITY_LOAD_CLIENTS_H_
#define SMOOTHD_TESTS_RELIABILITY_LOAD_CLIENTS_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "grpcpp/grpcpp.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::reliability {

std::string CodeName(grpc::StatusCode code);

// ---------------------------------------------------------------------------------------------
// StreamFilter

// One live capture: 1 frame of `channels` a request, paced at `rate_hz` (0 = closed loop: the
// next request as soon as the answer is in), Kalman at its defaults.
struct StreamLoad {
  int channels = 132;
  double rate_hz = 120.0;
  uint32_t seed = 0;  // The signal's phase and noise: every stream's differs, so crosstalk shows.
  std::chrono::seconds deadline{120};
};

struct StreamOutcome {
  grpc::Status status;
  int64_t sent = 0;      // Frame requests written.
  int64_t answered = 0;  // Responses checked right: in order, same sequence, 1 frame, values.
  int64_t wrong = 0;     // Responses out of order, of the wrong size, or with other values.
  std::string first_wrong;
  bool summary = false;  // A StreamSummary ended the stream.
  int64_t summary_frames = -1;
  int64_t summary_requests = -1;

  // OK with every request answered right and a summary counting them all.
  bool Complete() const {
    return status.ok() && wrong == 0 && answered == sent && summary && summary_frames == sent &&
           summary_requests == sent;
  }
  // Silently truncated: the server said OK but something is missing or wrong.
  bool SilentlyTruncated() const { return status.ok() && !Complete(); }
};

// Runs one stream until `stop` is set (then half-closes and reads the summary) or until the
// server ends it. Every answer is compared with core's ScalarKalman fed the same samples: the
// server runs the same code, so the values must be identical, bit for bit.
StreamOutcome RunKalmanStream(v1::Smoothd::Stub& stub, const StreamLoad& load,
                              const std::atomic<bool>& stop);

// ---------------------------------------------------------------------------------------------
// SmoothClip

struct ClipLoad {
  int channels = 132;
  int64_t frames = 5000;
  int64_t chunk_frames = 1000;
  bool declare_frame_count = true;  // Fitted as chunks arrive; false: buffered, then fitted.
  double control_points_per_second = 12.0;  // frames / 10 at 120 Hz, as bench/core_bench.
  int derivatives = 0;
  uint32_t seed = 0;
};

// The requests of one clip (header, then chunks), built once and reused by every call.
std::vector<v1::SmoothClipRequest> ClipRequests(const ClipLoad& load);

struct ClipOutcome {
  grpc::Status status;
  int64_t frames_back = 0;        // Frames in the ClipFrames chunks.
  bool contiguous = true;         // first_frame and frame_count follow on, sizes match.
  bool summary = false;           // A ClipSummary came last,
  int64_t summary_frames = -1;    // with this frame count
  int64_t summary_channels = -1;  // and this many channel results.
  uint64_t hash = 0;              // FNV-1a of every output sample's bits, in order.

  bool Complete(const ClipLoad& load) const {
    return status.ok() && contiguous && frames_back == load.frames && summary &&
           summary_frames == load.frames && summary_channels == load.channels;
  }
};

// One call: every request written (as long as the server takes them), half-close, every
// response read and checked.
ClipOutcome RunClip(v1::Smoothd::Stub& stub, const std::vector<v1::SmoothClipRequest>& requests,
                    std::chrono::milliseconds deadline);

struct ClipLoopOutcome {
  int64_t calls = 0;
  int64_t complete = 0;    // OK, whole output, summary, and the reference's bits.
  int64_t truncated = 0;   // OK but incomplete: the failure that must never happen.
  int64_t mismatched = 0;  // Complete but other values than the reference call's.
  std::map<std::string, int64_t> failures;  // Non-OK status code name: calls.
  std::string first_failure;
  std::chrono::steady_clock::time_point first_failure_at{};  // When the client saw it.
};

// Calls RunClip back to back until `stop` (or, with `stop_on_failure`, the first non-OK call).
ClipLoopOutcome RunClipLoop(v1::Smoothd::Stub& stub, const ClipLoad& load,
                            const std::vector<v1::SmoothClipRequest>& requests,
                            uint64_t reference_hash, const std::atomic<bool>& stop,
                            bool stop_on_failure);

}  // namespace smoothd::reliability

#endif  // SMOOTHD_TESTS_RELIABILITY_LOAD_CLIENTS_H_
