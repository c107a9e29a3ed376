#include "core/signal/gaps.h"

#include <cmath>

namespace smoothd {

std::vector<Gap> FindGaps(const ClipView& clip, int64_t channel) {
  std::vector<Gap> gaps;
  for (int64_t f = 0; f < clip.frames; ++f) {
    if (!std::isnan(clip.at(f, channel))) continue;
    if (!gaps.empty() && gaps.back().first + gaps.back().count == f) {
      ++gaps.back().count;
    } else {
      gaps.push_back(Gap{f, 1});
    }
  }
  return gaps;
}

std::vector<std::vector<Gap>> FindGaps(const ClipView& clip) {
  // In frame order, every channel's runs side by side: a channel at a time would stride through
  // the whole clip once per channel.
  std::vector<std::vector<Gap>> gaps(static_cast<size_t>(clip.channels));
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double* frame = clip.samples.data() + f * clip.channels;
    for (int64_t c = 0; c < clip.channels; ++c) {
      if (!std::isnan(frame[c])) continue;
      std::vector<Gap>& runs = gaps[static_cast<size_t>(c)];
      if (!runs.empty() && runs.back().first + runs.back().count == f) {
        ++runs.back().count;
      } else {
        runs.push_back(Gap{f, 1});
      }
    }
  }
  return gaps;
}

GapPatterns ChannelsByGapPattern(const std::vector<std::vector<Gap>>& gaps) {
  GapPatterns patterns;
  for (size_t c = 0; c < gaps.size(); ++c) patterns[gaps[c]].push_back(static_cast<int64_t>(c));
  return patterns;
}

GapPatterns ChannelsByGapPattern(const ClipView& clip) {
  return ChannelsByGapPattern(FindGaps(clip));
}

void FillGapsLinear(double* samples, int64_t frames, int64_t stride) {
  auto at = [&](int64_t f) -> double& { return samples[f * stride]; };
  int64_t previous = -1;  // The last valid frame seen.
  for (int64_t f = 0; f <= frames; ++f) {
    if (f < frames && std::isnan(at(f))) continue;
    if (f > previous + 1) {  // Frames previous + 1 .. f - 1 are missing.
      for (int64_t g = previous + 1; g < f; ++g) {
        if (previous < 0) {
          at(g) = f < frames ? at(f) : NAN;
        } else if (f == frames) {
          at(g) = at(previous);
        } else {
          const double u = static_cast<double>(g - previous) / static_cast<double>(f - previous);
          at(g) = at(previous) + u * (at(f) - at(previous));
        }
      }
    }
    previous = f;
  }
}

FrameMatrix FilledLinear(const ClipView& clip) {
  FrameMatrix out = clip.matrix();
  for (int64_t c = 0; c < clip.channels; ++c)
    FillGapsLinear(out.data() + c, clip.frames, clip.channels);
  return out;
}

}  // namespace smoothd
