#include "core/moving_average.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

// Mean of the valid samples of z[first..last] (inclusive), NaN when none is valid.
double WindowMean(const double* z, int64_t stride, int64_t first, int64_t last) {
  double sum = 0.0;
  int64_t count = 0;
  for (int64_t i = first; i <= last; ++i) {
    const double v = z[i * stride];
    if (std::isnan(v)) continue;
    sum += v;
    ++count;
  }
  return count > 0 ? sum / static_cast<double>(count) : NAN;
}

// The paper's in-place convention on one channel (stride apart in `z`, overwritten).
void PaperInPlace(double* z, int64_t stride, int64_t frames, const MovingAverageParams& params) {
  const int64_t n = params.window;
  if (params.type == MovingAverageWindow::kTrailing) {
    for (int64_t t = n - 1; t < frames; ++t) z[t * stride] = WindowMean(z, stride, t - n + 1, t);
  } else {
    const int64_t h = n / 2;
    for (int64_t t = h; t + h < frames; ++t) z[t * stride] = WindowMean(z, stride, t - h, t + h);
  }
}

// Textbook centered window over the raw input, truncated at the ends: the trailing filter of
// the same width run h samples ahead, fed NaN (nothing) past the last frame, so out[t] is the
// mean of in[max(0, t - h) .. min(frames - 1, t + h)].
void CenteredTextbook(const double* in, double* out, int64_t stride, int64_t frames,
                      TrailingMovingAverage& filter, int64_t h) {
  for (int64_t j = 0; j < frames + h; ++j) {
    const double mean = filter.Filter(j < frames ? in[j * stride] : NAN);
    if (j >= h) out[(j - h) * stride] = mean;
  }
}

}  // namespace

absl::Status ValidateMovingAverageParams(const MovingAverageParams& params) {
  if (params.window < 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "moving_average.window = %d: must be at least 1 sample", params.window));
  }
  if (params.type == MovingAverageWindow::kCentered && params.window % 2 == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "moving_average.window = %d: a centered window must be odd (2h + 1 samples)",
        params.window));
  }
  return absl::OkStatus();
}

absl::StatusOr<FrameMatrix> MovingAverage(const ClipView& clip, const MovingAverageParams& params) {
  if (absl::Status s = ValidateMovingAverageParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  if (params.window > clip.frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "moving_average.window = %d: exceeds the clip's %d frames", params.window, clip.frames));
  }
  FrameMatrix out = clip.matrix();
  const int64_t stride = clip.channels;
  for (int64_t c = 0; c < clip.channels; ++c) {
    double* z = out.data() + c;
    if (params.convention == MovingAverageConvention::kPaper) {
      PaperInPlace(z, stride, clip.frames, params);
      continue;
    }
    absl::StatusOr<TrailingMovingAverage> filter = TrailingMovingAverage::Create(params.window);
    if (!filter.ok()) return filter.status();
    if (params.type == MovingAverageWindow::kTrailing) {
      for (int64_t t = 0; t < clip.frames; ++t) z[t * stride] = filter->Filter(clip.at(t, c));
    } else {
      CenteredTextbook(clip.samples.data() + c, z, stride, clip.frames, *filter,
                       params.window / 2);
    }
  }
  return out;
}

absl::StatusOr<TrailingMovingAverage> TrailingMovingAverage::Create(int window) {
  MovingAverageParams params;
  params.window = window;
  params.type = MovingAverageWindow::kTrailing;
  if (absl::Status s = ValidateMovingAverageParams(params); !s.ok()) return s;
  return TrailingMovingAverage(window);
}

double TrailingMovingAverage::Filter(double x) {
  // Neumaier's compensated add of one term.
  auto add = [this](double term) {
    const double t = sum_ + term;
    compensation_ += std::abs(sum_) >= std::abs(term) ? (sum_ - t) + term : (term - t) + sum_;
    sum_ = t;
  };
  if (valid_[next_]) {
    add(-ring_[next_]);
    --valid_count_;
  }
  const bool valid = !std::isnan(x);
  ring_[next_] = valid ? x : 0.0;
  valid_[next_] = valid;
  if (valid) {
    add(x);
    ++valid_count_;
  }
  next_ = next_ + 1 == ring_.size() ? 0 : next_ + 1;
  if (valid_count_ == 0) {
    sum_ = compensation_ = 0.0;  // An empty window holds exactly nothing.
    return NAN;
  }
  return (sum_ + compensation_) / static_cast<double>(valid_count_);
}

void TrailingMovingAverage::Reset() {
  std::fill(ring_.begin(), ring_.end(), 0.0);
  std::fill(valid_.begin(), valid_.end(), false);
  next_ = 0;
  valid_count_ = 0;
  sum_ = compensation_ = 0.0;
}

}  // namespace smoothd
