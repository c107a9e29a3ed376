// The clip: frames x channels of samples at a fixed frame rate.
//
// Layout: frame-major (row-major frames x channels), sample (f, c) at data[f * channels + c].
// This is the order frames arrive on the wire and in every mocap file (one line a frame), and it
// is the fast order for the B-spline: the p + 1 basis values of a frame are shared by all its
// channels, so a frame's row is read once and updates every channel's right-hand side.
//
// A missing sample is NaN. +-Inf is never a valid sample.
#ifndef SMOOTHD_CORE_SIGNAL_CLIP_H_
#define SMOOTHD_CORE_SIGNAL_CLIP_H_

#include <cstdint>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "absl/types/span.h"

namespace smoothd {

// Frames x channels, frame-major. The value type every offline filter returns.
using FrameMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A read-only view over caller memory: no copy is made.
struct ClipView {
  absl::Span<const double> samples;  // frames * channels values, frame-major.
  int64_t frames = 0;
  int64_t channels = 0;
  double frame_rate = 120.0;  // Hz; the paper's clip (CMU 11_01) is 120 Hz.

  static ClipView Of(const FrameMatrix& m, double frame_rate) {
    return ClipView{absl::MakeConstSpan(m.data(), static_cast<size_t>(m.size())), m.rows(),
                    m.cols(), frame_rate};
  }
  double at(int64_t frame, int64_t channel) const {
    return samples[static_cast<size_t>(frame * channels + channel)];
  }
  Eigen::Map<const FrameMatrix> matrix() const {
    return Eigen::Map<const FrameMatrix>(samples.data(), frames, channels);
  }
};

// Checks the shape, the frame rate and the samples: at least one frame and one channel,
// samples.size() == frames * channels, a finite positive frame rate, no +-Inf sample, and
// every channel with at least one valid (non-NaN) sample. Messages name the field.
absl::Status ValidateClip(const ClipView& clip);

// Frame rates a clip may have: wide around mocap's 30 Hz to 10 kHz, and narrow enough that a
// clip's duration and a frame's time stay far from overflow and underflow.
constexpr double kMinFrameRate = 1e-3;
constexpr double kMaxFrameRate = 1e7;

// The shape part of ValidateClip: frames >= 1, channels >= 1, a finite frame rate > 0.
absl::Status ValidateClipShape(int64_t frames, int64_t channels, double frame_rate);

// The error for a +-Inf sample, naming where it is.
absl::Status InfiniteSampleError(int64_t frame, int64_t channel, double value);

// Time of frame f in seconds, the first frame at t = 0.
inline double FrameTime(int64_t frame, double frame_rate) {
  return static_cast<double>(frame) / frame_rate;
}

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SIGNAL_CLIP_H_
