// Savitzky-Golay smoothing and differentiation (Savitzky & Golay, Anal. Chem. 36:1627, 1964;
// the paper's reference [13]): each output sample is the value, or a derivative, at the window's
// center of the least-squares polynomial fitted to the window around it. As
// scipy.signal.savgol_filter(mode='interp').
#ifndef SMOOTHD_CORE_FILTERS_SAVITZKY_GOLAY_H_
#define SMOOTHD_CORE_FILTERS_SAVITZKY_GOLAY_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"

namespace smoothd {

struct SavitzkyGolayParams {
  // Samples, odd: 2h + 1 centered on the output sample, and no more than the clip's frames. The
  // paper gives no values. 11 with a cubic: at 120 frames per second a 92 ms window whose -3 dB
  // point is 11.8 Hz (scipy.signal.freqz of savgol_coeffs(11, 3)), a lighter smoothing than the
  // 6 Hz Butterworth that keeps the height of fast peaks (a kick), which the cubic fits.
  int window = 11;
  // Degree of the fitted polynomial, < window; 0 is the centered moving average.
  int polyorder = 3;

  // The fit is solved in Legendre polynomials of the window's abscissae scaled to [-1, 1]
  // (Householder QR), whose condition number is at most 41 up to degree 10 for every window (the
  // worst is window 11, the interpolant): the coefficients are within ~1e-14 of exact rational
  // arithmetic (measured: 4e-15 up to window 1001, 1.5e-13 at 20001). scipy 1.10.1 fits
  // monomials on the raw integers -h..h and loses digits fast: 1e-8 at window 51, polyorder 6,
  // all of them at 201 and 10 (scipy/scipy#20825). Degrees above 10 have no smoothing use.
  static constexpr int kMaxPolyorder = 10;
};

// The parameters' table (core/params/param_table.h): "savitzky_golay".
const ParamTable<SavitzkyGolayParams>& SavitzkyGolayParamTable();

// Checks the table's ranges (window >= 1, 0 <= polyorder <= kMaxPolyorder), window odd,
// polyorder < window and window <= frames (pass the largest int64_t to check the rest before the
// clip is known).
absl::Status ValidateSavitzkyGolayParams(const SavitzkyGolayParams& params, int64_t frames);

// The weights w of the window's samples x[0..window-1] (window order, scipy's use='dot') such
// that sum_j w[j] x[j] is the derivative-th derivative, per second^derivative, at sample
// `position` of the least-squares polynomial: scipy.signal.savgol_coeffs(window, polyorder,
// deriv=derivative, delta=1/frame_rate, pos=position, use='dot'). position = window / 2 gives
// the filter's convolution coefficients; the others are what mode='interp' uses at the ends.
absl::StatusOr<std::vector<double>> SavitzkyGolayCoefficients(const SavitzkyGolayParams& params,
                                                              int derivative, double frame_rate,
                                                              int position);

// Every channel: scipy.signal.savgol_filter(x, window, polyorder, deriv=derivative,
// delta=1/frame_rate, mode='interp'): the centered weights wherever the window fits, and within
// window / 2 frames of each end the polynomial fitted to the first (last) window samples,
// evaluated there. derivative in 0..polyorder, in units per second^derivative. NaN samples are
// filled by FillGapsLinear (core/signal/gaps.h) first: the output has no NaN. O(frames x channels x
// window); all channels of a frame are computed together.
absl::StatusOr<FrameMatrix> FilterSavitzkyGolay(const ClipView& clip,
                                                const SavitzkyGolayParams& params,
                                                int derivative = 0);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_FILTERS_SAVITZKY_GOLAY_H_
