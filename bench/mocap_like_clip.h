// The clip the benchmarks run on: slow sinusoids plus Gaussian noise (sigma 0.5), like joint
// angles in degrees, frames x channels, frame-major, seeded (the same numbers in every run).
#ifndef SMOOTHD_BENCH_MOCAP_LIKE_CLIP_H_
#define SMOOTHD_BENCH_MOCAP_LIKE_CLIP_H_

#include <cmath>
#include <cstdint>
#include <random>

#include "core/signal/clip.h"

namespace smoothd {

inline FrameMatrix MocapLikeClip(int64_t frames, int64_t channels) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.5);
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) = 40.0 * std::sin(0.01 * static_cast<double>(f) * (1.0 + 0.1 * c)) + noise(rng);
    }
  }
  return clip;
}

}  // namespace smoothd

#endif  // SMOOTHD_BENCH_MOCAP_LIKE_CLIP_H_
