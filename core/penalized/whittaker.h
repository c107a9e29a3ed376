// The Whittaker smoother (Eilers 2003, "A perfect smoother", Anal. Chem. 75: 3631-3636; cited
// by the paper as [15]): per channel, z minimizes
//   sum_i w_i (y_i - z_i)^2 + lambda |D_d z|^2
// w_i = 0 at a missing (NaN) sample and 1 elsewhere, D_d the d-th order difference matrix over
// frame indices. The minimizer solves the band system
//   (W + lambda D_d^T D_d) z = W y
// of half-bandwidth d, here as the least-squares problem [W^1/2; lambda^1/2 D_d] z ~ [W^1/2 y; 0]
// by Givens QR (BandQr), in O(n d^2): the band system's condition number, squared, would lose
// whole digits at large lambda or across long gaps (band_qr.h). Gaps are filled by the smoother
// itself: inside a gap z is the minimizer of the penalty alone, a polynomial of degree 2d - 1
// joining the data on either side (a straight line through a gap in a straight line for d = 2);
// before the first sample and after the last, the polynomial of degree d - 1 that continues the
// fit (the line of its last two values for d = 2).
//
// The hat matrix is H = (W + lambda D^T D)^-1 W, so h_ii = w_i (A^-1)_ii: the diagonal of the
// band of A^-1 (BandLdlt::InverseBand from R, A = R^T R; O(n d^2)) gives tr H for GCV and h_ii for
// the exact leave-one-out criterion (Eilers 2003 chooses lambda by that cross-validation; see
// lambda_search.h).
//
// Lambda's unit: per sample. D_d acts on frame-index differences, so a given lambda smooths
// over the same number of frames at any frame rate. Without gaps the smoother is (away from the
// ends) the zero-phase filter of gain 1 / (1 + lambda (2 sin(pi f / fs))^(2d)), gain 1/2 at
//   f_c = (fs / pi) asin(lambda^(-1 / (2d)) / 2),
// e.g. at 120 Hz, d = 2: lambda = 1e2 -> 6.0 Hz, 1e4 -> 1.9 Hz, 1e6 -> 0.6 Hz.
#ifndef SMOOTHD_CORE_PENALIZED_WHITTAKER_H_
#define SMOOTHD_CORE_PENALIZED_WHITTAKER_H_

#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/linalg/difference_penalty.h"
#include "core/params/param_table.h"
#include "core/penalized/lambda_search.h"
#include "core/signal/clip.h"

namespace smoothd {

struct WhittakerParams {
  // d, 1..kMaxDifferenceOrder. 2 is Eilers' (2003) usual choice: the discrete counterpart of
  // the cubic smoothing spline's integrated squared second derivative, whose null space (what
  // no lambda changes) is the straight lines.
  int order = 2;
  // Fixed lambda (per sample, see above), in (0, kMaxLambda]. When absent, each channel's
  // lambda is chosen by `criterion` over [kMinLambda, kMaxLambda] (lambda_search.h).
  std::optional<double> lambda;
  LambdaCriterion criterion = LambdaCriterion::kGcv;
};

// The parameters' table (core/params/param_table.h): "whittaker".
const ParamTable<WhittakerParams>& WhittakerParamTable();

// Checks the table's ranges: the order (1..kMaxDifferenceOrder), the lambda (finite, in (0,
// kMaxLambda]) and the criterion; messages name the field ("whittaker.lambda = -1: ...").
absl::Status ValidateWhittakerParams(const WhittakerParams& params);

// A penalized smoother's output and, per channel, what it chose.
struct WhittakerFit {
  FrameMatrix output;                 // frames x channels, no NaN: gaps are filled.
  std::vector<double> lambda;         // Per channel: chosen, or the given one.
  std::vector<double> effective_dof;  // Per channel: tr H, between d and the valid samples.
  // Per channel: the criterion (params.criterion, GCV or LOO) at that lambda, in the channel's
  // units squared; reported for a given lambda too.
  std::vector<double> score;
};

// Smooths every channel. Channels with the same missing samples share one factorization per
// lambda: all of it for a fixed lambda (one multi-right-hand-side solve), the coarse grid of
// the search otherwise. Each channel needs at least d + 1 valid samples (with d or fewer the
// smoother interpolates them at any lambda and no criterion is defined).
absl::StatusOr<WhittakerFit> FitWhittaker(const ClipView& clip, const WhittakerParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_PENALIZED_WHITTAKER_H_
