// One step of the scalar Kalman filter (Eqs. 6-8), shared by ScalarKalman (one channel) and
// FilterKalman (all channels of a frame at once), so both compute the same bits.
#ifndef SMOOTHD_CORE_FILTERS_KALMAN_STEP_H_
#define SMOOTHD_CORE_FILTERS_KALMAN_STEP_H_

#include <cmath>

namespace smoothd::internal {

// Textbook convention: returns the new estimate; updates estimate, error and gain.
inline double TextbookKalmanStep(double measurement, double measurement_error, double process_noise,
                                 double adaptive_process_noise, double& estimate, double& error,
                                 double& gain) {
  gain = error / (error + measurement_error);  // Eq. 6.
  const double previous = estimate;
  estimate = previous + gain * (measurement - previous);  // Eq. 7.
  error = (1.0 - gain) * error + process_noise +
          adaptive_process_noise * std::abs(estimate - previous);  // Eq. 8, with process noise.
  return estimate;
}

// Paper convention: a constant gain (Eest held), Eq. 7 only.
inline double PaperKalmanStep(double measurement, double gain, double& estimate) {
  estimate = estimate + gain * (measurement - estimate);  // Eq. 7.
  return estimate;
}

}  // namespace smoothd::internal

#endif  // SMOOTHD_CORE_FILTERS_KALMAN_STEP_H_
