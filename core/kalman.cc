#include "core/kalman.h"

#include <cmath>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

absl::Status CheckPositive(const char* field, double v) {
  if (std::isfinite(v) && v > 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrFormat("kalman.%s = %g: must be a finite number > 0", field, v));
}

absl::Status CheckNonNegative(const char* field, double v) {
  if (std::isfinite(v) && v >= 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrFormat("kalman.%s = %g: must be a finite number >= 0", field, v));
}

}  // namespace

absl::Status ValidateKalmanParams(const KalmanParams& params) {
  if (absl::Status s = CheckPositive("measurement_error", params.measurement_error); !s.ok()) {
    return s;
  }
  if (params.initial_estimate_error.has_value()) {
    if (absl::Status s = CheckPositive("initial_estimate_error", *params.initial_estimate_error);
        !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = CheckNonNegative("process_noise", params.process_noise); !s.ok()) return s;
  if (absl::Status s = CheckNonNegative("adaptive_process_noise", params.adaptive_process_noise);
      !s.ok()) {
    return s;
  }
  if (params.initial_estimate.has_value() && !std::isfinite(*params.initial_estimate)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "kalman.initial_estimate = %g: must be finite", *params.initial_estimate));
  }
  return absl::OkStatus();
}

absl::StatusOr<ScalarKalman> ScalarKalman::Create(const KalmanParams& params) {
  if (absl::Status s = ValidateKalmanParams(params); !s.ok()) return s;
  return ScalarKalman(params);
}

void ScalarKalman::Reset() {
  estimate_error_ = params_.EffectiveInitialEstimateError();
  gain_ = 0.0;
  started_ = params_.initial_estimate.has_value();
  estimate_ = started_ ? *params_.initial_estimate : NAN;
}

double ScalarKalman::Filter(double measurement) {
  const bool textbook = params_.convention == KalmanConvention::kTextbook;
  if (std::isnan(measurement)) {
    // No measurement: the estimate is held, and only the process noise adds to its error.
    if (textbook && started_) estimate_error_ += params_.process_noise;
    return estimate_;
  }
  if (!started_) {
    // The first estimate is the first measurement; the step below then leaves it unchanged.
    estimate_ = measurement;
    started_ = true;
  }
  gain_ = estimate_error_ / (estimate_error_ + params_.measurement_error);  // Eq. 6.
  const double previous = estimate_;
  estimate_ = previous + gain_ * (measurement - previous);                   // Eq. 7.
  if (textbook) {
    estimate_error_ = (1.0 - gain_) * estimate_error_ + params_.process_noise +
                      params_.adaptive_process_noise * std::abs(estimate_ - previous);  // Eq. 8.
  }
  // The paper convention leaves Eest at its initial value (see KalmanConvention::kPaper).
  return estimate_;
}

absl::StatusOr<FrameMatrix> KalmanFilterClip(const ClipView& clip, const KalmanParams& params) {
  absl::StatusOr<ScalarKalman> filter = ScalarKalman::Create(params);
  if (!filter.ok()) return filter.status();
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  FrameMatrix out(clip.frames, clip.channels);
  for (int64_t c = 0; c < clip.channels; ++c) {
    filter->Reset();
    for (int64_t f = 0; f < clip.frames; ++f) out(f, c) = filter->Filter(clip.at(f, c));
  }
  return out;
}

}  // namespace smoothd
