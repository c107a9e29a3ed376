#include "core/filters/moving_average.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

// Neumaier's compensated add of one term: the streaming filter and the offline one both use
// it, in the same order, so they give the same bits.
inline void CompensatedAdd(double& sum, double& compensation, double term) {
  const double t = sum + term;
  compensation += std::abs(sum) >= std::abs(term) ? (sum - t) + term : (term - t) + sum;
  sum = t;
}

inline bool AllFinite(const double* row, int64_t n) {
  double probe = 0.0;  // NaN if any value is NaN or +-Inf.
  for (int64_t c = 0; c < n; ++c) probe += row[c] * 0.0;
  return !std::isnan(probe);
}

// out[c] = mean of the valid z[i * C + c], i = first..last; NaN when none is. Summed in i
// order, frame by frame, so that all channels advance together (adding 0.0 for a NaN leaves
// the sum's bits as skipping it would: the sum is never -0.0).
void WindowMeanRow(const double* z, int64_t channels, int64_t first, int64_t last, double* sum,
                   double* count, double* out) {
  std::fill(sum, sum + channels, 0.0);
  std::fill(count, count + channels, 0.0);
  for (int64_t i = first; i <= last; ++i) {
    const double* row = z + i * channels;
    for (int64_t c = 0; c < channels; ++c) {
      const bool valid = !std::isnan(row[c]);
      sum[c] += valid ? row[c] : 0.0;
      count[c] += valid ? 1.0 : 0.0;
    }
  }
  for (int64_t c = 0; c < channels; ++c) out[c] = count[c] > 0.0 ? sum[c] / count[c] : NAN;
}

// The paper's in-place convention on every channel (z frame-major, overwritten row by row).
void PaperInPlace(double* z, int64_t frames, int64_t channels, const MovingAverageParams& params) {
  const int64_t n = params.window;
  std::vector<double> sum(static_cast<size_t>(channels)), count(sum.size()), row(sum.size());
  const bool trailing = params.type == MovingAverageWindow::kTrailing;
  const int64_t before = trailing ? n - 1 : n / 2, after = trailing ? 0 : n / 2;
  for (int64_t t = before; t + after < frames; ++t) {
    WindowMeanRow(z, channels, t - before, t + after, sum.data(), count.data(), row.data());
    std::copy(row.begin(), row.end(), z + t * channels);
  }
}

// The textbook filter on every channel: the trailing window of `window` samples run `ahead`
// samples ahead of the output (0: trailing; h: centered, fed nothing past the last frame), so
// out[t] is the mean of the valid in[max(0, t + ahead - window + 1) .. min(frames - 1, t + ahead)].
// Per channel it is TrailingMovingAverage's arithmetic exactly; a frame where every sample
// entering and leaving the window is valid runs as one vectorizable loop.
void TextbookSliding(const double* in, double* out, int64_t frames, int64_t channels,
                     int64_t window, int64_t ahead) {
  const size_t width = static_cast<size_t>(channels);
  std::vector<double> sum(width, 0.0), compensation(width, 0.0), count(width, 0.0);
  double* s = sum.data();
  double* k = compensation.data();
  double* n = count.data();
  for (int64_t j = 0; j < frames + ahead; ++j) {
    const double* entering = j < frames ? in + j * channels : nullptr;
    const double* leaving = j >= window ? in + (j - window) * channels : nullptr;
    double* o = j >= ahead ? out + (j - ahead) * channels : nullptr;
    if (entering != nullptr && leaving != nullptr && AllFinite(entering, channels) &&
        AllFinite(leaving, channels)) {
      for (int64_t c = 0; c < channels; ++c) {
        CompensatedAdd(s[c], k[c], -leaving[c]);
        CompensatedAdd(s[c], k[c], entering[c]);
        if (o != nullptr) o[c] = (s[c] + k[c]) / n[c];
      }
      continue;
    }
    for (int64_t c = 0; c < channels; ++c) {
      if (leaving != nullptr && !std::isnan(leaving[c])) {
        CompensatedAdd(s[c], k[c], -leaving[c]);
        n[c] -= 1.0;
      }
      if (entering != nullptr && !std::isnan(entering[c])) {
        CompensatedAdd(s[c], k[c], entering[c]);
        n[c] += 1.0;
      }
      if (n[c] == 0.0) s[c] = k[c] = 0.0;  // An empty window holds exactly nothing.
      if (o != nullptr) o[c] = n[c] == 0.0 ? NAN : (s[c] + k[c]) / n[c];
    }
  }
}

}  // namespace

const ParamTable<MovingAverageParams>& MovingAverageParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<MovingAverageParams>(
        "moving_average",
        "Moving average (paper Section 2.1): centered (offline) or trailing (causal) window.");
    t->Add(
        "window", [](auto& p) -> auto& { return p.window; },
        ParamSpec()
            .Range(AtLeast(1))
            .Doc("Samples in the window.")
            .Limits("odd when centered; at most the clip's frames"));
    t->Add(
        "type", [](auto& p) -> auto& { return p.type; },
        ParamSpec()
            .Choices({"trailing", "centered"})
            .Doc("Centered (the paper's symmetric) or trailing (asymmetric, causal).")
            .Default("centered; trailing where the filter must be causal (streams)"));
    t->Add(
        "convention", [](auto& p) -> auto& { return p.convention; },
        ParamSpec()
            .Choices({"textbook", "paper"})
            .Doc("Textbook (windows truncated at the ends) or the paper's in-place average.")
            .Limits("the paper's is offline only"));
    return t;
  }();
  return *table;
}

absl::Status ValidateMovingAverageParams(const MovingAverageParams& params) {
  if (absl::Status s = MovingAverageParamTable().Check(params); !s.ok()) return s;
  if (params.type == MovingAverageWindow::kCentered && params.window % 2 == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "moving_average.window = %d: a centered window must be odd (2h + 1 samples)",
        params.window));
  }
  return absl::OkStatus();
}

absl::Status CheckMovingAverageWindow(const MovingAverageParams& params, int64_t frames) {
  if (params.window > frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "moving_average.window = %d: exceeds the clip's %d frames", params.window, frames));
  }
  return absl::OkStatus();
}

absl::StatusOr<FrameMatrix> FilterMovingAverage(const ClipView& clip,
                                                const MovingAverageParams& params) {
  if (absl::Status s = ValidateMovingAverageParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  if (absl::Status s = CheckMovingAverageWindow(params, clip.frames); !s.ok()) return s;
  if (params.convention == MovingAverageConvention::kPaper) {
    FrameMatrix out = clip.matrix();
    PaperInPlace(out.data(), clip.frames, clip.channels, params);
    return out;
  }
  FrameMatrix out(clip.frames, clip.channels);
  const int64_t ahead = params.type == MovingAverageWindow::kCentered ? params.window / 2 : 0;
  TextbookSliding(clip.samples.data(), out.data(), clip.frames, clip.channels, params.window,
                  ahead);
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
  auto add = [this](double term) { CompensatedAdd(sum_, compensation_, term); };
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

TrailingMovingAverage::State TrailingMovingAverage::state() const {
  State s;
  s.ring.resize(ring_.size());
  for (size_t i = 0; i < ring_.size(); ++i) s.ring[i] = valid_[i] ? ring_[i] : NAN;
  s.next = static_cast<int64_t>(next_);
  s.sum = sum_;
  s.compensation = compensation_;
  return s;
}

absl::Status TrailingMovingAverage::Restore(const State& state) {
  if (state.ring.size() != ring_.size() || state.next < 0 ||
      state.next >= static_cast<int64_t>(ring_.size()) || !std::isfinite(state.sum) ||
      !std::isfinite(state.compensation)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("moving average state: does not fit a %d-sample window", ring_.size()));
  }
  for (double v : state.ring) {
    if (std::isinf(v)) return absl::InvalidArgumentError("moving average state: infinite sample");
  }
  valid_count_ = 0;
  for (size_t i = 0; i < ring_.size(); ++i) {
    valid_[i] = !std::isnan(state.ring[i]);
    ring_[i] = valid_[i] ? state.ring[i] : 0.0;
    valid_count_ += valid_[i] ? 1 : 0;
  }
  next_ = static_cast<size_t>(state.next);
  sum_ = state.sum;
  compensation_ = state.compensation;
  return absl::OkStatus();
}

void TrailingMovingAverage::Reset() {
  std::fill(ring_.begin(), ring_.end(), 0.0);
  std::fill(valid_.begin(), valid_.end(), false);
  next_ = 0;
  valid_count_ = 0;
  sum_ = compensation_ = 0.0;
}

}  // namespace smoothd
