// Least-squares B-spline smoothing (paper Section 2.2, Eqs. 1-5).
//
// The control points P minimize R = sum_j w_j |y_j - C(t_j)|^2 (Eq. 4), w_j = 0 for a missing
// (NaN) sample and 1 otherwise: the normal equations (B^T W B) P = B^T W y (Eq. 5) form a
// symmetric positive-definite band matrix of half-bandwidth p. They are assembled frame by frame
// in O(n p^2) (plus O(n p c) for the right-hand sides of c channels) and factored in O(m p^2);
// no dense m x m or n x m matrix exists. Channels with the same missing-sample pattern share one
// factorization.
//
// Gaps. The fit is `regularized` where plain least squares cannot be trusted to fill them: a gap
// covers a whole knot span (the curve there is fixed by no sample, only by continuity with its
// neighbours, and extrapolates the noise of the few samples at the tails of the edge basis
// functions: alone or with a 1e-6 penalty on the coefficients, 14 to 180 units of error in a
// 60-frame gap of a signal with 0.2 of noise, m = 40-250 of 600 frames), or the normal matrix
// is singular or numerically so (a pivot below kSingularPivot of the largest diagonal entry, or
// a basis function with a data weight below kWeakSupport of the largest). Gaps that leave every
// knot span a sample keep the plain fit (scipy's make_lsq_spline with zero weights). A
// regularized fit adds
//   W sum_g (C(t_{g-1}) - 2 C(t_g) + C(t_{g+1}))^2 + lambda |D2 P|^2.
// The first term, W = gap_curvature_weight, is Whittaker and Henderson's penalty on the sampled
// curve, over the second differences g that involve a missing frame and nowhere else. It
// discretizes the integral of C''^2 over the gaps, so a fill is the smoothest curve that
// continues the data on either side (a cubic bridge inside the clip, a straight line past an
// end), and the edge coefficients follow that curve instead of the noise of their few samples.
// It is on the curve rather than on the coefficients so that it means the same at every m: a
// penalty kappa x (largest diagonal entry) on the coefficients' second differences acts on the
// curve like W = kappa (h / frame period)^4 / 2, h the knot spacing: kappa = 1e-2 is W = 340 at
// m = 40 and W = 0.17 at m = 250 over 600 frames, and the kappa that fills a 60-frame gap best
// rises from about 1e-2 to about 1 between the two (measured on the curve of
// tests/core/spline/bspline_gap_fill_test.cc). Complete stretches of data get none of it.
// The second term is a floor over the whole clip, lambda = gap_penalty x the largest diagonal
// entry, D2 the second divided differences of the coefficients at their Greville abscissae
// (scaled to (1, -2, 1) on uniform spans). Both terms vanish on straight lines, which gaps
// therefore leave exact, and both depend only on the missing frames: channels with the same gaps
// share one factorization, and the fit does not depend on the chunking. Cost: O(p^2) a missing
// frame, and the factorization's band widened from p to p + 2.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_FIT_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_FIT_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"
#include "core/signal/gaps.h"
#include "core/spline/bspline_basis.h"
#include "core/spline/bspline_curve.h"
#include "core/spline/bspline_design.h"

namespace smoothd {

struct BSplineParams {
  int degree = 3;              // p; the paper uses cubic splines (Tables 2 and 4-7: p = 3).
  int64_t control_points = 0;  // m, required: p + 1 <= m <= valid samples of every channel.
  // Relative weight of the floor penalty lambda |D2 P|^2 of a regularized fit (see the top):
  // small enough to leave data-rich spans alone (changes there are ~1e-6 relative).
  double gap_penalty = 1e-6;
  // W, the weight of a second difference of the curve that involves a missing frame, relative
  // to a sample's weight of 1 (Whittaker's lambda: a smoothing over about W^(1/4) = 3 frames
  // where a fill meets the data). Measured with 60-frame gaps in 14 channels of CMU 01_01 plus
  // 0.2 of noise, m = 40-250: median fill errors 2.4-3.8 for any W in 30-1000 (16-59 with a
  // 1e-6 coefficient penalty alone); a larger W fills long gaps in smooth motion better, a
  // smaller one moves the fit beside a gap less; 100 is between. 0 leaves the floor alone.
  double gap_curvature_weight = 100.0;

  static constexpr double kSingularPivot = kBSplineSingularPivot;
  // A basis function whose data weight sum_j B_j^2 is below this fraction of the largest is
  // barely supported (a gap at a clamped end leaves the first one a few percent of one sample):
  // its coefficient would come from rounding, so the gap penalties are used then too.
  static constexpr double kWeakSupport = 1e-4;
};

// The parameters' table (core/params/param_table.h): "bspline", the fit's own rows (the
// smoother's, bspline_smoother.h, adds how m is given and the robust fit).
const ParamTable<BSplineParams>& BSplineParamTable();

// Checks the table's ranges (the degree 1..7, the gap penalty 1e-12..1, the gap curvature weight
// 0..1e8) and control_points >= degree + 1.
absl::Status ValidateBSplineParams(const BSplineParams& params);

struct BSplineFit {
  BSplineCurve curve;
  // Per channel: whether the gap penalties were needed (a gap covers a knot span, or the plain
  // normal matrix of its gap pattern is singular or weakly supported; see the top), and the gaps
  // that the curve fills.
  std::vector<bool> regularized;
  std::vector<std::vector<Gap>> gaps;
  // Per channel: sqrt(mean((C(t_j) - y_j)^2)) over the valid samples, from the normal equations
  // (|y - B P|^2 = y^T y - 2 P^T B^T y + P^T G P), so without the samples.
  std::vector<double> residual_rms;
  int64_t factorizations = 0;  // Distinct missing-sample patterns solved.
};

// Builds the normal equations from frames fed in order, in chunks of any size, without keeping
// the samples: O(m p + m c) memory plus the gap list. The result does not depend on the chunking.
class BSplineAccumulator {
 public:
  // The clip's frame count must be known up front (it sets the knots over [0, (frames-1)/rate]).
  static absl::StatusOr<BSplineAccumulator> Create(const BSplineParams& params, int64_t frames,
                                                   int64_t channels, double frame_rate);

  // Adds the next chunk: whole frames, frame-major (chunk.size() a multiple of channels).
  // +-Inf is an error; NaN is a missing sample.
  absl::Status AddFrames(absl::Span<const double> chunk);

  int64_t frames_added() const { return next_frame_; }

  // Solves once every frame has been added.
  absl::StatusOr<BSplineFit> Solve() const;

 private:
  BSplineAccumulator(const BSplineParams& params, KnotVector knots, int64_t frames,
                     int64_t channels, double frame_rate);

  BSplineParams params_;
  KnotVector knots_;
  int64_t frames_;
  int64_t channels_;
  double frame_rate_;
  int64_t next_frame_ = 0;
  // Lower band of sum_j B_j B_j^T over the frames where every channel is valid:
  // gram_[i * (p + 1) + d] = G(i + d, i). A frame with a missing sample is only listed, and
  // added at Solve() to the patterns it is valid for: no pattern's matrix is made by
  // subtracting from a larger one, whose rounding the fill of a gap would inherit.
  std::vector<double> gram_;
  std::vector<int64_t> incomplete_frames_;  // Frames with a missing sample, ascending.
  FrameMatrix rhs_;  // m x c: sum_j B_j y_j over the valid samples of each channel.
  std::vector<std::vector<Gap>> gaps_;  // Per channel, in frame order.
  std::vector<double> sum_squares_;     // sum y^2 over the valid samples, per channel.
};

// The pieces of a regularized fit, for the fits built on the same normal equations with weights
// of their own (bspline_robust.h):
// Whether the gaps (a channel's, in frame order) cover every frame of some knot span: the plain
// fit's curve is fixed there by no sample, only by its continuity with the spans around it.
bool GapsLeaveAKnotSpanEmpty(const KnotVector& knots, int64_t frames, double frame_rate,
                             const std::vector<Gap>& gaps);

// Both gap penalties of the top (W at the second differences that involve a frame of `gaps`, the
// floor with lambda = params.gap_penalty x max_diagonal, the largest diagonal entry of the
// unpenalized matrix) as a lower band in BandLdlt's layout, to add to the normal matrix widened
// to the same half-bandwidth (p + 2 at most when m <= frames).
struct GapPenalty {
  int bandwidth = 0;
  double lambda = 0.0;
  std::vector<double> band;  // band[j * (bandwidth + 1) + d] = entry (j + d, j).
};
GapPenalty GapPenaltyBand(const KnotVector& knots, int64_t frames, double frame_rate,
                          const std::vector<Gap>& gaps, const BSplineParams& params,
                          double max_diagonal);

// Fits every channel of a whole clip.
absl::StatusOr<BSplineFit> FitBSpline(const ClipView& clip, const BSplineParams& params);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_FIT_H_
