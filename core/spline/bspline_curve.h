// A fitted B-spline curve for many channels: a value object that evaluates itself.
#ifndef SMOOTHD_CORE_SPLINE_BSPLINE_CURVE_H_
#define SMOOTHD_CORE_SPLINE_BSPLINE_CURVE_H_

#include <cstdint>

#include "core/signal/clip.h"
#include "core/spline/bspline_basis.h"

namespace smoothd {

// The derivatives a caller asks of a fitted curve as a parameter (the B-spline's and the
// P-spline's tables): 0 none, 1 velocity, 2 velocity and acceleration.
inline ParamSpec CurveDerivativesSpec() {
  return ParamSpec()
      .Range(Between(0, 2))
      .Doc("0 none, 1 velocity, 2 velocity and acceleration (per second).");
}

class BSplineCurve {
 public:
  // coefficients: control points x channels (row-major, one row a control point).
  BSplineCurve(KnotVector knots, FrameMatrix coefficients)
      : knots_(std::move(knots)), coefficients_(std::move(coefficients)) {}

  const KnotVector& knots() const { return knots_; }
  int degree() const { return knots_.degree(); }
  int64_t channels() const { return coefficients_.cols(); }
  const FrameMatrix& coefficients() const { return coefficients_; }

  // The curve (derivative = 0) or its derivative of that order (>= 0; zero above the degree),
  // per second when t is in seconds, of one channel at time t.
  double Evaluate(double t, int64_t channel, int derivative = 0) const;

  // The curve or a derivative at frames first_frame ... first_frame + count - 1 (t = f / rate),
  // every channel: count x channels. Evaluating in chunks gives the same values as at once.
  FrameMatrix EvaluateFrames(int64_t first_frame, int64_t count, double frame_rate,
                             int derivative = 0) const;

 private:
  KnotVector knots_;
  FrameMatrix coefficients_;
};

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SPLINE_BSPLINE_CURVE_H_
