// The centered running median (Tukey, "Exploratory Data Analysis", 1977, ch. 7: running medians
// of 3 and 5 as smoothers that ignore isolated wild values): each output sample is the median of
// the window of samples centered on it. It removes spikes (a marker swap, a dropout that reads
// as a jump) that a linear smoother would only spread: in a window of 2h + 1 samples, any run of
// at most h outliers leaves the median among the good samples. It is not a linear filter: it
// keeps steps and monotone stretches as they are, and flattens peaks narrower than h + 1
// samples.
//
// Exactly scipy.ndimage.median_filter(x, size=window, mode="nearest") per channel: past either
// end the window repeats the end sample (as many times as it reaches beyond). With missing
// samples (NaN), the output is the median of the window's valid samples (numpy.nanmedian: an
// even count averages the two middle ones), and NaN where the window has none: a gap shorter
// than the window is filled, a longer one is not.
#ifndef SMOOTHD_CORE_FILTERS_RUNNING_MEDIAN_H_
#define SMOOTHD_CORE_FILTERS_RUNNING_MEDIAN_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

struct RunningMedianParams {
  // Samples, odd: 2h + 1 centered on the output sample. 5 (h = 2) removes runs of up to two
  // wild samples, a marker's typical glitch at 100-200 frames per second, and is Tukey's
  // median of 5; 3 keeps more detail and removes single samples only.
  int window = 5;

  // Each sample costs O(window) (the window is kept sorted). 1001 is over 8 s at 120 frames per
  // second, far beyond spike removal: a median that wide replaces the motion itself.
  static constexpr int kMaxWindow = 1001;
};

// The parameters' table (core/params/param_table.h): "running_median".
const ParamTable<RunningMedianParams>& RunningMedianParamTable();

// The table's range (1 <= window <= kMaxWindow) and an odd window.
absl::Status ValidateRunningMedianParams(const RunningMedianParams& params);

// Every channel, as above. O(frames x channels x window); all channels of a frame together.
absl::StatusOr<FrameMatrix> FilterRunningMedian(const ClipView& clip,
                                                const RunningMedianParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_RUNNING_MEDIAN_H_
