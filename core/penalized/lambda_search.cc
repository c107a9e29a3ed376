#include "core/penalized/lambda_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Finite(double score) { return std::isnan(score) ? kInf : score; }

// log10_min, log10_min + step, ..., log10_max (the last step may be shorter).
std::vector<double> LogGrid(double log10_min, double log10_max) {
  const double span = log10_max - log10_min;
  const int64_t steps = static_cast<int64_t>(std::ceil(span / kLambdaGridStep - 1e-9));
  std::vector<double> grid;
  for (int64_t k = 0; k < steps; ++k)
    grid.push_back(log10_min + static_cast<double>(k) * kLambdaGridStep);
  grid.push_back(log10_max);
  return grid;
}

// Score `a` beats `b` at x_a vs x_b: lower, or equal at a larger lambda.
bool Better(double score_a, double x_a, double score_b, double x_b) {
  return score_a < score_b || (score_a == score_b && x_a > x_b);
}

// Brent's localmin (Brent 1973, ch. 5, the ALGOL procedure; netlib fmin) on [a, b], started
// from the known point (x, fx) instead of a golden-section point: the grid's best point, so
// the result is never worse than it. Ties are resolved as Better() does.
LambdaChoice Refine(absl::FunctionRef<double(double)> f, double a, double b, double x, double fx) {
  const double golden = 0.5 * (3.0 - std::sqrt(5.0));
  const double eps = std::sqrt(std::numeric_limits<double>::epsilon());
  double v = x, w = x, fv = fx, fw = fx;
  double d = 0.0, e = 0.0;
  for (int iteration = 0; iteration < 100; ++iteration) {
    const double xm = 0.5 * (a + b);
    const double tol1 = eps * std::abs(x) + kLambdaTolerance / 3.0;
    const double tol2 = 2.0 * tol1;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden_step = true;
    if (std::abs(e) > tol1) {  // Try a parabola through x, w, v.
      double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      r = e;
      e = d;
      if (std::abs(p) < std::abs(0.5 * q * r) && p > q * (a - x) && p < q * (b - x) &&
          std::isfinite(p / q)) {
        d = p / q;
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = xm >= x ? tol1 : -tol1;
        golden_step = false;
      }
    }
    if (golden_step) {
      e = x >= xm ? a - x : b - x;
      d = golden * e;
    }
    const double u = x + (std::abs(d) >= tol1 ? d : (d > 0.0 ? tol1 : -tol1));
    const double fu = Finite(f(std::pow(10.0, u)));
    if (Better(fu, u, fx, x)) {
      if (u >= x) {
        a = x;
      } else {
        b = x;
      }
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = u;
      fx = fu;
    } else {
      if (u < x) {
        a = u;
      } else {
        b = u;
      }
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = u;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u;
        fv = fu;
      }
    }
  }
  return LambdaChoice{std::pow(10.0, x), fx};
}

}  // namespace

absl::string_view CriterionName(LambdaCriterion criterion) {
  switch (criterion) {
    case LambdaCriterion::kGcv:
      return "gcv";
    case LambdaCriterion::kLeaveOneOut:
      return "loo";
  }
  return "unknown";
}

absl::Status ValidateCriterion(LambdaCriterion criterion, absl::string_view field) {
  if (criterion != LambdaCriterion::kGcv && criterion != LambdaCriterion::kLeaveOneOut) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s = %d: must be gcv (%d) or loo (%d)", field, static_cast<int>(criterion),
        static_cast<int>(LambdaCriterion::kGcv), static_cast<int>(LambdaCriterion::kLeaveOneOut)));
  }
  return absl::OkStatus();
}

double GcvScore(double rss, double valid, double trace) {
  const double residual_dof = valid - trace;
  if (!(residual_dof > 1e-9 * valid)) return kInf;
  return valid * rss / (residual_dof * residual_dof);
}

double LooTerm(double residual, double leverage) {
  const double complement = 1.0 - leverage;
  if (!(complement > 1e-10)) return kInf;
  const double r = residual / complement;
  return r * r;
}

std::vector<LambdaChoice> MinimizeOverLogLambdaShared(
    int64_t count,
    absl::FunctionRef<void(double, absl::Span<const int64_t>, absl::Span<double>)> scores,
    double log10_min, double log10_max) {
  const std::vector<double> grid = LogGrid(log10_min, log10_max);
  const size_t k = grid.size();
  const size_t problems = static_cast<size_t>(count);
  std::vector<int64_t> all(problems);
  for (size_t i = 0; i < problems; ++i) all[i] = static_cast<int64_t>(i);
  std::vector<double> table(k * problems);  // table[g * problems + i].
  for (size_t g = 0; g < k; ++g) {
    scores(std::pow(10.0, grid[g]), all, absl::MakeSpan(table.data() + g * problems, problems));
  }
  std::vector<LambdaChoice> out(problems);
  std::vector<double> one(1);
  for (size_t i = 0; i < problems; ++i) {
    size_t best = 0;
    for (size_t g = 1; g < k; ++g) {
      if (!Better(Finite(table[best * problems + i]), grid[best], Finite(table[g * problems + i]),
                  grid[g])) {
        best = g;
      }
    }
    const double best_score = Finite(table[best * problems + i]);
    if (k == 1) {
      out[i] = LambdaChoice{std::pow(10.0, grid[0]), best_score};
      continue;
    }
    const int64_t member = static_cast<int64_t>(i);
    auto single = [&](double lambda) {
      scores(lambda, absl::MakeConstSpan(&member, 1), absl::MakeSpan(one));
      return one[0];
    };
    out[i] = Refine(single, grid[best == 0 ? 0 : best - 1], grid[std::min(best + 1, k - 1)],
                    grid[best], best_score);
  }
  return out;
}

LambdaChoice MinimizeOverLogLambda(absl::FunctionRef<double(double)> score, double log10_min,
                                   double log10_max) {
  return MinimizeOverLogLambdaShared(
      1,
      [&](double lambda, absl::Span<const int64_t>, absl::Span<double> out) {
        out[0] = score(lambda);
      },
      log10_min, log10_max)[0];
}

PatternSamples::PatternSamples(const ClipView& clip, std::vector<int64_t> channels,
                               const std::vector<Gap>& gaps)
    : clip_(clip),
      channels_(std::move(channels)),
      weights_(static_cast<size_t>(clip.frames), 1.0),
      valid_(clip.frames),
      means_(channels_.size(), 0.0) {
  for (const Gap& gap : gaps) {
    std::fill_n(weights_.begin() + gap.first, gap.count, 0.0);
    valid_ -= gap.count;
  }
  const auto sampled = [](double w) { return w != 0.0; };
  first_valid_ = std::find_if(weights_.begin(), weights_.end(), sampled) - weights_.begin();
  last_valid_ = static_cast<int64_t>(weights_.rend() -
                                     std::find_if(weights_.rbegin(), weights_.rend(), sampled)) -
                1;
  for (size_t j = 0; j < channels_.size(); ++j) {
    double sum = 0.0;
    for (int64_t f = 0; f < clip.frames; ++f) {
      if (weights_[static_cast<size_t>(f)] > 0.0) sum += clip.at(f, channels_[j]);
    }
    means_[j] = sum / static_cast<double>(valid_);
  }
}

const double* PatternSamples::Column(int64_t member) {
  if (cached_ != member) {
    column_.resize(static_cast<size_t>(clip_.frames));
    for (int64_t f = 0; f < clip_.frames; ++f) column_[static_cast<size_t>(f)] = Centred(f, member);
    cached_ = member;
  }
  return column_.data();
}

absl::Status SolveAtChosenLambda(absl::Span<const int64_t> channels,
                                 std::optional<double> fixed_lambda, absl::string_view lambda_field,
                                 PatternSolve solve, ChannelLambdas* out) {
  auto singular = [&](double lambda, int64_t channel) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s = %g: the system of channel %d is numerically singular (lambda too small for its "
        "gaps)",
        lambda_field, lambda, channel));
  };
  auto record = [&](int64_t j, double lambda, double trace, double score) {
    const size_t c = static_cast<size_t>(channels[static_cast<size_t>(j)]);
    out->lambda[c] = lambda;
    out->effective_dof[c] = trace;
    out->score[c] = score;
  };
  const int64_t k = static_cast<int64_t>(channels.size());
  double trace = 0.0;
  if (fixed_lambda.has_value()) {
    std::vector<int64_t> all(static_cast<size_t>(k));
    for (int64_t j = 0; j < k; ++j) all[static_cast<size_t>(j)] = j;
    std::vector<double> scores(static_cast<size_t>(k));
    if (!solve(*fixed_lambda, all, absl::MakeSpan(scores), &trace, true)) {
      return singular(*fixed_lambda, channels.front());
    }
    for (int64_t j = 0; j < k; ++j) record(j, *fixed_lambda, trace, scores[static_cast<size_t>(j)]);
    return absl::OkStatus();
  }
  const std::vector<LambdaChoice> choices = MinimizeOverLogLambdaShared(
      k,
      [&](double lambda, absl::Span<const int64_t> which, absl::Span<double> scores) {
        double unused;
        if (!solve(lambda, which, scores, &unused, false)) {
          std::fill(scores.begin(), scores.end(), kInf);
        }
      },
      std::log10(kMinLambda), std::log10(kMaxLambda));
  for (int64_t j = 0; j < k; ++j) {
    const double lambda = choices[static_cast<size_t>(j)].lambda;
    double score = 0.0;
    if (!solve(lambda, absl::MakeConstSpan(&j, 1), absl::MakeSpan(&score, 1), &trace, true)) {
      return singular(lambda, channels[static_cast<size_t>(j)]);
    }
    record(j, lambda, trace, score);
  }
  return absl::OkStatus();
}

}  // namespace smoothd
