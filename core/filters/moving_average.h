// Moving-average filters (paper Section 2.1).
#ifndef SMOOTHD_CORE_FILTERS_MOVING_AVERAGE_H_
#define SMOOTHD_CORE_FILTERS_MOVING_AVERAGE_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

enum class MovingAverageWindow {
  // The paper's "asymmetric" window: the current sample and the window - 1 before it. Causal.
  kTrailing,
  // The paper's "symmetric" window: window = 2h + 1 samples centered on the current one.
  kCentered,
};

enum class MovingAverageConvention {
  // The textbook filter on the raw input. Where the window does not fit (the first window - 1
  // samples of a trailing window, h samples at each end of a centered one) it is truncated to
  // the samples that exist, as MATLAB's movmean(x, k) and pandas' rolling(min_periods=1) do.
  kTextbook,
  // Reproduces the paper's Tables 1 and 4-7 exactly: the authors averaged in place, so the past
  // values inside each window are already smoothed, and the samples where the window does not
  // fit keep their raw values (see README, "Paper compatibility").
  kPaper,
};

struct MovingAverageParams {
  int window = 3;  // Samples; the paper uses 2 and 3 (trailing), 3 and 5 (centered).
  MovingAverageWindow type = MovingAverageWindow::kCentered;
  MovingAverageConvention convention = MovingAverageConvention::kTextbook;
};

// The parameters' table (core/params/param_table.h): "moving_average".
const ParamTable<MovingAverageParams>& MovingAverageParamTable();

// Checks the table's ranges (window >= 1) and an odd window when centered. Does not know the
// clip length.
absl::Status ValidateMovingAverageParams(const MovingAverageParams& params);

// A clip of `frames` frames is long enough for the window.
absl::Status CheckMovingAverageWindow(const MovingAverageParams& params, int64_t frames);

// Smooths every channel of the clip. NaN samples are left out of the averages they fall in
// (MATLAB's 'omitnan'); an output sample whose whole window is NaN is NaN. window > frames is
// an error.
absl::StatusOr<FrameMatrix> FilterMovingAverage(const ClipView& clip,
                                                const MovingAverageParams& params);

// The textbook trailing moving average of one channel, one sample at a time, O(1) a sample.
// Sample for sample equal to FilterMovingAverage(kTrailing, kTextbook), which is computed with it.
class TrailingMovingAverage {
 public:
  static absl::StatusOr<TrailingMovingAverage> Create(int window);

  // Adds x (NaN counts as missing) and returns the mean of the last `window` samples seen
  // (fewer at the start), leaving out the NaN ones; NaN when all of them are NaN.
  double Filter(double x);
  void Reset();
  int window() const { return static_cast<int>(ring_.size()); }

  // Everything the filter remembers, so that a stream can go on elsewhere: a filter given
  // Restore(state()) continues bit for bit.
  struct State {
    std::vector<double> ring;  // The last `window` inputs, NaN for a missing one.
    int64_t next = 0;          // The slot the next sample goes to.
    double sum = 0.0, compensation = 0.0;
  };
  State state() const;
  // Fails, changing nothing, when `state` does not fit this filter (ring size, slot, finite).
  absl::Status Restore(const State& state);

 private:
  explicit TrailingMovingAverage(int window) : ring_(static_cast<size_t>(window), 0.0) {}

  std::vector<double> ring_;  // The last `window` inputs (NaN stored as 0 with valid_ false).
  std::vector<bool> valid_ = std::vector<bool>(ring_.size(), false);
  size_t next_ = 0;          // Ring slot the next sample goes to.
  int64_t valid_count_ = 0;  // Valid samples in the ring.
  // Neumaier-compensated running sum: exact enough that the mean of a long constant run stays
  // that constant, and no periodic re-summation is needed.
  double sum_ = 0.0;
  double compensation_ = 0.0;
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_MOVING_AVERAGE_H_
