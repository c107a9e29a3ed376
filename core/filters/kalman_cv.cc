#include "core/filters/kalman_cv.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/signal/channel_runner.h"

namespace smoothd {
namespace {

// R = sigma_z^2 and q stay within the house's variance bound (core/filters/kalman.cc: past 1e100
// the covariances overflow); the lower bounds keep Q^-1 ~ 12 / (q dt^3) finite at 1e7 Hz.
constexpr double kMinMeasurementNoise = 1e-50, kMaxMeasurementNoise = 1e50;
constexpr double kMinProcessNoise = 1e-100, kMaxProcessNoise = 1e100;
constexpr double kMaxWholeFrames = 9007199254740992.0;  // 2^53: every count below is exact.

absl::Status CheckRange(const char* field, double v, double lo, double hi) {
  if (v >= lo && v <= hi) return absl::OkStatus();  // False for NaN.
  return absl::InvalidArgumentError(absl::StrFormat(
      "constant_velocity.%s = %g: must be a finite number in [%g, %g]", field, v, lo, hi));
}

// The constants of one frame step (dt = 1 / frame_rate) that the backward pass uses.
struct StepModel {
  double dt, r, q;
  double q00, q01, q11;  // Q.
  // G = F' Q^-1 F = (1 / q) [[12 / dt^3, 6 / dt^2], [6 / dt^2, 4 / dt]], and det(G).
  double g00, g01, g11, det_g;

  StepModel(const ConstantVelocityParams& params, double frame_rate)
      : dt(1.0 / frame_rate),
        r(params.measurement_noise * params.measurement_noise),
        q(params.process_noise),
        q00(q * dt * dt * dt / 3.0),
        q01(q * dt * dt / 2.0),
        q11(q * dt),
        g00(12.0 / (q * dt * dt * dt)),
        g01(6.0 / (q * dt * dt)),
        g11(4.0 / (q * dt)),
        det_g(12.0 / (q * q * dt * dt * dt * dt)) {}
};

}  // namespace

const ParamTable<ConstantVelocityParams>& ConstantVelocityParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<ConstantVelocityParams>(
        "constant_velocity",
        "Constant-velocity Kalman filter (position and velocity, white-noise acceleration); "
        "offline followed by the Rauch-Tung-Striebel smoother; needs the frame rate.");
    t->Add(
        "measurement_noise", [](auto& p) -> auto& { return p.measurement_noise; },
        ParamSpec()
            .Range(Between(kMinMeasurementNoise, kMaxMeasurementNoise))
            .Doc("A sample's noise standard deviation (not a variance), in its unit."));
    t->Add(
        "process_noise", [](auto& p) -> auto& { return p.process_noise; },
        ParamSpec()
            .Range(Between(kMinProcessNoise, kMaxProcessNoise))
            .Doc("The acceleration's spectral density q, unit^2/s^3."));
    t->Add(
        "forward_only", [](auto& p) -> auto& { return p.forward_only; },
        ParamSpec()
            .Doc("Offline: the causal filter alone, without the smoother.")
            .Limits("streams are always forward only: leave it unset there"));
    return t;
  }();
  return *table;
}

absl::Status ValidateConstantVelocityParams(const ConstantVelocityParams& params) {
  return ConstantVelocityParamTable().Check(params);
}

ConstantVelocityKalman::ConstantVelocityKalman(const ConstantVelocityParams& params,
                                               double frame_rate) {
  const StepModel m(params, frame_rate);
  dt_ = m.dt;
  r_ = m.r;
  q_ = m.q;
  q00_ = m.q00;
  q01_ = m.q01;
  q11_ = m.q11;
  Reset();
}

absl::StatusOr<ConstantVelocityKalman> ConstantVelocityKalman::Create(
    const ConstantVelocityParams& params, double frame_rate) {
  if (absl::Status s = ValidateConstantVelocityParams(params); !s.ok()) return s;
  if (absl::Status s = CheckRange("frame_rate", frame_rate, kMinFrameRate, kMaxFrameRate);
      !s.ok()) {
    return s;
  }
  return ConstantVelocityKalman(params, frame_rate);
}

void ConstantVelocityKalman::Reset() {
  position_ = velocity_ = 0.0;
  p00_ = p01_ = p11_ = 0.0;
  frames_since_first_ = 0.0;
  started_ = velocity_known_ = false;
}

absl::Status ConstantVelocityKalman::Restore(const State& s) {
  if (!(std::isfinite(s.position) && std::isfinite(s.velocity) &&
        std::isfinite(s.position_variance) && std::isfinite(s.covariance) &&
        std::isfinite(s.velocity_variance) && std::isfinite(s.frames_since_first))) {
    return absl::InvalidArgumentError("constant_velocity state: every value must be finite");
  }
  if (s.velocity_known && !s.started) {
    return absl::InvalidArgumentError(
        "constant_velocity state: velocity_known without started is not a state of this filter");
  }
  if (s.velocity_known &&
      !(s.position_variance > 0.0 && s.velocity_variance > 0.0 &&
        s.covariance * s.covariance < s.position_variance * s.velocity_variance)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "constant_velocity state: covariance [[%g, %g], [%g, %g]] must be positive definite",
        s.position_variance, s.covariance, s.covariance, s.velocity_variance));
  }
  if (s.started && !s.velocity_known &&
      !(s.frames_since_first >= 0.0 && s.frames_since_first < kMaxWholeFrames &&
        std::floor(s.frames_since_first) == s.frames_since_first)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "constant_velocity state: frames_since_first = %g: must be a whole number >= 0",
        s.frames_since_first));
  }
  position_ = s.position;
  velocity_ = s.velocity;
  p00_ = s.position_variance;
  p01_ = s.covariance;
  p11_ = s.velocity_variance;
  frames_since_first_ = s.frames_since_first;
  started_ = s.started;
  velocity_known_ = s.velocity_known;
  return absl::OkStatus();
}

double ConstantVelocityKalman::Filter(double z) {
  const bool missing = std::isnan(z);
  if (!started_) {
    if (missing) return kNaN;
    // The first sample: position z (variance R), velocity diffuse (mean 0); see the header.
    position_ = z;
    velocity_ = 0.0;
    frames_since_first_ = 0.0;
    started_ = true;
    return position_;
  }
  if (!velocity_known_) {
    frames_since_first_ += 1.0;
    if (missing) return position_;  // A diffuse velocity of mean 0 predicts the first sample.
    // The second sample, h after the first: the exact diffuse-prior posterior (the header).
    const double h = frames_since_first_ * dt_;
    velocity_ = (z - position_) / h;
    position_ = z;
    p00_ = r_;
    p01_ = r_ / h;
    p11_ = (2.0 * r_ + q_ * h * h * h / 3.0) / (h * h);
    velocity_known_ = true;
    return position_;
  }
  // Predict: x = F x, P = F P F' + Q.
  position_ += dt_ * velocity_;
  p00_ += dt_ * (2.0 * p01_ + dt_ * p11_) + q00_;
  p01_ += dt_ * p11_ + q01_;
  p11_ += q11_;
  if (missing) return position_;
  // Update with H = [1, 0]: S = P00 + R, K = P H' / S, P -= K S K' (the symmetric form, on the
  // three distinct entries, so P stays symmetric). P00 and P01 scale by R / S and cannot change
  // sign; P11 - P01^2 / S >= P11 R / S by Cauchy-Schwarz, so nothing cancels catastrophically.
  const double s = p00_ + r_;
  const double k0 = p00_ / s, k1 = p01_ / s;
  const double innovation = z - position_;
  position_ += k0 * innovation;
  velocity_ += k1 * innovation;
  const double shrink = r_ / s;  // 1 - K0.
  p11_ -= k1 * p01_;
  p01_ *= shrink;
  p00_ *= shrink;
  return position_;
}

absl::StatusOr<FrameMatrix> FilterConstantVelocity(const ClipView& clip,
                                                   const ConstantVelocityParams& params) {
  absl::StatusOr<ConstantVelocityKalman> prototype =
      ConstantVelocityKalman::Create(params, clip.frame_rate);
  if (!prototype.ok()) return prototype.status();
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  return RunPerChannel(clip, *prototype);
}

absl::StatusOr<ConstantVelocityFit> FitConstantVelocity(const ClipView& clip,
                                                        const ConstantVelocityParams& params) {
  absl::StatusOr<ConstantVelocityKalman> prototype =
      ConstantVelocityKalman::Create(params, clip.frame_rate);
  if (!prototype.ok()) return prototype.status();
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  const int64_t frames = clip.frames, channels = clip.channels;
  const size_t nc = static_cast<size_t>(channels);
  const StepModel m(params, clip.frame_rate);

  // Forward pass: the filtered means go straight into the result (the backward pass overwrites
  // them in place, frame k reading frame k + 1's smoothed state), the filtered covariances into
  // `cov` (3 doubles a sample). Per channel: its first and second valid frames and first sample.
  ConstantVelocityFit out{FrameMatrix(frames, channels), FrameMatrix(frames, channels)};
  std::vector<double> cov(static_cast<size_t>(frames) * nc * 3);
  std::vector<ConstantVelocityKalman> filters(nc, *prototype);
  std::vector<int64_t> first(nc, -1), second(nc, -1);
  std::vector<double> first_sample(nc, 0.0);
  for (int64_t f = 0; f < frames; ++f) {
    const double* y = clip.samples.data() + f * channels;
    double* pos = out.position.data() + f * channels;
    double* vel = out.velocity.data() + f * channels;
    double* p = cov.data() + static_cast<size_t>(f) * nc * 3;
    for (size_t c = 0; c < nc; ++c) {
      ConstantVelocityKalman& k = filters[c];
      pos[c] = k.Filter(y[c]);
      const ConstantVelocityKalman::State s = k.state();
      vel[c] = s.velocity;  // 0 before the first sample: the backward pass replaces it.
      p[3 * c] = s.position_variance;
      p[3 * c + 1] = s.covariance;
      p[3 * c + 2] = s.velocity_variance;
      if (first[c] < 0 && s.started) {
        first[c] = f;
        first_sample[c] = y[c];
      }
      if (second[c] < 0 && s.velocity_known) second[c] = f;
    }
  }

  // Backward pass, from the last frame (smoothed = filtered) down.
  const double dt = m.dt;
  for (int64_t f = frames - 2; f >= 0; --f) {
    double* pos = out.position.data() + f * channels;
    double* vel = out.velocity.data() + f * channels;
    const double* next_pos = pos + channels;
    const double* next_vel = vel + channels;
    const double* p = cov.data() + static_cast<size_t>(f) * nc * 3;
    for (size_t c = 0; c < nc; ++c) {
      if (second[c] >= 0 && f >= second[c]) {
        // The RTS step: x_s = x_f + C (x_s,next - F x_f), C = P F' (F P F' + Q)^-1.
        const double p00 = p[3 * c], p01 = p[3 * c + 1], p11 = p[3 * c + 2];
        const double b00 = p00 + dt * (2.0 * p01 + dt * p11) + m.q00;
        const double b01 = p01 + dt * p11 + m.q01;
        const double b11 = p11 + m.q11;
        const double d0 = next_pos[c] - (pos[c] + dt * vel[c]);
        const double d1 = next_vel[c] - vel[c];
        const double det = b00 * b11 - b01 * b01;
        const double u0 = (b11 * d0 - b01 * d1) / det;  // (F P F' + Q)^-1 d.
        const double u1 = (b00 * d1 - b01 * d0) / det;
        pos[c] += (p00 + dt * p01) * u0 + p01 * u1;  // P F' u.
        vel[c] += (p01 + dt * p11) * u0 + p11 * u1;
        continue;
      }
      // Before the state is proper the filtered covariance is infinite, so the step is taken in
      // information form: x_s = argmin (x' I x - 2 i' x) + |x_s,next - F x|^2_{Q^-1}, where the
      // filtered information (I, i) is that of the one sample z1 seen so far. Written about
      // x0 = F^-1 x_s,next (the minimizer without z1), the correction is exact and cancels nothing.
      const double x0_pos = next_pos[c] - dt * next_vel[c];
      const double x0_vel = next_vel[c];
      if (f < first[c]) {
        pos[c] = x0_pos;  // No sample yet: I = 0, the line runs back.
        vel[c] = x0_vel;
        continue;
      }
      // z1 = a' x_f + noise of variance s, a = [1, -tau], tau = time since z1, s = R + q tau^3 / 3
      // (the process noise since z1 seen backwards). With M = a a' / s + G:
      //   x_s = x0 + M^-1 a (z1 - a' x0) / s,  det M = det G + a' adj(G) a / s,
      //   adj(M) a = [G11 + tau G01, -(G01 + tau G00)]  (the a a' / s terms cancel exactly).
      const double tau = static_cast<double>(f - first[c]) * dt;
      const double s = m.r + m.q * tau * tau * tau / 3.0;
      const double det = m.det_g + (m.g11 + tau * (2.0 * m.g01 + tau * m.g00)) / s;
      const double e = (first_sample[c] - (x0_pos - tau * x0_vel)) / (s * det);
      pos[c] = x0_pos + (m.g11 + tau * m.g01) * e;
      vel[c] = x0_vel - (m.g01 + tau * m.g00) * e;
    }
  }
  return out;
}

}  // namespace smoothd
