#include "core/spline/bspline_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/linalg/band_ldlt.h"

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

// Adds lambda D^T D to a band of half-bandwidth w >= 2, D the second divided differences of the
// coefficients at their Greville abscissae xi_i = (t_{i+1} + ... + t_{i+p}) / p, times 2 h^2
// (h the interior knot spacing) so that a row is (1, -2, 1) on uniform spans. The
// coefficients of a straight line are its values at the Greville abscissae (Marsden's identity),
// so D vanishes on it even where the clamped ends crowd the abscissae; plain (1, -2, 1) rows
// do not (bspline_design.h, pspline.h).
void AddGrevilleSecondDifferences(std::vector<double>& band, const KnotVector& knots, int w,
                                  double lambda) {
  const int p = knots.degree();
  const int64_t m = knots.control_points();
  absl::Span<const double> t = knots.knots();
  std::vector<double> xi(static_cast<size_t>(m));
  for (int64_t i = 0; i < m; ++i) {
    double sum = 0.0;
    for (int k = 1; k <= p; ++k) sum += t[static_cast<size_t>(i + k)];
    xi[static_cast<size_t>(i)] = sum / p;
  }
  const double h = (knots.end() - knots.start()) / static_cast<double>(m - p);
  for (int64_t r = 0; r + 2 < m; ++r) {
    const double left = xi[static_cast<size_t>(r + 1)] - xi[static_cast<size_t>(r)];
    const double right = xi[static_cast<size_t>(r + 2)] - xi[static_cast<size_t>(r + 1)];
    const double scale = 2.0 * h * h / (left + right);
    const std::array<double, 3> d = {scale / left, -scale / left - scale / right, scale / right};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b <= a; ++b) {
        band[static_cast<size_t>((r + b) * (w + 1) + (a - b))] +=
            lambda * d[static_cast<size_t>(a)] * d[static_cast<size_t>(b)];
      }
    }
  }
}

// One second difference of the sampled curve, C(t_{g-1}) - 2 C(t_g) + C(t_{g+1}) = row . P:
// row[k] is the weight of coefficient first + k.
struct CurveSecondDifference {
  int64_t first = 0;
  std::vector<double> row;
};

CurveSecondDifference SecondDifferenceAt(const KnotVector& knots, double frame_rate, int64_t g) {
  const int p = knots.degree();
  std::array<int64_t, 3> first{};
  std::array<std::array<double, kMaxBSplineDegree + 1>, 3> basis{};
  for (int k = 0; k < 3; ++k) {
    const double t = FrameTime(g - 1 + k, frame_rate);
    const int64_t span = knots.Span(t);
    knots.Basis(span, t, basis[static_cast<size_t>(k)].data());
    first[static_cast<size_t>(k)] = span - p;
  }
  // Spans only move forward with t: the row runs from the first frame's first function to the
  // last frame's last.
  CurveSecondDifference out{
      first[0], std::vector<double>(static_cast<size_t>(first[2] - first[0] + p + 1), 0.0)};
  constexpr std::array<double, 3> kWeights = {1.0, -2.0, 1.0};
  for (int k = 0; k < 3; ++k) {
    const int64_t offset = first[static_cast<size_t>(k)] - first[0];
    for (int a = 0; a <= p; ++a) {
      out.row[static_cast<size_t>(offset + a)] +=
          kWeights[static_cast<size_t>(k)] * basis[static_cast<size_t>(k)][static_cast<size_t>(a)];
    }
  }
  return out;
}

// The second differences of the sampled curve that involve a missing frame: centres g in
// [1, frames - 2] with g - 1, g or g + 1 in a gap, each once, in frame order.
std::vector<CurveSecondDifference> GapSecondDifferences(const KnotVector& knots, int64_t frames,
                                                        double frame_rate,
                                                        const std::vector<Gap>& gaps) {
  std::vector<CurveSecondDifference> out;
  int64_t next = 1;  // The first centre not yet taken.
  for (const Gap& gap : gaps) {
    const int64_t last = std::min(gap.first + gap.count, frames - 2);
    for (int64_t g = std::max(next, gap.first - 1); g <= last; ++g) {
      out.push_back(SecondDifferenceAt(knots, frame_rate, g));
    }
    next = std::max(next, last + 1);
  }
  return out;
}

// Adds weight x row row^T of every second difference to a band of half-bandwidth w.
void AddSecondDifferences(std::vector<double>& band, int w,
                          const std::vector<CurveSecondDifference>& differences, double weight) {
  for (const CurveSecondDifference& difference : differences) {
    const std::vector<double>& r = difference.row;
    const size_t size = r.size();
    for (size_t a = 0; a < size; ++a) {
      double* column = band.data() + (difference.first + static_cast<int64_t>(a)) * (w + 1);
      for (size_t d = 0; a + d < size; ++d) column[d] += weight * r[a] * r[a + d];
    }
  }
}

}  // namespace

bool GapsLeaveAKnotSpanEmpty(const KnotVector& knots, int64_t frames, double frame_rate,
                             const std::vector<Gap>& gaps) {
  auto span_of = [&](int64_t f) { return knots.Span(FrameTime(f, frame_rate)); };
  for (const Gap& gap : gaps) {
    const int64_t end = gap.first + gap.count;  // One past the gap.
    int64_t low = span_of(gap.first), high = span_of(end - 1);
    if (gap.first > 0 && span_of(gap.first - 1) == low) ++low;  // Shared with a sample before.
    if (end < frames && span_of(end) == high) --high;           // Shared with a sample after.
    if (low <= high) return true;
  }
  return false;
}

GapPenalty GapPenaltyBand(const KnotVector& knots, int64_t frames, double frame_rate,
                          const std::vector<Gap>& gaps, const BSplineParams& params,
                          double max_diagonal) {
  const int p = knots.degree();
  const int64_t m = knots.control_points();
  const std::vector<CurveSecondDifference> differences =
      GapSecondDifferences(knots, frames, frame_rate, gaps);
  // A row of the curve's second differences reaches p + 2 functions past its first when a knot
  // span is at least a frame long (m <= frames); the floor's rows reach 2.
  int w = std::max(p, 2);
  for (const CurveSecondDifference& d : differences) {
    w = std::max(w, static_cast<int>(d.row.size()) - 1);
  }
  GapPenalty out{w, params.gap_penalty * max_diagonal,
                 std::vector<double>(static_cast<size_t>(m * (w + 1)), 0.0)};
  AddSecondDifferences(out.band, w, differences, params.gap_curvature_weight);
  AddGrevilleSecondDifferences(out.band, knots, w, out.lambda);
  return out;
}

const ParamTable<BSplineParams>& BSplineParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<BSplineParams>(
        "bspline",
        "Least-squares B-spline (paper Section 2.2): smooth to the degree, fills gaps, gives "
        "velocities and accelerations.");
    t->Add(
        "degree", [](auto& p) -> auto& { return p.degree; }, SplineDegreeSpec());
    t->Add(
        "control_points", [](auto& p) -> auto& { return p.control_points; },
        ParamSpec()
            .Doc("Control points m.")
            .Limits("degree + 1 to the valid samples of every channel")
            .Default("required (or control_points_per_second, or auto_control_points)"));
    t->Add(
        "gap_penalty", [](auto& p) -> auto& { return p.gap_penalty; },
        ParamSpec()
            .Range(Between(1e-12, 1.0))
            .Doc("Floor: relative weight of the control points' second-difference penalty of "
                 "a fit regularized by its gaps."));
    t->Add(
        "gap_curvature_weight", [](auto& p) -> auto& { return p.gap_curvature_weight; },
        ParamSpec()
            .Range(Between(0.0, 1e8))
            .Doc("Weight (a sample's is 1) of the curve's second differences across missing "
                 "frames, where a gap empties a knot span: the fill is the smoothest curve."));
    return t;
  }();
  return *table;
}

absl::Status ValidateBSplineParams(const BSplineParams& params) {
  if (absl::Status s = BSplineParamTable().Check(params); !s.ok()) return s;
  if (params.control_points < params.degree + 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("bspline.control_points = %d is below degree + 1 = %d",
                        params.control_points, params.degree + 1));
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
    return absl::InvalidArgumentError(
        absl::StrFormat("chunk brings the clip to %d frames, more than the %d declared",
                        next_frame_ + count, frames_));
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
    return absl::FailedPreconditionError(
        absl::StrFormat("clip has %d frames of the %d declared", next_frame_, frames_));
  }
  const int p = params_.degree;
  const int64_t m = params_.control_points;
  std::vector<int64_t> valid_count(static_cast<size_t>(channels_), frames_);
  for (int64_t c = 0; c < channels_; ++c) {
    for (const Gap& gap : gaps_[static_cast<size_t>(c)])
      valid_count[static_cast<size_t>(c)] -= gap.count;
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
  const GapPatterns groups = ChannelsByGapPattern(gaps_);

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
    if (!GapsLeaveAKnotSpanEmpty(knots_, frames_, frame_rate_, gaps) &&
        min_diagonal >= BSplineParams::kWeakSupport * max_diagonal) {
      solver = BandLdlt::Factor(band, m, p, floor);
    }
    const bool regularized = !solver.has_value();
    if (regularized) {
      const GapPenalty penalty =
          GapPenaltyBand(knots_, frames_, frame_rate_, gaps, params_, max_diagonal);
      const int w = penalty.bandwidth;
      std::vector<double> system = penalty.band;
      for (int64_t j = 0; j < m; ++j) {
        for (int d = 0; d <= p; ++d) {
          system[static_cast<size_t>(j * (w + 1) + d)] +=
              band[static_cast<size_t>(j * (p + 1) + d)];
        }
      }
      solver =
          BandLdlt::Factor(std::move(system), m, w, BSplineParams::kSingularPivot * penalty.lambda);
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
        for (int64_t j = 0; j < k; ++j)
          gathered[static_cast<size_t>(i * k + j)] = rhs_(i, members[static_cast<size_t>(j)]);
      }
      solver->Solve(gathered.data(), k);
      for (int64_t i = 0; i < m; ++i) {
        for (int64_t j = 0; j < k; ++j)
          coefficients(i, members[static_cast<size_t>(j)]) =
              gathered[static_cast<size_t>(i * k + j)];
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
      const double rss =
          sum_squares_[c] - 2.0 * cross[static_cast<size_t>(j)] + quadratic[static_cast<size_t>(j)];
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
