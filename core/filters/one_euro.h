// The 1€ filter (Casiez, Roussel, Vogel, "1€ Filter: A Simple Speed-based Low-pass Filter for
// Noisy Input in Interactive Systems", CHI 2012): a first-order low-pass whose cutoff rises with
// the signal's speed, so that it removes jitter at rest and lags little in fast motion. One
// channel a filter, one step a sample.
//
// It follows the authors' reference implementation (casiez/OneEuroFilter, cpp/ and python/), whose
// conformance vectors it reproduces (tests/core/filters/one_euro_test.cc):
//   alpha(cutoff) = 1 / (1 + tau / te),  tau = 1 / (2 pi cutoff),  te = 1 / frequency
//   dx  = (x - x_hat_prev) * frequency, 0 at the first sample        (the speed, units/s)
//   edx = low-pass of dx with alpha(d_cutoff)
//   cutoff = min_cutoff + beta |edx|
//   x_hat  = alpha(cutoff) x + (1 - alpha(cutoff)) x_hat_prev
// The speed is taken from the previous *output* x_hat_prev, as in the paper's pseudocode and the
// reference code since its 08/2023 fix ("use lastFilteredValue"); the older form (the previous
// raw sample) misses the authors' ground truth by 0.076, 76 times their tolerance.
#ifndef SMOOTHD_CORE_FILTERS_ONE_EURO_H_
#define SMOOTHD_CORE_FILTERS_ONE_EURO_H_

#include <limits>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

struct OneEuroParams {
  // Hz: the cutoff at rest. 1 Hz is the reference code's default and its conformance setting.
  double min_cutoff = 1.0;
  // Hz per (signal unit / s): how fast the cutoff rises with speed. It depends on the signal's
  // unit; the conformance vectors use 0.1. For mocap channels in degrees (or cm) at 120 Hz, 2.0
  // puts the paper's clip channel (CMU 11_01 root RZ) in the paper's acceptable band: %SM1 =
  // 13.7 (Eq. 10; 10-15 % is acceptable, Section 2.4), RMS deviation 0.22 deg. With 0.1 the same
  // channel lags up to 7.6 deg behind the kick and %SM1 = 31.9, past the paper's 30 % review mark.
  double beta = 2.0;
  // Hz: the cutoff of the speed's own low-pass. 1 Hz is the paper's and the reference's value.
  double d_cutoff = 1.0;
};

// The parameters' table (core/params/param_table.h): "one_euro".
const ParamTable<OneEuroParams>& OneEuroParamTable();

// The table's ranges: min_cutoff and d_cutoff finite and > 0, beta finite and >= 0.
absl::Status ValidateOneEuroParams(const OneEuroParams& params);

class OneEuroFilter {
 public:
  // frequency_hz (finite, > 0) is the rate assumed until two timestamps give one: a clip's
  // frame rate.
  static absl::StatusOr<OneEuroFilter> Create(const OneEuroParams& params, double frequency_hz);

  // Filters sample x taken at time t (seconds) and returns the filtered value.
  //  - The frequency becomes 1 / (t - t_prev) when t > t_prev (t_prev: the time of the previous
  //    valid sample); when t does not increase the previous frequency is kept, as the reference
  //    does, and t still becomes t_prev (a clock that restarts is measured from its new start).
  //    A non-finite t, or a step so small that 1 / (t - t_prev) overflows, keeps the frequency
  //    and t_prev.
  //  - A NaN x is a missing sample: the last output is returned (NaN before the first valid
  //    sample) and nothing changes, so the next valid sample's dt spans the gap.
  double Filter(double x, double t);
  void Reset();

  double value() const { return started_ ? value_ : kNaN; }  // The last output.
  double frequency() const { return frequency_; }            // Hz, as the next step uses it.

  // Everything the filter remembers: a filter of the same parameters given Restore(state())
  // continues bit for bit.
  struct State {
    double value = 0.0;       // x_hat, the last output.
    double derivative = 0.0;  // edx, the filtered speed, signal units per second.
    double frequency = 0.0;   // Hz.
    double last_time = 0.0;   // Seconds, meaningful when has_time.
    bool started = false;     // A valid sample has been filtered.
    bool has_time = false;    // last_time holds a valid sample's time.
  };
  State state() const { return {value_, derivative_, frequency_, last_time_, started_, has_time_}; }
  // Fails, changing nothing, unless the frequency is finite and > 0 and the values in use
  // (value and derivative when started, last_time when has_time) are finite.
  absl::Status Restore(const State& state);

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  OneEuroFilter(const OneEuroParams& params, double frequency_hz)
      : params_(params), initial_frequency_(frequency_hz) {
    Reset();
  }
  double Alpha(double cutoff) const;

  OneEuroParams params_;
  double initial_frequency_ = 0.0;
  double value_ = 0.0;
  double derivative_ = 0.0;
  double frequency_ = 0.0;
  double last_time_ = 0.0;
  bool started_ = false;
  bool has_time_ = false;
};

// Runs a OneEuroFilter over every channel of the clip, frame f at t = f / frame_rate (so the
// frequency is the frame rate, divided by the gap's length after a gap); missing samples give
// the channel's last output, NaN before its first valid sample.
absl::StatusOr<FrameMatrix> FilterOneEuro(const ClipView& clip, const OneEuroParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_ONE_EURO_H_
