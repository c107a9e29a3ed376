// The number of control points of the least-squares B-spline (paper Section 2.2), chosen per
// channel instead of by hand: the paper leaves m to "a few numerical experiments" (Section 3.2).
//
// Two criteria:
//  - kGcv: generalized cross-validation for a regression spline with m parameters (Craven &
//    Wahba 1979), GCV(m) = n RSS(m) / (n - m)^2 over the n valid samples. Li (1987) shows the
//    GCV choice asymptotically optimal: the ratio of its mean squared error against the
//    truth to the best m's tends to 1. RSS is the sum of squares of y_j - C(t_j), the fit
//    evaluated at the samples (not y^T y - 2 P^T B^T y + P^T G P, which cancels
//    catastrophically when the fit is close).
//  - kSm1Band: the paper's rule of thumb (Section 2.4): %SM1 (Eq. 10) of 10-15 % is usually
//    acceptable. %SM1 falls (roughly monotonically) as m grows.
//
// The searches (the same for every channel; a channel's fits are its own):
//  - kGcv: GCV(m) is not unimodal (uniform knots move as m changes: on CMU 11_01 root RZ it
//    jumps by up to 40 % between neighbouring m and has dozens of local minima). A geometric grid,
//    ratio sqrt(2) from the lowest to the highest m (both included), then two refinements:
//    the lattice of ratio 2^(1/8), then of 2^(1/32) (2.2 %), each anchored at the lowest m
//    and evaluated within one step of the previous lattice around the best m so far; where
//    a lattice is denser than the integers, every integer of the window is evaluated
//    instead and the search ends. The lowest GCV evaluated wins (ties: the smaller m).
//    Finer than 2.2 % is below GCV's jitter. Because the candidates lie on lattices shared by
//    all channels, channels whose best m are near each other share the refinement's fits too.
//    About 2 log2(highest / lowest) + 2 x 7 candidates a channel; n = 600: 28 (a dense scan
//    is 297). Residuals below rounding (RSS under n (1e-12 max|y|)^2) count as an exact fit,
//    so a signal the spline reproduces exactly (a polynomial up to the degree) gets the
//    smallest m.
//  - kSm1Band: bisection in log m on [lowest, highest] for the band: a probe (the geometric
//    middle of the bracket) with %SM1 above the band moves the lower end up, one below it the
//    upper end down, and the first probe inside the band is accepted: any m in the band will
//    do, and the band's middle is what the bisection closes in on. When the bracket closes
//    on two neighbouring m without reaching the band (the smallest m still smooths too
//    little, the largest too much, %SM1 jumps over the band between m and m + 1, or it is
//    not monotonic in m: a jagged channel can fall below the band and come back), both are
//    evaluated, then a 2^(1/4) lattice over the whole range until some m is inside; failing
//    that, the evaluated m whose %SM1 is closest to the band is used, with
//    AutoChoice::in_band false. About log2(highest) probes when %SM1 is monotonic (11_01
//    root RZ: 5), 4 log2(highest / lowest) more at worst.
//
// Speed: every candidate m is one FitBSpline over the channels that ask for it, so channels
// share the fit (its basis rows, the normal matrix of each gap pattern and its factorization)
// whenever they probe the same m: the whole grid stage is shared by all channels. Each fit
// costs O(n (p^2 + p c)) and the number of candidates grows with log(highest m): a clip's
// search is O(n log n) per channel: on 100 channels x 10^5 frames, about 43 candidates a
// channel in under 200 fits for GCV, 7 in under 70 for the band.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_AUTO_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_AUTO_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"
#include "core/signal/gaps.h"
#include "core/spline/bspline_curve.h"
#include "core/spline/bspline_fit.h"

namespace smoothd {

enum class ControlPointCriterion { kGcv, kSm1Band };

struct AutoControlPointsParams {
  ControlPointCriterion criterion = ControlPointCriterion::kGcv;
  // The paper's band (Section 2.4: "around 10 to 15 percent gave acceptable outputs"), for
  // kSm1Band.
  double min_pct_sm1 = 10.0, max_pct_sm1 = 15.0;
  // The lowest m searched; 0: degree + 1, the fewest a spline of that degree has.
  int64_t min_control_points = 0;
  // The highest m searched, capped at each channel's valid samples; 0: half the channel's
  // valid samples (at least the lowest m). Past n / 2 a span holds fewer than two samples and
  // the fit is close to interpolation: it removes little noise (on the paper's clip %SM1 is
  // below 10 % there), and GCV's (n - m)^2 denominator rewards the near-interpolation of a
  // jagged signal (11_01 root RZ has a local GCV minimum at m = 561 of 597 frames). The
  // paper's band on its own clip needs m of about 230-300, just under n / 2 = 298. The cost
  // of the search does not depend on this bound beyond log(m).
  int64_t max_control_points = 0;
};

// The parameters' table (core/params/param_table.h): "auto_control_points".
const ParamTable<AutoControlPointsParams>& AutoControlPointsParamTable();

// Checks the table's ranges (the criterion, 0 <= min_pct_sm1 < 100, 0 < max_pct_sm1 <= 100, the
// control-point bounds >= 0), min_pct_sm1 < max_pct_sm1 and max >= min when both are set. The
// degree and the clip are checked by FitBSplineAuto.
absl::Status ValidateAutoControlPointsParams(const AutoControlPointsParams& params);

// One channel's fitted spline, on its own knots (clamped uniform over the clip, as
// FitBSpline's): what the per-channel fits (automatic m, robust) return.
struct ChannelSpline {
  BSplineCurve curve;  // One column.
  int64_t control_points = 0;
  bool regularized = false;   // The gap penalty was needed (see bspline_fit.h).
  std::vector<Gap> gaps;      // The gaps that the curve fills.
  double residual_rms = 0.0;  // sqrt(mean((C(t_j) - y_j)^2)) over the valid samples, evaluated.
};

struct AutoChoice {  // Per channel.
  // GCV(m) = n RSS / (n - m)^2 at the chosen m, whichever the criterion (+Inf when m = n).
  // A regularized fit (a long gap) counts m parameters, slightly more than its effective
  // degrees of freedom.
  double score = 0.0;
  // %SM1 (Eq. 10) of the chosen fit. SM1 of the output is summed over the same pairs of
  // frames as SM1 of the input (both samples valid), so that a gap's fill does not count; with
  // no gap this is exactly ComputeMetrics' pct_sm1 of the curve evaluated at every frame.
  double pct_sm1 = 0.0;
  // kSm1Band: the band was reached; false: the closest m was used. Always false for kGcv.
  bool in_band = false;
  int64_t candidates = 0;  // The m evaluated for this channel (each in a fit, some shared).
};

struct BSplineAutoFit {
  std::vector<ChannelSpline> channels;
  std::vector<AutoChoice> choices;
  int64_t fits = 0;  // FitBSpline calls made for the whole clip.
};

// Fits every channel with its own number of control points. `base` gives the degree and the
// gap penalty (its control_points is ignored). Fails when the lowest m exceeds a channel's
// valid samples.
absl::StatusOr<BSplineAutoFit> FitBSplineAuto(const ClipView& clip, const BSplineParams& base,
                                              const AutoControlPointsParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_AUTO_H_
