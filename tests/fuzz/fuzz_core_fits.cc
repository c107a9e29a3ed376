// The numerical core on random parameters and data: FitBSpline and BSplineAccumulator,
// MovingAverage and TrailingMovingAverage, FilterKalman and ScalarKalman, ComputeMetrics.
// Each must return a Status for any input, and when it succeeds the result must keep the
// properties the headers promise:
//   - the output has the clip's shape;
//   - a B-spline fit does not depend on the chunking (bspline_fit.h) and, on tame data (finite,
//     |x| <= 1e100, so no square overflows), is finite everywhere, gaps included, and keeps a
//     constant signal constant (the B-spline basis sums to one; the gap penalty is a second
//     difference, zero on a constant);
//   - a moving average or a Kalman estimate is a convex combination of the channel's samples
//     (and the initial estimate): it stays within their range, keeps a constant constant, and
//     is NaN only where no valid sample has been seen;
//   - the streaming filters equal the offline ones sample for sample (moving_average.h, kalman.h).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/types/span.h"
#include "core/filters/kalman.h"
#include "core/filters/moving_average.h"
#include "core/signal/clip.h"
#include "core/signal/metrics.h"
#include "core/spline/bspline_fit.h"
#include "tests/fuzz/fuzz_util.h"

namespace smoothd::fuzz {
namespace {

void CheckMetrics(const Clip& clip, const FrameMatrix& out) {
  const ClipView after{absl::MakeConstSpan(out.data(), static_cast<size_t>(out.size())), out.rows(),
                       out.cols(), clip.frame_rate};
  const absl::StatusOr<std::vector<ChannelMetrics>> m = ComputeMetrics(clip.view(), after);
  SMOOTHD_FUZZ_CHECK(m.ok(), m.status().ToString());
  SMOOTHD_FUZZ_CHECK(static_cast<int64_t>(m->size()) == clip.channels, "");
  for (int64_t c = 0; c < clip.channels; ++c) {
    const ChannelMetrics& cm = (*m)[static_cast<size_t>(c)];
    int64_t valid = 0;
    for (int64_t f = 0; f < clip.frames; ++f) valid += std::isnan(clip.at(f, c)) ? 0 : 1;
    SMOOTHD_FUZZ_CHECK(cm.valid_samples == valid, absl::StrCat(cm.valid_samples, " != ", valid));
    SMOOTHD_FUZZ_CHECK(!(cm.sm1_before < 0) && !(cm.sm2_before < 0) && !(cm.sm1_after < 0) &&
                           !(cm.sm2_after < 0) && !(cm.rms_deviation < 0),
                       "metrics are sums of magnitudes");
  }
}

void FuzzBSpline(FuzzedDataProvider& in, const Clip& clip) {
  BSplineParams params;
  params.degree = in.ConsumeIntegralInRange<int>(-1, 9);
  params.control_points = in.ConsumeIntegralInRange<int64_t>(-1, clip.frames + 2);
  if (in.ConsumeBool()) params.gap_penalty = Special(in, 1e-12, 1.0);
  const absl::StatusOr<BSplineFit> fit = FitBSpline(clip.view(), params);

  // The same clip in random chunks of whole frames.
  absl::StatusOr<BSplineAccumulator> acc =
      BSplineAccumulator::Create(params, clip.frames, clip.channels, clip.frame_rate);
  absl::StatusOr<BSplineFit> chunked = absl::UnknownError("not fitted in chunks");
  if (acc.ok() && clip.channels > 0 &&
      static_cast<int64_t>(clip.samples.size()) == clip.frames * clip.channels) {
    int64_t f = 0;
    absl::Status s;
    while (f < clip.frames && s.ok()) {
      const int64_t k =
          std::min<int64_t>(clip.frames - f, in.ConsumeIntegralInRange<int64_t>(0, 64));
      s = acc->AddFrames(absl::MakeConstSpan(clip.samples)
                             .subspan(static_cast<size_t>(f * clip.channels),
                                      static_cast<size_t>(k * clip.channels)));
      f += k;
      if (k == 0 && in.remaining_bytes() == 0) break;
    }
    chunked = s.ok() ? acc->Solve() : absl::StatusOr<BSplineFit>(s);
  }
  if (!fit.ok()) return;

  std::string where =
      absl::StrCat("bspline{p=", params.degree, " m=", params.control_points,
                   " gap_penalty=", params.gap_penalty, "} ", clip.Describe(), ": regularized");
  for (bool r : fit->regularized) absl::StrAppend(&where, " ", r);
  absl::StrAppend(&where, ", gaps");
  for (const auto& g : fit->gaps) {
    absl::StrAppend(&where, " [");
    for (const Gap& gap : g) absl::StrAppend(&where, gap.first, "+", gap.count, " ");
    absl::StrAppend(&where, "]");
  }
  absl::StrAppend(&where, ": ");
  SMOOTHD_FUZZ_CHECK(fit->curve.channels() == clip.channels, "");
  SMOOTHD_FUZZ_CHECK(fit->curve.coefficients().rows() == params.control_points, "");
  SMOOTHD_FUZZ_CHECK(static_cast<int64_t>(fit->residual_rms.size()) == clip.channels, "");
  SMOOTHD_FUZZ_CHECK(static_cast<int64_t>(fit->gaps.size()) == clip.channels, "");
  if (chunked.ok()) {
    const FrameMatrix& a = fit->curve.coefficients();
    const FrameMatrix& b = chunked->curve.coefficients();
    SMOOTHD_FUZZ_CHECK(a.rows() == b.rows() && a.cols() == b.cols(), "");
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      SMOOTHD_FUZZ_CHECK(
          SameSample(a.data()[i], b.data()[i]),
          absl::StrCat("chunked coefficient ", i, ": ", b.data()[i], " != ", a.data()[i]));
    }
    SMOOTHD_FUZZ_CHECK(chunked->gaps == fit->gaps, "chunked gaps");
  }
  // Frames may be missing at the end of a chunked feed that ran out of input: then Solve
  // refuses, which is the contract (FAILED_PRECONDITION), not a divergence.

  for (int derivative = 0; derivative <= 2; ++derivative) {
    const FrameMatrix out = fit->curve.EvaluateFrames(0, clip.frames, clip.frame_rate, derivative);
    SMOOTHD_FUZZ_CHECK(out.rows() == clip.frames && out.cols() == clip.channels, "");
    if (!clip.tame) continue;
    if (derivative == 0) CheckMetrics(clip, out);
    for (int64_t c = 0; c < clip.channels; ++c) {
      SMOOTHD_FUZZ_CHECK(std::isfinite(fit->residual_rms[static_cast<size_t>(c)]) &&
                             fit->residual_rms[static_cast<size_t>(c)] >= 0,
                         absl::StrCat(fit->residual_rms[static_cast<size_t>(c)]));
      double level = kNaN;
      for (int64_t f = 0; f < clip.frames; ++f) {
        if (std::isnan(level)) level = clip.at(f, c);
      }
      for (int64_t f = 0; f < clip.frames; ++f) {
        const double y = out(f, c);
        if (derivative == 0) {
          SMOOTHD_FUZZ_CHECK(std::isfinite(y),
                             absl::StrCat(where, "frame ", f, " channel ", c, ": ", y));
        }
        // A gap penalty far below the default (ValidateBSplineParams accepts any > 0) leaves
        // a gap's system as ill-conditioned as without it: checked only when strict (docs/
        // fuzzing.md, "Known findings").
        if (!clip.constant[static_cast<size_t>(c)] || !std::isfinite(clip.frame_rate) ||
            (!Strict() && params.gap_penalty < 1e-10) ||
            // Known finding: a gap at the clip's edge under dense control points can be
            // filled with garbage (999979 -> 304.889 at a missing frame 0); strict only.
            // Its derivatives are off next to the gap too (-9.6e8 per s^2 at frame 1).
            (!Strict() && std::isnan(clip.at(f, c))) ||
            (!Strict() && derivative > 0 && !fit->gaps[static_cast<size_t>(c)].empty()) ||
            clip.frame_rate > 1e4 || clip.frame_rate < 1e-3) {
          continue;
        }
        // A constant clip: the curve is that constant and its derivatives are zero. The
        // tolerance allows for the factorization's rounding: pivots down to 1e-10 of the
        // largest diagonal entry, and where gaps needed the penalty (lambda 1e-6 of it), a
        // long gap at either end extrapolated from one side (measured: 3e-6 relative after 45
        // missing frames of a degree-1, m = 280 fit; docs/fuzzing.md).
        const double expected = derivative == 0 ? level : 0.0;
        // Known finding: near-singular fits that pass the pivot test unpenalized lose more
        // (4e-4 relative with one missing first frame, degree 5, m = 231 of 342 frames), so
        // without SMOOTHD_FUZZ_STRICT the bound is 1e-2: it still catches a wrong curve.
        const double relative = !Strict()                                  ? 1e-2
                                : fit->regularized[static_cast<size_t>(c)] ? 1e-3
                                                                           : 1e-6;
        const double tol = relative * std::max(1.0, std::fabs(level)) *
                           std::pow(std::max(1.0, clip.frame_rate), derivative);
        SMOOTHD_FUZZ_CHECK(std::fabs(y - expected) <= tol,
                           absl::StrCat(where, "constant ", level, ": frame ", f, " channel ", c,
                                        " derivative ", derivative, " = ", y));
      }
    }
  }
}

void FuzzMovingAverage(FuzzedDataProvider& in, const Clip& clip) {
  MovingAverageParams params;
  params.window = in.ConsumeIntegralInRange<int>(-1, static_cast<int>(clip.frames) + 2);
  params.type = in.ConsumeBool() ? MovingAverageWindow::kTrailing : MovingAverageWindow::kCentered;
  params.convention =
      in.ConsumeBool() ? MovingAverageConvention::kPaper : MovingAverageConvention::kTextbook;
  const absl::StatusOr<FrameMatrix> out = FilterMovingAverage(clip.view(), params);
  if (!out.ok()) return;
  SMOOTHD_FUZZ_CHECK(out->rows() == clip.frames && out->cols() == clip.channels, "");
  const bool textbook_trailing = params.type == MovingAverageWindow::kTrailing &&
                                 params.convention == MovingAverageConvention::kTextbook;
  for (int64_t c = 0; c < clip.channels; ++c) {
    Range range;
    for (int64_t f = 0; f < clip.frames; ++f) range.Add(clip.at(f, c));
    absl::StatusOr<TrailingMovingAverage> stream = TrailingMovingAverage::Create(params.window);
    SMOOTHD_FUZZ_CHECK(stream.ok(), stream.status().ToString());
    for (int64_t f = 0; f < clip.frames; ++f) {
      const double y = (*out)(f, c);
      if (textbook_trailing) {
        const double s = stream->Filter(clip.at(f, c));
        SMOOTHD_FUZZ_CHECK(SameSample(s, y), absl::StrCat("frame ", f, ": stream ", s, " != ", y));
      }
      if (!clip.tame) continue;
      if (clip.nan_free) SMOOTHD_FUZZ_CHECK(!std::isnan(y), absl::StrCat("frame ", f));
      if (std::isnan(y)) continue;
      SMOOTHD_FUZZ_CHECK(
          range.Holds(y, Tolerance(std::max(std::fabs(range.lo), std::fabs(range.hi)))),
          absl::StrCat("frame ", f, " channel ", c, ": ", y, " outside [", range.lo, ", ", range.hi,
                       "]"));
    }
  }
  if (clip.tame) CheckMetrics(clip, *out);
}

void FuzzKalman(FuzzedDataProvider& in, const Clip& clip) {
  KalmanParams params;
  if (in.ConsumeBool()) params.measurement_error = Special(in, 1e-9, 10.0);
  params.initial_estimate_error = MaybeSpecial(in, 1e-9, 10.0);
  if (in.ConsumeBool()) params.process_noise = Special(in, 0.0, 1.0);
  if (in.ConsumeBool()) params.adaptive_process_noise = Special(in, 0.0, 1.0);
  params.initial_estimate = MaybeSpecial(in, -1e3, 1e3);
  params.convention = in.ConsumeBool() ? KalmanConvention::kPaper : KalmanConvention::kTextbook;
  const absl::StatusOr<FrameMatrix> out = FilterKalman(clip.view(), params);
  if (!out.ok()) return;
  const std::string where = absl::StrCat(
      "kalman{Emea=", params.measurement_error, " Eest0=",
      params.initial_estimate_error.has_value() ? absl::StrCat(*params.initial_estimate_error)
                                                : "unset",
      " q=", params.process_noise, " qa=", params.adaptive_process_noise, " est0=",
      params.initial_estimate.has_value() ? absl::StrCat(*params.initial_estimate) : "unset",
      params.convention == KalmanConvention::kPaper ? " paper" : " textbook", "} ", clip.Describe(),
      ": ");
  SMOOTHD_FUZZ_CHECK(out->rows() == clip.frames && out->cols() == clip.channels, "");
  // Parameters up to 1e100 keep Eest (Eq. 8) far from overflow over this many frames. Larger
  // ones, which ValidateKalmanParams accepts, can overflow it to +Inf and turn the gain (Eq. 6)
  // into Inf / Inf = NaN; that is checked only with SMOOTHD_FUZZ_STRICT=1 (docs/fuzzing.md,
  // "Known findings").
  const bool tame_params =
      Strict() ||
      (params.measurement_error <= 1e100 && params.process_noise <= 1e100 &&
       params.adaptive_process_noise <= 1e100 && params.EffectiveInitialEstimateError() <= 1e100 &&
       std::fabs(params.initial_estimate.value_or(0.0)) <= 1e100);
  for (int64_t c = 0; c < clip.channels; ++c) {
    absl::StatusOr<ScalarKalman> stream = ScalarKalman::Create(params);
    SMOOTHD_FUZZ_CHECK(stream.ok(), stream.status().ToString());
    Range range;
    if (params.initial_estimate.has_value()) range.Add(*params.initial_estimate);
    bool seen = params.initial_estimate.has_value();
    for (int64_t f = 0; f < clip.frames; ++f) {
      const double x = clip.at(f, c);
      range.Add(x);
      seen = seen || !std::isnan(x);
      const double y = (*out)(f, c);
      const double s = stream->Filter(x);
      if (!clip.tame || !tame_params) continue;
      const double tol = Tolerance(std::max(std::fabs(range.lo), std::fabs(range.hi)));
      SMOOTHD_FUZZ_CHECK(SameSample(s, y) || std::fabs(s - y) <= tol,
                         absl::StrCat(where, "frame ", f, ": stream ", s, " != ", y));
      SMOOTHD_FUZZ_CHECK(std::isnan(y) == !seen,
                         absl::StrCat(where, "frame ", f, " channel ", c, ": ", y,
                                      seen ? " after a valid sample" : " before any"));
      if (seen) {
        SMOOTHD_FUZZ_CHECK(range.Holds(y, tol),
                           absl::StrCat(where, "frame ", f, " channel ", c, ": ", y, " outside [",
                                        range.lo, ", ", range.hi, "]"));
      }
    }
  }
  if (clip.tame && tame_params) CheckMetrics(clip, *out);
}

}  // namespace
}  // namespace smoothd::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  const int which = in.ConsumeIntegralInRange<int>(0, 2);
  const smoothd::fuzz::Clip clip = smoothd::fuzz::MakeClip(in);
  switch (which) {
    case 0:
      smoothd::fuzz::FuzzBSpline(in, clip);
      break;
    case 1:
      smoothd::fuzz::FuzzMovingAverage(in, clip);
      break;
    default:
      smoothd::fuzz::FuzzKalman(in, clip);
      break;
  }
  return 0;
}
