// Rotation channels in degrees (BVH and ASF/AMC Euler angles): unwrapped before smoothing and
// wrapped back after, so that a turn through +-180 (or 0/360) is a continuous curve to the
// filter, not a 360-degree jump that it smears into a spike.
//
// Unwrap: numpy.unwrap(x, period=360) over the valid samples (NaN skipped, continuity kept
// across a gap): out[f] = x[f] + 360 k_f, k_f the running sum of the corrections of the steps
// d = x[f] - x[previous valid]: where |d| >= 180, the multiple of 360 that brings d into
// [-180, 180), except that a step of +180 + 360 j stays +180 (numpy's boundary rule for an
// integer period). The corrections are exact multiples of 360, so out[f] = x[f] exactly where
// k_f = 0 (numpy adds the floating-point ddmod - d, equal to within a few ulps).
//
// Rewrap, per frame: the value v = y - 360 round((y - x_ref) / 360) (round half away from
// zero), congruent to the smoothed y mod 360 and nearest to the raw input x_ref of that frame
// (a gap frame uses the nearest earlier valid raw input, or the first valid one before it).
// Then the channel's convention, from the range of its valid raw inputs:
//   - all within [-180, 180]: v outside [-180, 180] is moved by 360 into (-180, 180];
//   - else all within [0, 360] (so above 180 somewhere): v outside [0, 360] is moved by 360
//     into [0, 360);
//   - otherwise (an already unwrapped channel, or another convention): v is left.
// The closed ranges keep a raw +-180, 0 or 360 as it is, so that a channel the smoother left
// unchanged comes back bit for bit where no turn was added (k = 0), and within an ulp of
// x + 360 k elsewhere (x + 360 k is rounded before 360 k is taken off: {350, 0.1} comes back
// as {350, 0.10000000000002274}). NaN in y stays NaN; a channel with no valid raw input is
// left as it is.
#ifndef SMOOTHD_CORE_SIGNAL_ANGLES_H_
#define SMOOTHD_CORE_SIGNAL_ANGLES_H_

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"

namespace smoothd {

// numpy.unwrap(x, period=360) over the valid samples of one channel, in place: `frames`
// samples `stride` apart.
void UnwrapDegrees(double* samples, int64_t frames, int64_t stride);

// Back to the raw input's convention (see above), in place on `smoothed`; `raw_input` is the
// channel before UnwrapDegrees, with the same layout.
void RewrapDegrees(const double* raw_input, double* smoothed, int64_t frames, int64_t stride);

// The same for several channels of a frame-major clip at once: `columns` of frames `stride`
// values wide, each exactly as above. They go in frame order, every column's state kept
// beside the others: one column at a time would stride through the whole clip once per
// column, a cache miss a sample.
void UnwrapDegreesColumns(double* samples, int64_t frames, int64_t stride,
                          absl::Span<const int64_t> columns);
void RewrapDegreesColumns(const double* raw_input, double* smoothed, int64_t frames, int64_t stride,
                          absl::Span<const int64_t> columns);

// RewrapDegreesColumns a run of frames at a time, runs in frame order from frame 0 (a clip's
// output wrapped back as it is sent): each column's convention from the whole raw input, its
// reference carried from run to run. The runs together give RewrapDegreesColumns' bits.
class ColumnRewrap {
 public:
  // `raw_input` (frames x stride, as RewrapDegreesColumns') must outlive the object.
  ColumnRewrap(const double* raw_input, int64_t frames, int64_t stride,
               absl::Span<const int64_t> columns);
  // Frames [first, first + count), frame first + f at smoothed + f * stride; `first` is where
  // the last run ended.
  void Rewrap(int64_t first, int64_t count, double* smoothed);

 private:
  struct Column {
    double minimum = INFINITY, maximum = -INFINITY, reference = NAN;
  };
  const double* raw_;
  int64_t stride_;
  std::vector<int64_t> columns_;
  std::vector<Column> state_;
};

// The same, causally, one sample at a time: Unwrap is sample for sample UnwrapDegrees; Rewrap
// is RewrapDegrees with the convention decided by the raw inputs seen so far, so the two
// differ only before the first valid input (there is no raw reference yet: y is returned as
// it is) and while the inputs seen so far fit a narrower range than the whole channel (a
// [0, 360) channel whose first inputs are all within [0, 180] is treated as (-180, 180]
// until one exceeds 180).
class AngleUnwrapper {
 public:
  // x + 360 k; NaN passes through as NaN and leaves the state alone.
  double Unwrap(double x);
  // A smoothed value for the last sample given to Unwrap, in the input's convention.
  double Rewrap(double y) const;
  void Reset() { state_ = State{}; }

  // Everything the unwrapper remembers, so that a stream can go on elsewhere: an unwrapper
  // given Restore(state()) continues bit for bit.
  struct State {
    bool started = false;                 // A valid input has been seen.
    double previous = 0.0;                // The last valid raw input.
    double turns = 0.0;                   // k: the last valid output is previous + 360 turns.
    double minimum = 0.0, maximum = 0.0;  // The range of the valid raw inputs seen.
  };
  State state() const { return state_; }
  // Fails, changing nothing, unless a started state is finite, turns is an integer
  // (|turns| <= 2^52) and minimum <= previous <= maximum.
  absl::Status Restore(const State& state);

 private:
  State state_;
};

// For a fit that does not keep the samples (BSplineAccumulator fits chunks as they arrive):
// unwraps a channel frame by frame, keeping only the frames where its turn count k changes,
// and rewraps any smoothed frame later from that: y - 360 k_f, then the channel's convention
// (above). This is RewrapDegrees wherever the smoothed value is within 180 degrees of the
// unwrapped input, which a smoother's output is.
class TurnLog {
 public:
  // Frame `frame` of the channel, frames in order (as AngleUnwrapper::Unwrap).
  double Unwrap(int64_t frame, double x);
  // Once every frame is in: a smoothed value of frame `frame`, in the input's convention.
  double Rewrap(int64_t frame, double y) const;
  // The same for `count` consecutive frames from `first` (values[f * stride] is frame first + f),
  // in place: one search for the first frame's turns, instead of one a frame.
  void RewrapFrames(int64_t first, int64_t count, double* values, int64_t stride) const;
  // While the frames still arrive: how many of `count` consecutive smoothed frames from `first`
  // (values[f * stride], as for RewrapFrames) are settled, counted up to the first that is not.
  // A frame is settled when every convention the channel may still end in (its inputs so far
  // leave some open: a range within [0, 180] fits all three; the range only widens) wraps it to
  // the same value; RewrapFrames gives a settled frame that value now, as it will once every
  // frame is in.
  int64_t SettledFrames(int64_t first, int64_t count, const double* values, int64_t stride) const;

 private:
  AngleUnwrapper unwrapper_;
  std::vector<std::pair<int64_t, double>> changes_;  // (first frame, turns from there on).
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SIGNAL_ANGLES_H_
