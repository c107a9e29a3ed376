// Runs of missing (NaN) samples, and the linear fill that filters without a model of their
// own (Butterworth, Savitzky-Golay) use before they run.
#ifndef SMOOTHD_CORE_SIGNAL_GAPS_H_
#define SMOOTHD_CORE_SIGNAL_GAPS_H_

#include <cstdint>
#include <map>
#include <vector>

#include "absl/types/span.h"
#include "core/signal/clip.h"

namespace smoothd {

// A run of missing samples of one channel: frames [first, first + count).
struct Gap {
  int64_t first = 0;
  int64_t count = 0;
  friend auto operator<=>(const Gap&, const Gap&) = default;
};

// The gaps of channel `channel` of `clip`, in frame order.
std::vector<Gap> FindGaps(const ClipView& clip, int64_t channel);

// The gaps of every channel.
std::vector<std::vector<Gap>> FindGaps(const ClipView& clip);

// The channels by missing-sample pattern, patterns in std::map order, each pattern's channels
// ascending: channels of one pattern share their weights (1 at a sample, 0 in a gap), hence the
// system of every weighted fit. From each channel's gaps (`gaps[c]`), or from the clip's.
using GapPatterns = std::map<std::vector<Gap>, std::vector<int64_t>>;
GapPatterns ChannelsByGapPattern(const std::vector<std::vector<Gap>>& gaps);
GapPatterns ChannelsByGapPattern(const ClipView& clip);

// Replaces the NaN samples of one channel (stride `stride` apart in `samples`, `frames` of
// them) by straight lines between the valid samples on either side; a gap at an end takes the
// nearest valid sample (constant extrapolation). Needs at least one valid sample.
void FillGapsLinear(double* samples, int64_t frames, int64_t stride);

// A copy of the clip with every channel's gaps filled linearly.
FrameMatrix FilledLinear(const ClipView& clip);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SIGNAL_GAPS_H_
