// Runs a causal, one-sample-at-a-time filter (a streaming filter object: ScalarKalman,
// OneEuroFilter, ConstantVelocityKalman, ...) over every channel of a whole clip: one copy of
// the filter a channel, frame by frame as the clip lies in memory, each frame's row read once.
// The offline form of a streaming filter is this, so that both give the same bits.
#ifndef SMOOTHD_CORE_SIGNAL_CHANNEL_RUNNER_H_
#define SMOOTHD_CORE_SIGNAL_CHANNEL_RUNNER_H_

#include <cstdint>
#include <vector>

#include "core/signal/clip.h"

namespace smoothd {

// A filter with Filter(x, t) is given the frame's time (t = f / frame_rate); one with
// Filter(x) is not.
template <typename ChannelFilter>
FrameMatrix RunPerChannel(const ClipView& clip, const ChannelFilter& prototype) {
  std::vector<ChannelFilter> filters(static_cast<size_t>(clip.channels), prototype);
  FrameMatrix out(clip.frames, clip.channels);
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double t = FrameTime(f, clip.frame_rate);
    const double* y = clip.samples.data() + f * clip.channels;
    double* o = out.data() + f * clip.channels;
    for (int64_t c = 0; c < clip.channels; ++c) {
      ChannelFilter& filter = filters[static_cast<size_t>(c)];
      if constexpr (requires { filter.Filter(y[c], t); }) {
        o[c] = filter.Filter(y[c], t);
      } else {
        o[c] = filter.Filter(y[c]);
      }
    }
  }
  return out;
}

}  // namespace smoothd

#endif  // SMOOTHD_CORE_SIGNAL_CHANNEL_RUNNER_H_
