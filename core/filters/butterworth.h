// Zero-phase Butterworth low-pass: scipy.signal.butter designs it, scipy.signal.filtfilt runs it
// forward and backward. The biomechanics standard for marker trajectories (Winter, below).
#ifndef SMOOTHD_CORE_FILTERS_BUTTERWORTH_H_
#define SMOOTHD_CORE_FILTERS_BUTTERWORTH_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

struct ButterworthParams {
  // Of the designed filter. The forward-backward pass squares its magnitude response and cancels
  // its phase, so the default 2 is Winter's "fourth-order zero-lag" filter.
  int order = 2;
  // The design's -3 dB frequency, as scipy's Wn * frame_rate / 2 (after the two passes the gain
  // there is 1/2; no multi-pass correction is applied, as in scipy). 6 Hz: Winter, Biomechanics
  // and Motor Control of Human Movement (4th ed., 2009), the cutoff for marker trajectories of
  // walking.
  double cutoff_hz = 6.0;

  // The transfer-function form (b, a) that filtfilt runs loses precision as its poles crowd
  // together near z = 1 (or z = -1): measured against the same filtfilt in 50-digit arithmetic
  // (tests/reference/gen_filter_reference.py), the double-precision output, scipy's or
  // smoothd's, is off by about 0.5 eps max|x| / c at most, with c = min(t, 1 / t)^order and
  // t = tan(pi cutoff_hz / frame_rate). A design with c < 10^-6 (more than kMaxDigitsLost of
  // double's ~16 digits lost) is refused, which keeps the output within ~1e-10 max|x| of the
  // exact filter and of scipy everywhere a design is accepted (ButterworthCutoffRange;
  // measured at its ends: smoothd 2e-11, scipy 4e-11).
  static constexpr int kMaxDigitsLost = 6;
  // Above 4 (an 8th-order zero-lag filter, twice Winter's) that floor takes the gait default
  // away from common frame rates: 6 Hz is accepted up to 596 frames per second at order 4, up to
  // 299 at order 5 (not 360 or 480), up to 107 at order 8 (not even 120).
  static constexpr int kMaxOrder = 4;
};

// The parameters' table (core/params/param_table.h): "butterworth".
const ParamTable<ButterworthParams>& ButterworthParamTable();

// Checks the table's ranges (1 <= order <= kMaxOrder, cutoff_hz > 0), a finite frame rate within
// clip.h's bounds, and cutoff_hz < frame_rate / 2 (scipy's 0 < Wn < 1). Does not check
// ButterworthCutoffRange: ButterworthLowPass does, so that a caller can check the rest before it
// knows the frame rate.
absl::Status ValidateButterworthParams(const ButterworthParams& params, double frame_rate);

// The cutoffs at which ButterworthLowPass accepts `order` at `frame_rate`:
// [lowest_hz, frame_rate / 2 - lowest_hz], where min(t, 1 / t)^order >= 10^-kMaxDigitsLost.
// E.g. at 120 frames per second: order 2 0.038 Hz, order 3 0.38 Hz, order 4 1.21 Hz.
struct CutoffRange {
  double lowest_hz = 0.0;
  double highest_hz = 0.0;
};
CutoffRange ButterworthCutoffRange(int order, double frame_rate);

// A digital filter's transfer function b(z) / a(z), coefficients of z^0, z^-1, ...; a[0] = 1.
struct TransferFunction {
  std::vector<double> b, a;
};

// scipy.signal.butter(order, cutoff_hz / (frame_rate / 2)) in (b, a) form, computed the way
// scipy computes it: the analog prototype's poles -exp(i pi m / (2 order)), m = 1 - order,
// 3 - order, ..., order - 1; the low-pass transform to the prewarped 4 tan(pi Wn / 2); the
// bilinear transform at fs = 2 (zeros at z = -1); zpk -> tf. Agrees with scipy to ~1e-15 of
// max|coefficient|. Fails as ValidateButterworthParams does, and outside ButterworthCutoffRange.
absl::StatusOr<TransferFunction> ButterworthLowPass(int order, double cutoff_hz, double frame_rate);

// scipy's filtfilt pad length: 3 * max(len(a), len(b)) = 3 (order + 1) samples at each end;
// frames - 1 on a clip of no more frames than that (scipy's filtfilt(..., padlen=frames - 1)).
int64_t ButterworthPadLength(int order, int64_t frames);

// Every channel: scipy.signal.filtfilt(b, a, x, padtype='odd', padlen=ButterworthPadLength)
// with (b, a) = ButterworthLowPass(params.order, params.cutoff_hz, clip.frame_rate): an odd
// extension (2 x[0] - x[padlen..1], 2 x[n-1] - x[n-2..n-1-padlen]), a forward pass from the
// step-response steady state scaled by the first padded sample, a backward pass from it scaled
// by the last forward output, the extension cut off. A 1-frame clip is returned unchanged. NaN
// samples (gaps) are filled by FillGapsLinear (core/signal/gaps.h) first: the output has no NaN.
// O(frames x channels x order); all channels of a frame are filtered together, in place.
absl::StatusOr<FrameMatrix> FilterButterworth(const ClipView& clip,
                                              const ButterworthParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_BUTTERWORTH_H_
