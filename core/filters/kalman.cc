#include "core/filters/kalman.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/filters/kalman_step.h"

namespace smoothd {
namespace {

// Errors and noises are variances in squared signal units; past 1e100 the estimate error
// would overflow (found by fuzz_core_fits: q = 1.8e308 made every output NaN).
constexpr double kMaxVariance = 1e100;

}  // namespace

const ParamTable<KalmanParams>& KalmanParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<KalmanParams>(
        "kalman", "Scalar Kalman filter per channel (paper Section 2.3, Eqs. 6-8).");
    t->Add(
        "measurement_error", [](auto& p) -> auto& { return p.measurement_error; },
        ParamSpec()
            .Range(AboveAtMost(0.0, kMaxVariance))
            .Doc("Emea, a sample's error variance, in squared signal units."));
    t->Add(
        "initial_estimate_error", [](auto& p) -> auto& { return p.initial_estimate_error; },
        ParamSpec()
            .Range(AboveAtMost(0.0, kMaxVariance))
            .Doc("Eest at the first step.")
            .Default(absl::StrCat("measurement_error (textbook), ",
                                  KalmanParams::kPaperEstimateError, " (paper)")));
    t->Add(
        "process_noise", [](auto& p) -> auto& { return p.process_noise; },
        ParamSpec()
            .Range(Between(0.0, kMaxVariance))
            .Doc("q added to Eest every frame (textbook convention), squared units."));
    t->Add(
        "adaptive_process_noise", [](auto& p) -> auto& { return p.adaptive_process_noise; },
        ParamSpec()
            .Range(Between(0.0, kMaxVariance))
            .Doc("q_a: adds q_a |EST_t - EST_t-1| to Eest (textbook convention)."));
    t->Add(
        "initial_estimate", [](auto& p) -> auto& { return p.initial_estimate; },
        ParamSpec()
            .Doc("The estimate before the first measurement.")
            .Default("the first valid measurement"));
    t->Add(
        "convention", [](auto& p) -> auto& { return p.convention; },
        ParamSpec()
            .Choices({"textbook", "paper"})
            .Doc("Textbook (with process noise) or the paper's constant gain (Eest held)."));
    return t;
  }();
  return *table;
}

absl::Status ValidateKalmanParams(const KalmanParams& params) {
  return KalmanParamTable().Check(params);
}

absl::StatusOr<ScalarKalman> ScalarKalman::Create(const KalmanParams& params) {
  if (absl::Status s = ValidateKalmanParams(params); !s.ok()) return s;
  return ScalarKalman(params);
}

absl::Status ScalarKalman::Restore(const State& state) {
  if (!(std::isfinite(state.estimate_error) && state.estimate_error > 0.0) ||
      (state.started && !std::isfinite(state.estimate)) || !std::isfinite(state.gain)) {
    return absl::InvalidArgumentError("kalman state: not a state of this filter");
  }
  estimate_ = state.started ? state.estimate : NAN;
  estimate_error_ = state.estimate_error;
  gain_ = state.gain;
  started_ = state.started;
  return absl::OkStatus();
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
  if (textbook) {
    return internal::TextbookKalmanStep(measurement, params_.measurement_error,
                                        params_.process_noise, params_.adaptive_process_noise,
                                        estimate_, estimate_error_, gain_);
  }
  // The paper convention leaves Eest at its initial value (see KalmanConvention::kPaper).
  gain_ = estimate_error_ / (estimate_error_ + params_.measurement_error);  // Eq. 6.
  return internal::PaperKalmanStep(measurement, gain_, estimate_);
}

absl::StatusOr<FrameMatrix> FilterKalman(const ClipView& clip, const KalmanParams& params) {
  absl::StatusOr<ScalarKalman> prototype = ScalarKalman::Create(params);
  if (!prototype.ok()) return prototype.status();
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  // Frame by frame, every channel at once: the channels' states sit side by side, so a frame
  // whose channels are all measured and started runs as one vectorizable loop; any other frame
  // takes each channel's ScalarKalman step. Both give the same bits (core/filters/kalman_step.h).
  const int64_t channels = clip.channels;
  std::vector<ScalarKalman> filters(static_cast<size_t>(channels), *prototype);
  std::vector<double> estimate(static_cast<size_t>(channels)), error(static_cast<size_t>(channels));
  bool all_started = params.initial_estimate.has_value();
  for (int64_t c = 0; c < channels; ++c) {
    estimate[static_cast<size_t>(c)] = filters[static_cast<size_t>(c)].estimate();
    error[static_cast<size_t>(c)] = filters[static_cast<size_t>(c)].estimate_error();
  }
  const bool textbook = params.convention == KalmanConvention::kTextbook;
  const double r = params.measurement_error, q = params.process_noise,
               qa = params.adaptive_process_noise;
  const double paper_gain =
      params.EffectiveInitialEstimateError() / (params.EffectiveInitialEstimateError() + r);
  FrameMatrix out(clip.frames, channels);
  double* est = estimate.data();
  double* err = error.data();
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double* y = clip.samples.data() + f * channels;
    double* o = out.data() + f * channels;
    double probe = 0.0;  // NaN if any sample of the frame is.
    for (int64_t c = 0; c < channels; ++c) probe += y[c] * 0.0;
    if (all_started && !std::isnan(probe)) {
      if (textbook) {
        for (int64_t c = 0; c < channels; ++c) {
          double gain;
          o[c] = internal::TextbookKalmanStep(y[c], r, q, qa, est[c], err[c], gain);
        }
      } else {
        for (int64_t c = 0; c < channels; ++c)
          o[c] = internal::PaperKalmanStep(y[c], paper_gain, est[c]);
      }
      continue;
    }
    all_started = true;
    for (int64_t c = 0; c < channels; ++c) {
      ScalarKalman& k = filters[static_cast<size_t>(c)];
      k.SetState(est[c], err[c]);
      o[c] = k.Filter(y[c]);
      est[c] = k.estimate();
      err[c] = k.estimate_error();
      all_started = all_started && k.started();
    }
  }
  return out;
}

}  // namespace smoothd
