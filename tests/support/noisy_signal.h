// The smoothers' test signals: smooth, mocap-like curves of time, and a channel of one of them
// with Gaussian noise. The noise comes from std::mt19937_64, whose sequence the standard fixes,
// so a seed gives the same samples wherever a test draws it.
#ifndef SMOOTHD_TESTS_SUPPORT_NOISY_SIGNAL_H_
#define SMOOTHD_TESTS_SUPPORT_NOISY_SIGNAL_H_

#include <cmath>
#include <cstdint>
#include <random>

#include "absl/functional/function_ref.h"
#include "core/signal/clip.h"

namespace smoothd::testing {

// Sines at 0.7, 1.9 and 4.3 Hz of amplitudes 1, 0.5 and 0.25: the band of most human movement.
inline double SumOfSines(double t) {
  return std::sin(2 * M_PI * 0.7 * t) + 0.5 * std::sin(2 * M_PI * 1.9 * t + 1) +
         0.25 * std::sin(2 * M_PI * 4.3 * t + 2);
}

// A movement: a step of 40 over about a second, centred at t = 2.5 s, on a 1.2 Hz sine.
inline double Movement(double t) {
  return 30 + 20 * std::tanh(3 * (t - 2.5)) + 5 * std::sin(2 * M_PI * 1.2 * t);
}

// A mocap-like channel (degrees or cm) over 5 s: a slow sway, two faster components (0.4, 1.3
// and 2.9 Hz, amplitudes 10, 4 and 1.5) and a smooth step of 6 at 2.5 s (a weight shift).
inline double SinesOnAStep(double t) {
  return 10 * std::sin(2 * M_PI * 0.4 * t) + 4 * std::sin(2 * M_PI * 1.3 * t + 1.0) +
         1.5 * std::sin(2 * M_PI * 2.9 * t + 2.0) + 3 * std::tanh((t - 2.5) * 4);
}

struct NoisyChannel {
  FrameMatrix truth;  // frames x 1: truth(FrameTime(f, frame_rate)).
  FrameMatrix noisy;  // truth + noise.
};

// `truth` at the frame times of `frames` frames, plus independent N(0, sigma^2) noise drawn from
// `rng`, one draw a frame in frame order (a test may go on drawing from rng).
inline NoisyChannel MakeNoisyChannel(absl::FunctionRef<double(double t)> truth, int64_t frames,
                                     double frame_rate, double sigma, std::mt19937_64& rng) {
  NoisyChannel out{FrameMatrix(frames, 1), FrameMatrix(frames, 1)};
  std::normal_distribution<double> noise(0.0, sigma);
  for (int64_t f = 0; f < frames; ++f) {
    out.truth(f, 0) = truth(FrameTime(f, frame_rate));
    out.noisy(f, 0) = out.truth(f, 0) + noise(rng);
  }
  return out;
}

// The same from a generator seeded with `seed`.
inline NoisyChannel MakeNoisyChannel(absl::FunctionRef<double(double t)> truth, int64_t frames,
                                     double frame_rate, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  return MakeNoisyChannel(truth, frames, frame_rate, sigma, rng);
}

}  // namespace smoothd::testing

#endif  // SMOOTHD_TESTS_SUPPORT_NOISY_SIGNAL_H_
