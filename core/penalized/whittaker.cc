#include "core/penalized/whittaker.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/linalg/band_ldlt.h"
#include "core/linalg/band_qr.h"
#include "core/linalg/difference_penalty.h"
#include "core/signal/gaps.h"

namespace smoothd {
namespace {

// A pivot R(j, j)^2 at or below this fraction of A = W + lambda D^T D's largest diagonal entry
// is refused: 16 ulps, as when A itself was factored. R is accurate below that (its rounding
// is eps |M|, not eps^1/2 |M|), but a system that near singular (cond(M) above ~1e7) has no
// fill worth returning; it refuses a lambda too small to hold a gap's fill (1e-300, say). (Not
// BSplineParams::kSingularPivot = 1e-10: at lambda = 1e12 the diagonal is ~6e12 while the
// pivots that carry the penalty's null space (the fitted polynomial) are O(n).)
constexpr double kPivotFloor = 16 * std::numeric_limits<double>::epsilon();

// The channels of one missing-sample pattern: they share W, hence M = [W^1/2; lambda^1/2 D].
class Group {
 public:
  // Solved for the centred samples (PatternSamples): rounding then scales with the signal's
  // variation, not its offset (mocap positions sit far from 0).
  Group(const ClipView& clip, std::vector<int64_t> channels, const std::vector<Gap>& gaps,
        int order)
      : samples_(clip, std::move(channels), gaps),
        order_(order),
        differences_(DifferenceCoefficients(order)),
        first_(samples_.first_valid()),
        last_(samples_.last_valid()) {}

  int64_t valid() const { return samples_.valid(); }

  // Solves min |W^1/2 (y - z)|^2 + lambda |D z|^2 for members (indices into the pattern's
  // channels): their criterion values into scores, tr H into *trace, the smoothed channels
  // into `output` when given. False when the system is numerically singular.
  //
  // Two things keep it well conditioned (band_qr.h: a Cholesky solve of W + lambda D^T D
  // fills a line off by whole units once a long gap or a large lambda squares the condition
  // number to 1e16):
  // - The missing frames before the first sample and after the last are left out of the
  //   system. Each penalty row that reaches them has a frame of its own there, which can make
  //   it 0, so they add nothing to the minimum: the fit of the samples is that of the clip cut
  //   to [first sample, last sample], and they continue its polynomial of degree d - 1 (the
  //   penalty's null space) from its first or last d values. Left in, they are what makes the
  //   system singular to rounding: an extrapolation's variance grows with its length.
  // - The rest is solved as least squares, [W^1/2; lambda^1/2 D] z ~ [W^1/2 y; 0], by QR.
  bool Evaluate(double lambda, LambdaCriterion criterion, absl::Span<const int64_t> members,
                absl::Span<double> scores, double* trace, FrameMatrix* output) {
    const std::vector<double>& weights = samples_.weights();
    const int w = order_;
    const int64_t stride = w + 1;
    const int64_t k = static_cast<int64_t>(members.size());
    const int64_t first = first_, m = last_ - first_ + 1;  // The unknowns: frames first + i.
    double penalty_diagonal = 0.0;  // D^T D's largest diagonal entry (at most).
    for (double c : differences_) penalty_diagonal += c * c;
    const double floor = kPivotFloor * (1.0 + lambda * penalty_diagonal);

    // The samples first (weight w), y - mean, members side by side: each fills its own empty
    // row of R without a rotation. Then the penalty's rows (D's differences, weight lambda) in
    // order, d + 1 rotations each: two-thirds of the divisions of adding both rows frame by
    // frame (d = 2). A single member (the search's refinement) reads its cached column
    // instead of striding the clip.
    if (qr_.has_value()) {
      qr_->Reset(k);
    } else {
      qr_.emplace(m, w, k);
    }
    BandQr& qr = *qr_;
    const double* column = k == 1 ? samples_.Column(members[0]) : nullptr;
    sample_rhs_.resize(static_cast<size_t>(k));
    const double one = 1.0;
    for (int64_t i = 0; i < m; ++i) {
      const int64_t f = first + i;
      const double weight = weights[static_cast<size_t>(f)];
      if (weight == 0.0) continue;
      for (int64_t j = 0; j < k; ++j) {
        sample_rhs_[static_cast<size_t>(j)] =
            column != nullptr ? column[f] : samples_.Centred(f, members[static_cast<size_t>(j)]);
      }
      qr.AddRow(i, absl::MakeConstSpan(&one, 1), sample_rhs_.data(), weight);
    }
    for (int64_t i = 0; i + w < m; ++i) qr.AddRow(i, differences_, nullptr, lambda);
    const std::optional<BandLdlt> factor = qr.Ldlt(floor);
    if (!factor.has_value()) return false;

    // h_ff = w_f (A^-1)_ff: the selected inverse's diagonal.
    const std::vector<double> inverse = factor->InverseBand();
    leverage_.resize(static_cast<size_t>(m));
    double tr = 0.0;
    for (int64_t i = 0; i < m; ++i) {
      const double h =
          weights[static_cast<size_t>(first + i)] * inverse[static_cast<size_t>(i * stride)];
      leverage_[static_cast<size_t>(i)] = h;
      tr += h;
    }
    *trace = tr;
    // Every frame of the members, n x k: solved on [first_, last_], the end polynomials beyond.
    solution_.resize(static_cast<size_t>(samples_.clip().frames * k));
    qr.Solve(floor, solution_.data() + first * k);
    ContinueEnds(order_, first_, last_, k, absl::MakeSpan(solution_));

    // Residuals frame by frame, every member: the solution is read in its row-major order.
    rss_.assign(static_cast<size_t>(k), 0.0);
    loo_.assign(static_cast<size_t>(k), 0.0);
    const bool loo = criterion == LambdaCriterion::kLeaveOneOut;
    const double valid = static_cast<double>(samples_.valid());
    for (int64_t i = 0; i < m; ++i) {
      const int64_t f = first + i;
      if (weights[static_cast<size_t>(f)] == 0.0) continue;
      const double h = leverage_[static_cast<size_t>(i)];
      for (int64_t j = 0; j < k; ++j) {
        const double y =
            column != nullptr ? column[f] : samples_.Centred(f, members[static_cast<size_t>(j)]);
        const double r = y - solution_[static_cast<size_t>(f * k + j)];
        rss_[static_cast<size_t>(j)] += r * r;
        if (loo) loo_[static_cast<size_t>(j)] += LooTerm(r, h);
      }
    }
    for (int64_t j = 0; j < k; ++j) {
      scores[static_cast<size_t>(j)] = loo ? loo_[static_cast<size_t>(j)] / valid
                                           : GcvScore(rss_[static_cast<size_t>(j)], valid, tr);
    }
    if (output != nullptr) Write(members, *output);
    return true;
  }

 private:
  // The members' smoothed channels, into their columns of `output`.
  void Write(absl::Span<const int64_t> members, FrameMatrix& output) const {
    const int64_t k = static_cast<int64_t>(members.size());
    for (int64_t f = 0; f < samples_.clip().frames; ++f) {
      for (int64_t j = 0; j < k; ++j) {
        const int64_t member = members[static_cast<size_t>(j)];
        output(f, samples_.channels()[static_cast<size_t>(member)]) =
            solution_[static_cast<size_t>(f * k + j)] + samples_.mean(member);
      }
    }
  }

  PatternSamples samples_;
  int order_;
  const std::vector<double> differences_;  // D's row: DifferenceCoefficients(order).
  const int64_t first_, last_;             // The first and the last sampled frame.
  // Scratch: the system of the last lambda (its storage), and vectors.
  std::optional<BandQr> qr_;
  std::vector<double> leverage_, solution_, sample_rhs_, rss_, loo_;
};

}  // namespace

const ParamTable<WhittakerParams>& WhittakerParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<WhittakerParams>(
        "whittaker",
        "Whittaker smoother (Eilers 2003): penalized least squares on the samples, lambda chosen "
        "per channel by GCV or leave-one-out; fills gaps.");
    t->Add(
        "order", [](auto& p) -> auto& { return p.order; },
        ParamSpec()
            .Range(Between(1, kMaxDifferenceOrder))
            .Doc("d, the order of the differences penalized."));
    AddLambdaRows(*t, "The penalty weight (per sample); set to fix it.");
    return t;
  }();
  return *table;
}

absl::Status ValidateWhittakerParams(const WhittakerParams& params) {
  return WhittakerParamTable().Check(params);
}

absl::StatusOr<WhittakerFit> FitWhittaker(const ClipView& clip, const WhittakerParams& params) {
  if (absl::Status s = ValidateWhittakerParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  FrameMatrix output(clip.frames, clip.channels);
  ChannelLambdas chosen(clip.channels);
  // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
  for (auto& entry : ChannelsByGapPattern(clip)) {
    const std::vector<Gap>& pattern = entry.first;
    std::vector<int64_t>& members = entry.second;
    Group group(clip, members, pattern, params.order);
    if (group.valid() <= params.order) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "clip channel %d has %d valid samples: whittaker.order = %d needs at least %d",
          members.front(), group.valid(), params.order, params.order + 1));
    }
    auto solve = [&](double lambda, absl::Span<const int64_t> which, absl::Span<double> scores,
                     double* trace, bool keep) {
      return group.Evaluate(lambda, params.criterion, which, scores, trace,
                            keep ? &output : nullptr);
    };
    if (absl::Status s =
            SolveAtChosenLambda(members, params.lambda, "whittaker.lambda", solve, &chosen);
        !s.ok()) {
      return s;
    }
  }
  return WhittakerFit{std::move(output), std::move(chosen.lambda), std::move(chosen.effective_dof),
                      std::move(chosen.score)};
}

}  // namespace smoothd
