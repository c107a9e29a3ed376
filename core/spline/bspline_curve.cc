#include "core/spline/bspline_curve.h"

#include <array>

namespace smoothd {

double BSplineCurve::Evaluate(double t, int64_t channel, int derivative) const {
  const int p = degree();
  if (derivative > p) return 0.0;  // A degree-p polynomial piece has no higher derivative.
  const int64_t span = knots_.Span(t);
  std::array<double, (kMaxBSplineDegree + 1) * (kMaxBSplineDegree + 1)> ders{};
  knots_.BasisDerivatives(span, t, derivative, ders.data());
  const double* row = ders.data() + derivative * (p + 1);
  double value = 0.0;
  for (int j = 0; j <= p; ++j) value += row[j] * coefficients_(span - p + j, channel);
  return value;
}

FrameMatrix BSplineCurve::EvaluateFrames(int64_t first_frame, int64_t count, double frame_rate,
                                         int derivative) const {
  const int p = degree();
  if (derivative > p) return FrameMatrix::Zero(count, channels());
  FrameMatrix out(count, channels());
  std::array<double, (kMaxBSplineDegree + 1) * (kMaxBSplineDegree + 1)> ders{};
  for (int64_t i = 0; i < count; ++i) {
    const double t = FrameTime(first_frame + i, frame_rate);
    const int64_t span = knots_.Span(t);
    const double* b = ders.data();
    if (derivative == 0) {
      knots_.Basis(span, t, ders.data());
    } else {
      knots_.BasisDerivatives(span, t, derivative, ders.data());
      b += derivative * (p + 1);
    }
    // One frame's row is a combination of p + 1 consecutive coefficient rows, all channels.
    const int64_t width = channels();
    double* row = out.data() + i * width;
    const double* coefficient = coefficients_.data() + (span - p) * width;
    for (int64_t c = 0; c < width; ++c) row[c] = b[0] * coefficient[c];
    for (int j = 1; j <= p; ++j) {
      const double bj = b[j];
      const double* next = coefficient + j * width;
      for (int64_t c = 0; c < width; ++c) row[c] += bj * next[c];
    }
  }
  return out;
}

}  // namespace smoothd
