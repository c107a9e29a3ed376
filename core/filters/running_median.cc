#include "core/filters/running_median.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

// One channel's window: its valid samples, ascending, in a slice of the frame's scratch.
class SortedWindow {
 public:
  explicit SortedWindow(double* values) : values_(values) {}

  void Insert(double x) {
    if (std::isnan(x)) return;
    double* at = std::upper_bound(values_, values_ + count_, x);
    std::copy_backward(at, values_ + count_, values_ + count_ + 1);
    *at = x;
    ++count_;
  }
  // Removes one sample equal to x (a value the window holds: it was inserted).
  void Erase(double x) {
    if (std::isnan(x)) return;
    double* at = std::lower_bound(values_, values_ + count_, x);
    std::copy(at + 1, values_ + count_, at);
    --count_;
  }
  // numpy.nanmedian of the window: the middle value, or the two middle ones' mean.
  double Median() const {
    if (count_ == 0) return NAN;
    const int64_t mid = count_ / 2;
    if (count_ % 2 == 1) return values_[mid];
    return (values_[mid - 1] + values_[mid]) / 2.0;
  }

 private:
  double* values_;
  int64_t count_ = 0;
};

}  // namespace

const ParamTable<RunningMedianParams>& RunningMedianParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<RunningMedianParams>(
        "running_median",
        "Centered running median for spike removal (Tukey 1977), "
        "scipy.ndimage.median_filter(mode='nearest') per channel; gaps: the median of the "
        "window's valid samples.");
    t->Add(
        "window", [](auto& p) -> auto& { return p.window; },
        ParamSpec()
            .Range(Between(1, RunningMedianParams::kMaxWindow))
            .Doc("Samples in the window, centered on the output sample.")
            .Limits("odd"));
    return t;
  }();
  return *table;
}

absl::Status ValidateRunningMedianParams(const RunningMedianParams& params) {
  if (absl::Status s = RunningMedianParamTable().Check(params); !s.ok()) return s;
  if (params.window % 2 == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "running_median.window = %d: must be odd (2h + 1 samples centered on the output sample)",
        params.window));
  }
  return absl::OkStatus();
}

absl::StatusOr<FrameMatrix> FilterRunningMedian(const ClipView& clip,
                                                const RunningMedianParams& params) {
  if (absl::Status s = ValidateRunningMedianParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  const int64_t frames = clip.frames, channels = clip.channels, h = params.window / 2;
  // mode="nearest": a window reaching past an end repeats the end sample.
  auto sample = [&](int64_t f, int64_t c) {
    return clip.at(std::clamp<int64_t>(f, 0, frames - 1), c);
  };
  std::vector<double> scratch(static_cast<size_t>(channels * params.window));
  std::vector<SortedWindow> windows;
  windows.reserve(static_cast<size_t>(channels));
  for (int64_t c = 0; c < channels; ++c) {
    windows.emplace_back(scratch.data() + c * params.window);
    for (int64_t f = -h; f <= h; ++f) windows.back().Insert(sample(f, c));
  }
  FrameMatrix out(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    double* o = out.data() + f * channels;
    for (int64_t c = 0; c < channels; ++c) {
      SortedWindow& window = windows[static_cast<size_t>(c)];
      if (f > 0) {
        window.Erase(sample(f - h - 1, c));
        window.Insert(sample(f + h, c));
      }
      o[c] = window.Median();
    }
  }
  return out;
}

}  // namespace smoothd
