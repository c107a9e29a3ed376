// The constant-velocity Kalman filter and its Rauch-Tung-Striebel smoother, one channel at a time.
//
// Model (Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and Navigation",
// 2001, Ch. 6: the discretized continuous white noise acceleration model): the state is
// [position, velocity], and from one frame to the next (dt = 1 / frame_rate)
//   x_{k+1} = F x_k + w_k,  F = [[1, dt], [0, 1]],  w_k ~ N(0, Q),
//   Q = q [[dt^3 / 3, dt^2 / 2], [dt^2 / 2, dt]],
//   z_k = H x_k + v_k,      H = [1, 0],             v_k ~ N(0, R), R = sigma_z^2.
// F and Q compose exactly (F(a) F(b) = F(a + b), F(b) Q(a) F(b)' + Q(b) = Q(a + b)), so a run of
// missing frames is the same model over a longer step.
//
// Initial state: a diffuse (infinite-variance) prior on position and velocity, treated exactly
// rather than as a large finite covariance. After the first valid sample z1 the position is z1
// (variance R) and the velocity is unknown; its mean is taken as 0, so the output holds z1. The
// second valid sample z2, h seconds later, makes the state proper: position z2, velocity
// (z2 - z1) / h, covariance [[R, R / h], [R / h, (2 R + q h^3 / 3) / h^2]], the limit of the Kalman
// update as the prior variance goes to infinity. No large number ever enters the covariance, so
// nothing cancels, and the smoother is then exactly the cubic smoothing spline (below).
//
// The RTS smoother of this model with that prior is the natural cubic smoothing spline
// (Wahba 1978; Wecker & Ansley 1983): its output g minimizes
//   sum_k (z_k - g(t_k))^2 / R + (1 / q) integral g''(t)^2 dt,
// i.e. scipy.interpolate.make_smoothing_spline with lam = R / q
// (tests/core/filters/kalman_cv_test.cc).
#ifndef SMOOTHD_CORE_FILTERS_KALMAN_CV_H_
#define SMOOTHD_CORE_FILTERS_KALMAN_CV_H_

#include <limits>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

struct ConstantVelocityParams {
  // sigma_z: the standard deviation of one sample's noise, in the signal's unit (R = sigma_z^2).
  // 0.2 (degrees, or cm) is the jitter of optical mocap joint angles and marker positions (a
  // few millimetres). It agrees with the paper's clip: the smoother's noise estimate on CMU 11_01
  // root RZ with these defaults, sqrt(RSS / (n - trace of the smoother matrix)), is 0.21 deg.
  double measurement_noise = 0.2;
  // q: the spectral density of the white acceleration, signal units^2 / s^3. With 0.2 it makes
  // lam = R / q = 8e-8 s^3, where the RTS smoother takes the paper's clip channel (CMU 11_01
  // root RZ) to %SM1 = 13.25 (Eq. 10), inside the paper's acceptable 10-15 % (Section 2.4). As a
  // motion: a velocity that wanders by sqrt(q dt) = 65 deg/s in one 120 Hz frame.
  double process_noise = 5e5;
  // Offline: the causal filter alone, without the RTS smoother. A stream is always forward only.
  bool forward_only = false;
};

// The parameters' table (core/params/param_table.h): "constant_velocity".
const ParamTable<ConstantVelocityParams>& ConstantVelocityParamTable();

// The table's ranges: measurement_noise in [1e-50, 1e50] (so that R stays in [1e-100, 1e100],
// the house's variance bound) and process_noise in [1e-100, 1e100].
absl::Status ValidateConstantVelocityParams(const ConstantVelocityParams& params);

class ConstantVelocityKalman {
 public:
  // frame_rate: in [kMinFrameRate, kMaxFrameRate] (core/signal/clip.h); one Filter call a frame.
  static absl::StatusOr<ConstantVelocityKalman> Create(const ConstantVelocityParams& params,
                                                       double frame_rate);

  // Takes one frame's sample and returns the filtered position. A NaN sample is missing: the
  // state is predicted only, and the prediction returned (NaN before the first valid sample,
  // the first sample held until the second gives a velocity).
  double Filter(double z);
  void Reset();

  // The last returned position; NaN before the first valid sample.
  double position() const { return started_ ? position_ : kNaN; }
  // Units per second: NaN before the first valid sample, 0 (the diffuse prior's mean) until the
  // second.
  double velocity() const { return started_ ? velocity_ : kNaN; }

  // Everything the filter remembers: a filter of the same parameters and frame rate given
  // Restore(state()) continues bit for bit.
  struct State {
    double position = 0.0, velocity = 0.0;  // The filtered mean.
    // The filtered covariance; all 0 until velocity_known (the velocity's variance is infinite).
    double position_variance = 0.0, covariance = 0.0, velocity_variance = 0.0;
    // Frames since the first valid sample, while it is the only one (position then holds it).
    double frames_since_first = 0.0;
    bool started = false;         // A valid sample has been seen.
    bool velocity_known = false;  // Two have: the state is proper.
  };
  State state() const {
    return {position_, velocity_, p00_, p01_, p11_, frames_since_first_, started_, velocity_known_};
  }
  // Fails, changing nothing, unless the state is one this filter can be in: finite, with a
  // positive definite covariance once velocity_known, a whole frames_since_first >= 0 before.
  absl::Status Restore(const State& state);

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  ConstantVelocityKalman(const ConstantVelocityParams& params, double frame_rate);

  double dt_, r_, q_;
  double q00_, q01_, q11_;  // Q.
  double position_ = 0.0, velocity_ = 0.0;
  double p00_ = 0.0, p01_ = 0.0, p11_ = 0.0;
  double frames_since_first_ = 0.0;
  bool started_ = false;
  bool velocity_known_ = false;
};

// The forward (causal) filter over every channel: frames x channels of filtered positions,
// bit for bit what one ConstantVelocityKalman a channel gives (NaN before a channel's first
// valid sample).
absl::StatusOr<FrameMatrix> FilterConstantVelocity(const ClipView& clip,
                                                   const ConstantVelocityParams& params);

struct ConstantVelocityFit {
  FrameMatrix position;  // frames x channels.
  FrameMatrix velocity;  // frames x channels, signal units per second.
};

// The forward filter and the RTS backward pass over every channel: the mean of each frame's
// state given the whole clip. Missing samples are filled by the smoother; frames before a
// channel's first or after its last valid sample continue its smoothed line (the spline's
// natural linear ends). No output is NaN. A channel with a single valid sample is that constant.
// O(frames x channels) time, 3 doubles a sample of scratch besides the output.
absl::StatusOr<ConstantVelocityFit> FitConstantVelocity(const ClipView& clip,
                                                        const ConstantVelocityParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_KALMAN_CV_H_
