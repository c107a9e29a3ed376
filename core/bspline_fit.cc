#include "core/bspline_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/band_ldlt.h"

namespace smoothd {
namespace {

// Adds b b^T (p + 1 values, starting at basis function `first`) to a lower band.
void AddOuter(std::vector<double>& band, int p, int64_t first, const double* b, double sign) {
  const int64_t width = p + 1;
  for (int a = 0; a <= p; ++a) {
    double* column = band.data() + (first + a) * width;
    for (int d = 0; a + d <= p; ++d) column[d] += sign * b[a] * b[a + d];
  }
}

// The band (half-bandwidth p) widened to w >= 2 with lambda D2^T D2 added: the
// second-difference penalty of Eilers & Marx.
std::vector<double> Penalized(const std::vector<double>& band, int p, int64_t m, int w,
                              double lambda) {
  constexpr std::array<double, 3> kD2 = {1.0, -2.0, 1.0};
  std::vector<double> out(static_cast<size_t>(m * (w + 1)), 0.0);
  for (int64_t j = 0; j < m; ++j) {
    for (int d = 0; d <= p; ++d) out[static_cast<size_t>(j * (w + 1) + d)] = band[static_cast<size_t>(j * (p + 1) + d)];
  }
  for (int64_t r = 0; r + 2 < m; ++r) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b <= a; ++b) {
        out[static_cast<size_t>((r + b) * (w + 1) + (a - b))] +=
            lambda * kD2[static_cast<size_t>(a)] * kD2[static_cast<size_t>(b)];
      }
    }
  }
  return out;
}

}  // namespace

absl::Status ValidateBSplineParams(const BSplineParams& params) {
  if (params.degree < 1 || params.degree > kMaxBSplineDegree) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "bspline.degree = %d: must be between 1 and %d", params.degree, kMaxBSplineDegree));
  }
  if (params.control_points < params.degree + 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("bspline.control_points = %d is below degree + 1 = %d",
                        params.control_points, params.degree + 1));
  }
  if (!(params.gap_penalty >= 1e-12 && params.gap_penalty <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "bspline.gap_penalty = %g: must be between 1e-12 and 1", params.gap_penalty));
  }
  return absl::OkStatus();
}

BSplineAccumulator::BSplineAccumulator(const BSplineParams& params, KnotVector knots,
                                       int64_t frames, int64_t channels, double frame_rate)
    : params_(params),
      knots_(std::move(knots)),
      frames_(frames),
      channels_(channels),
      frame_rate_(frame_rate),
      gram_(static_cast<size_t>(params.control_points * (params.degree + 1)), 0.0),
      rhs_(FrameMatrix::Zero(params.control_points, channels)),
      gaps_(static_cast<size_t>(channels)),
      sum_squares_(static_cast<size_t>(channels), 0.0) {}

absl::StatusOr<BSplineAccumulator> BSplineAccumulator::Create(const BSplineParams& params,
                                                              int64_t frames, int64_t channels,
                                                              double frame_rate) {
  if (absl::Status s = ValidateBSplineParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClipShape(frames, channels, frame_rate); !s.ok()) return s;
  if (params.control_points > frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "bspline.control_points = %d exceeds the clip's %d frames: the fit needs at least one "
        "sample per control point (control_points = frames interpolates)",
        params.control_points, frames));
  }
  KnotVector knots = KnotVector::ClampedUniform(params.degree, params.control_points, 0.0,
                                                FrameTime(frames - 1, frame_rate));
  return BSplineAccumulator(params, std::move(knots), frames, channels, frame_rate);
}

absl::Status BSplineAccumulator::AddFrames(absl::Span<const double> chunk) {
  if (chunk.size() % static_cast<size_t>(channels_) != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "chunk has %d values, not a whole number of %d-channel frames", chunk.size(), channels_));
  }
  const int64_t count = static_cast<int64_t>(chunk.size()) / channels_;
  if (next_frame_ + count > frames_) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "chunk brings the clip to %d frames, more than the %d declared", next_frame_ + count,
        frames_));
  }
  const int p = params_.degree;
  const int64_t width = channels_;
  std::array<double, kMaxBSplineDegree + 1> b{};
  double* sum_squares = sum_squares_.data();
  for (int64_t i = 0; i < count; ++i) {
    const int64_t frame = next_frame_ + i;
    const double* y = chunk.data() + i * width;
    double probe = 0.0;  // NaN if any sample of the frame is NaN or +-Inf.
    for (int64_t c = 0; c < width; ++c) probe += y[c] * 0.0;
    const bool complete = !std::isnan(probe);
    if (!complete) {
      for (int64_t c = 0; c < width; ++c) {
        if (std::isinf(y[c])) return InfiniteSampleError(frame, c, y[c]);
      }
    }
    const double t = FrameTime(frame, frame_rate_);
    const int64_t span = knots_.Span(t);
    knots_.Basis(span, t, b.data());
    const int64_t first = span - p;
    double* rhs = rhs_.data() + first * width;  // Row first + a is rhs + a * width.
    if (complete) {
      AddOuter(gram_, p, first, b.data(), +1.0);
      // The hot loop: p + 1 rows of the right-hand sides and the sums of squares, every
      // channel, contiguous.
      for (int a = 0; a <= p; ++a) {
        const double ba = b[static_cast<size_t>(a)];
        double* row = rhs + a * width;
        for (int64_t c = 0; c < width; ++c) row[c] += ba * y[c];
      }
      for (int64_t c = 0; c < width; ++c) sum_squares[c] += y[c] * y[c];
      continue;
    }
    incomplete_frames_.push_back(frame);
    for (int64_t c = 0; c < width; ++c) {
      if (std::isnan(y[c])) {
        std::vector<Gap>& gaps = gaps_[static_cast<size_t>(c)];
        if (!gaps.empty() && gaps.back().first + gaps.back().count == frame) {
          ++gaps.back().count;
        } else {
          gaps.push_back(Gap{frame, 1});
        }
        continue;
      }
      sum_squares[c] += y[c] * y[c];
      for (int a = 0; a <= p; ++a) rhs[a * width + c] += b[static_cast<size_t>(a)] * y[c];
    }
  }
  next_frame_ += count;
  return absl::OkStatus();
}

absl::StatusOr<BSplineFit> BSplineAccumulator::Solve() const {
  if (next_frame_ != frames_) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "clip has %d frames of the %d declared", next_frame_, frames_));
  }
  const int p = params_.degree;
  const int64_t m = params_.control_points;
  std::vector<int64_t> valid_count(static_cast<size_t>(channels_), frames_);
  for (int64_t c = 0; c < channels_; ++c) {
    for (const Gap& gap : gaps_[static_cast<size_t>(c)]) valid_count[static_cast<size_t>(c)] -= gap.count;
  }
  for (int64_t c = 0; c < channels_; ++c) {
    const int64_t valid = valid_count[static_cast<size_t>(c)];
    if (valid == 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "clip channel %d has no valid sample: every one of its %d samples is NaN", c, frames_));
    }
    if (m > valid) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "bspline.control_points = %d exceeds the %d valid samples of channel %d", m, valid, c));
    }
  }
  // Channels with the same gaps share one normal matrix, hence one factorization.
  std::map<std::vector<Gap>, std::vector<int64_t>> groups;
  for (int64_t c = 0; c < channels_; ++c) groups[gaps_[static_cast<size_t>(c)]].push_back(c);

  BSplineFit fit{BSplineCurve(knots_, FrameMatrix()),
                 std::vector<bool>(static_cast<size_t>(channels_), false), gaps_,
                 std::vector<double>(static_cast<size_t>(channels_), 0.0), 0};
  FrameMatrix coefficients(m, channels_);
  std::array<double, kMaxBSplineDegree + 1> b{};
  std::vector<double> gathered;
  for (const auto& [gaps, members] : groups) {
    // The complete frames, plus the incomplete ones where this pattern has a sample (the
    // gaps and the incomplete frames are both in frame order: one merge walk).
    std::vector<double> band = gram_;
    auto gap = gaps.begin();
    for (int64_t f : incomplete_frames_) {
      while (gap != gaps.end() && gap->first + gap->count <= f) ++gap;
      if (gap != gaps.end() && gap->first <= f) continue;  // Missing here.
      const double t = FrameTime(f, frame_rate_);
      const int64_t span = knots_.Span(t);
      knots_.Basis(span, t, b.data());
      AddOuter(band, p, span - p, b.data(), +1.0);
    }
    double max_diagonal = 0.0, min_diagonal = INFINITY;
    for (int64_t i = 0; i < m; ++i) {
      max_diagonal = std::max(max_diagonal, band[static_cast<size_t>(i * (p + 1))]);
      min_diagonal = std::min(min_diagonal, band[static_cast<size_t>(i * (p + 1))]);
    }
    const double floor = BSplineParams::kSingularPivot * max_diagonal;
    std::optional<BandLdlt> solver;
    if (min_diagonal >= BSplineParams::kWeakSupport * max_diagonal) {
      solver = BandLdlt::Factor(band, m, p, floor);
    }
    const bool regularized = !solver.has_value();
    if (regularized) {
      const double lambda = params_.gap_penalty * max_diagonal;
      const int w = std::max(p, 2);
      solver = BandLdlt::Factor(Penalized(band, p, m, w, lambda), m, w,
                                BSplineParams::kSingularPivot * lambda);
      if (!solver.has_value()) {
        return absl::InternalError(absl::StrFormat(
            "bspline: the penalized normal matrix of channel %d is singular", members.front()));
      }
    }
    // Solve in place on the group's right-hand sides, row-major: all channels at once when
    // they share one pattern (the usual case), else the group's columns gathered.
    const int64_t k = static_cast<int64_t>(members.size());
    if (k == channels_) {
      coefficients = rhs_;
      solver->Solve(coefficients.data(), k);
    } else {
      gathered.resize(static_cast<size_t>(m * k));
      for (int64_t i = 0; i < m; ++i) {
        for (int64_t j = 0; j < k; ++j) gathered[static_cast<size_t>(i * k + j)] = rhs_(i, members[static_cast<size_t>(j)]);
      }
      solver->Solve(gathered.data(), k);
      for (int64_t i = 0; i < m; ++i) {
        for (int64_t j = 0; j < k; ++j) coefficients(i, members[static_cast<size_t>(j)]) = gathered[static_cast<size_t>(i * k + j)];
      }
    }
    // |y - B x|^2 = y^T y - 2 x^T (B^T y) + x^T G x per channel, clamped at 0 against
    // rounding; accumulated row by row so that the coefficients are read contiguously.
    std::vector<double> cross(static_cast<size_t>(k), 0.0), quadratic(static_cast<size_t>(k), 0.0);
    for (int64_t i = 0; i < m; ++i) {
      const double* x = coefficients.data() + i * channels_;
      const double* r = rhs_.data() + i * channels_;
      const double* g = band.data() + i * (p + 1);
      for (int64_t j = 0; j < k; ++j) {
        const int64_t c = members[static_cast<size_t>(j)];
        double q = g[0] * x[c] * x[c];
        for (int d = 1; d <= p && i + d < m; ++d) q += 2.0 * g[d] * x[c] * x[d * channels_ + c];
        cross[static_cast<size_t>(j)] += x[c] * r[c];
        quadratic[static_cast<size_t>(j)] += q;
      }
    }
    for (int64_t j = 0; j < k; ++j) {
      const size_t c = static_cast<size_t>(members[static_cast<size_t>(j)]);
      fit.regularized[c] = regularized;
      const double rss = sum_squares_[c] - 2.0 * cross[static_cast<size_t>(j)] +
                         quadratic[static_cast<size_t>(j)];
      fit.residual_rms[c] = std::sqrt(std::max(0.0, rss) / static_cast<double>(valid_count[c]));
    }
    ++fit.factorizations;
  }
  fit.curve = BSplineCurve(knots_, std::move(coefficients));
  return fit;
}

absl::StatusOr<BSplineFit> FitBSpline(const ClipView& clip, const BSplineParams& params) {
  if (absl::Status s = ValidateBSplineParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  absl::StatusOr<BSplineAccumulator> acc =
      BSplineAccumulator::Create(params, clip.frames, clip.channels, clip.frame_rate);
  if (!acc.ok()) return acc.status();
  if (absl::Status s = acc->AddFrames(clip.samples); !s.ok()) return s;
  return acc->Solve();
}

}  // namespace smoothd
