#include "core/filters/one_euro.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/signal/channel_runner.h"

namespace smoothd {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxFinite = std::numeric_limits<double>::max();

absl::Status CheckPositive(const char* what, const char* field, double v) {
  if (std::isfinite(v) && v > 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrFormat("%s%s = %g: must be a finite number > 0", what, field, v));
}

// The reference's LowPassFilter step a x + (1 - a) s, written s + a (x - s): the same number up
// to rounding, and a constant input then stays exactly constant (a x + (1 - a) x drifts by ulps).
// Samples near DBL_MAX can overflow it (and the speed); clamping keeps +-Inf, and the NaN of
// Inf - Inf that would follow, out of the state.
double Blend(double a, double x, double s) {
  return std::clamp(s + a * (x - s), -kMaxFinite, kMaxFinite);
}

}  // namespace

const ParamTable<OneEuroParams>& OneEuroParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<OneEuroParams>(
        "one_euro",
        "The 1-euro filter (Casiez, Roussel & Vogel 2012): adaptive low-pass, little lag when "
        "moving fast; needs the frame rate.");
    t->Add(
        "min_cutoff", [](auto& p) -> auto& { return p.min_cutoff; },
        ParamSpec().Range(Above(0.0)).Doc("Hz: the cutoff at rest."));
    t->Add(
        "beta", [](auto& p) -> auto& { return p.beta; },
        ParamSpec()
            .Range(AtLeast(0.0))
            .Doc("The cutoff's increase per unit of speed (Hz per "
                 "unit/s)."));
    t->Add(
        "d_cutoff", [](auto& p) -> auto& { return p.d_cutoff; },
        ParamSpec().Range(Above(0.0)).Doc("Hz: the cutoff of the speed's own low-pass."));
    return t;
  }();
  return *table;
}

absl::Status ValidateOneEuroParams(const OneEuroParams& params) {
  return OneEuroParamTable().Check(params);
}

absl::StatusOr<OneEuroFilter> OneEuroFilter::Create(const OneEuroParams& params,
                                                    double frequency_hz) {
  if (absl::Status s = ValidateOneEuroParams(params); !s.ok()) return s;
  if (absl::Status s = CheckPositive("one_euro.", "frequency_hz", frequency_hz); !s.ok()) return s;
  return OneEuroFilter(params, frequency_hz);
}

void OneEuroFilter::Reset() {
  value_ = 0.0;
  derivative_ = 0.0;
  frequency_ = initial_frequency_;
  last_time_ = 0.0;
  started_ = false;
  has_time_ = false;
}

absl::Status OneEuroFilter::Restore(const State& state) {
  if (absl::Status s = CheckPositive("one_euro state: ", "frequency", state.frequency); !s.ok()) {
    return s;
  }
  if (state.started && !(std::isfinite(state.value) && std::isfinite(state.derivative))) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "one_euro state: value = %g, derivative = %g: a started filter's must be finite",
        state.value, state.derivative));
  }
  if (state.has_time && !std::isfinite(state.last_time)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("one_euro state: last_time = %g: must be finite", state.last_time));
  }
  value_ = state.started ? state.value : 0.0;
  derivative_ = state.started ? state.derivative : 0.0;
  frequency_ = state.frequency;
  last_time_ = state.has_time ? state.last_time : 0.0;
  started_ = state.started;
  has_time_ = state.has_time;
  return absl::OkStatus();
}

double OneEuroFilter::Alpha(double cutoff) const {
  // The reference's alpha(), term for term. An overflowing cutoff (beta |edx| = Inf) passes the
  // sample through, which is the limit of the formula.
  if (!(cutoff <= kMaxFinite)) return 1.0;
  const double te = 1.0 / frequency_;
  const double tau = 1.0 / (2.0 * kPi * cutoff);
  return 1.0 / (1.0 + tau / te);
}

double OneEuroFilter::Filter(double x, double t) {
  if (std::isnan(x)) return value();
  if (std::isfinite(t)) {
    if (has_time_ && t > last_time_) {
      // A step too small for 1 / dt to be finite, or too large (t - last_time_ overflowing
      // to +Inf, 1 / dt = 0), keeps the frequency: it must stay finite and > 0.
      const double f = 1.0 / (t - last_time_);
      if (f > 0.0 && f <= kMaxFinite) frequency_ = f;
    }
    last_time_ = t;
    has_time_ = true;
  }
  if (!started_) {
    // Both low-passes start at their first input: x_hat = x and edx = dx = 0.
    value_ = x;
    derivative_ = 0.0;
    started_ = true;
    return value_;
  }
  const double dx = std::clamp((x - value_) * frequency_, -kMaxFinite, kMaxFinite);
  derivative_ = Blend(Alpha(params_.d_cutoff), dx, derivative_);
  const double cutoff = params_.min_cutoff + params_.beta * std::abs(derivative_);
  value_ = Blend(Alpha(cutoff), x, value_);
  return value_;
}

absl::StatusOr<FrameMatrix> FilterOneEuro(const ClipView& clip, const OneEuroParams& params) {
  absl::StatusOr<OneEuroFilter> prototype = OneEuroFilter::Create(params, clip.frame_rate);
  if (!prototype.ok()) return prototype.status();
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  return RunPerChannel(clip, *prototype);
}

}  // namespace smoothd
