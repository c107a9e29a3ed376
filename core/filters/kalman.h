// The scalar Kalman filter of the paper (Section 2.3, Eqs. 6-8), one channel at a time.
#ifndef SMOOTHD_CORE_FILTERS_KALMAN_H_
#define SMOOTHD_CORE_FILTERS_KALMAN_H_

#include <optional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

enum class KalmanConvention {
  // Eqs. 6-8 with process noise in Eq. 8:
  //   Eest = (1 - KG) Eest + q + q_adaptive |EST_t - EST_{t-1}|,
  // the constant q of the random-walk model (the standard Kalman prediction P += Q, here folded
  // into the update) and the adaptive term of the widely used SimpleKalmanFilter form. Without it
  // (pure Eqs. 6-8) the
  // gain decays to zero and the output freezes, which is not what the paper's figures show.
  // With q > 0 the gain settles at K, the root of q = K^2 Emea / (1 - K).
  kTextbook,
  // Reproduces the paper's published Kalman numbers (Tables 3-7): they behave like a constant
  // gain KG = E / (E + Emea) with E about 0.00105, i.e. Eq. 8 never updating Eest. This
  // convention holds Eest at its initial value.
  kPaper,
};

struct KalmanParams {
  // The paper's tuning parameter (Tables 3-7 use 0.005, 0.01 and 0.02), in squared signal units.
  double measurement_error = 0.01;
  // Eest at the first step. Unset: the textbook convention starts at measurement_error (the
  // first estimate is the first measurement, so its error is a measurement's); the paper
  // convention at kPaperEstimateError, which reproduces the published tables.
  std::optional<double> initial_estimate_error;
  // q, added to Eest at every step (textbook convention only); squared units per frame.
  // 1e-4 with Emea = 0.01 settles the gain at 0.095.
  double process_noise = 1e-4;
  // q_adaptive, times |EST_t - EST_{t-1}| added to Eest (textbook convention only).
  double adaptive_process_noise = 0.0;
  // The first estimate. Unset: the first valid measurement.
  std::optional<double> initial_estimate;
  KalmanConvention convention = KalmanConvention::kTextbook;

  // E that reproduces the paper's Kalman SM1 values within 0.3 % on CMU 11_01 root RZ.
  static constexpr double kPaperEstimateError = 0.00105;

  double EffectiveInitialEstimateError() const {
    if (initial_estimate_error.has_value()) return *initial_estimate_error;
    return convention == KalmanConvention::kPaper ? kPaperEstimateError : measurement_error;
  }
};

// The parameters' table (core/params/param_table.h): "kalman".
const ParamTable<KalmanParams>& KalmanParamTable();

// Checks the table's ranges: the errors > 0 and the process noises >= 0, all <= 1e100 (past it
// the estimate error overflows), the initial estimate finite.
absl::Status ValidateKalmanParams(const KalmanParams& params);

// One channel's filter: explicit state, one step a sample.
class ScalarKalman {
 public:
  static absl::StatusOr<ScalarKalman> Create(const KalmanParams& params);

  // Takes one measurement and returns the new estimate. A NaN measurement is missing: the
  // estimate is held (its error still grows by the process noise). Before any valid
  // measurement (and with no initial_estimate) the estimate is NaN.
  double Filter(double measurement);
  void Reset();

  double estimate() const { return estimate_; }
  double estimate_error() const { return estimate_error_; }
  double gain() const { return gain_; }
  bool started() const { return started_; }
  // Everything the filter remembers, so that a stream can go on elsewhere: a filter of the
  // same parameters given Restore(state()) continues bit for bit.
  struct State {
    double estimate = 0.0, estimate_error = 0.0, gain = 0.0;
    bool started = false;
  };
  State state() const { return {estimate_, estimate_error_, gain_, started_}; }
  // Fails, changing nothing, unless the error is finite and > 0 and a started estimate finite.
  absl::Status Restore(const State& state);

  // Sets the estimate and its error, as FilterKalman's vectorized loop left them.
  void SetState(double estimate, double estimate_error) {
    estimate_ = estimate;
    estimate_error_ = estimate_error;
  }

 private:
  explicit ScalarKalman(const KalmanParams& params) : params_(params) { Reset(); }

  KalmanParams params_;
  double estimate_ = 0.0;        // EST_t.
  double estimate_error_ = 0.0;  // Eest.
  double gain_ = 0.0;            // KG of the last step.
  bool started_ = false;
};

// Runs a ScalarKalman over every channel of the clip.
absl::StatusOr<FrameMatrix> FilterKalman(const ClipView& clip, const KalmanParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_KALMAN_H_
