#include "core/spline/bspline_robust.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/linalg/band_ldlt.h"
#include "core/spline/bspline_design.h"
#include "core/spline/bspline_fit.h"

namespace smoothd {
namespace {

constexpr double kMadToSigma = 1.4826;  // 1 / Phi^-1(3/4): the MAD of N(0, 1) is 0.6745.
constexpr double kScaleFloor = 1e-12;   // Times max|y|: see the header's "Scale 0".

// The median of v (reordered): the mean of the two middle values when the count is even.
double Median(std::vector<double>& v) {
  const size_t n = v.size();
  const size_t half = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half), v.end());
  const double upper = v[half];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half));
  return 0.5 * (lower + upper);
}

// One channel's IRLS, on the design shared by all channels.
class ChannelIrls {
 public:
  ChannelIrls(const BSplineDesign& design, std::vector<double> y, const BSplineParams& params,
              std::vector<Gap> gaps, double frame_rate)
      : design_(design),
        y_(std::move(y)),
        params_(params),
        gaps_(std::move(gaps)),
        frame_rate_(frame_rate) {
    valid_.resize(y_.size());
    for (size_t f = 0; f < y_.size(); ++f) {
      valid_[f] = std::isnan(y_[f]) ? 0.0 : 1.0;
      if (valid_[f] != 0.0) max_abs_ = std::max(max_abs_, std::abs(y_[f]));
    }
  }

  struct Stage {
    std::vector<double> coefficients;
    std::vector<double> weights;  // The weights the coefficients were fitted with.
    bool regularized = false;
    int iterations = 0;
    bool converged = false;
  };

  // The LS start: FitBSpline's coefficients, with the missing-sample weights.
  Stage Start(std::vector<double> coefficients, bool regularized) const {
    return Stage{std::move(coefficients), valid_, regularized, 0, false};
  }

  absl::StatusOr<Stage> Run(Stage stage, RobustLoss loss, double tuning, int max_iterations,
                            double tolerance) const {
    stage.converged = false;
    std::vector<double> weights(y_.size());
    for (int solves = 0;; ++solves) {
      const std::vector<double> residuals = Residuals(stage.coefficients);
      const double scale = Scale(residuals);
      const double floor = kScaleFloor * max_abs_;
      double largest = 0.0;
      for (size_t f = 0; f < residuals.size(); ++f) {
        if (valid_[f] != 0.0) largest = std::max(largest, std::abs(residuals[f]));
      }
      if (largest <= floor) {  // An exact fit: nothing to reweight.
        stage.converged = true;
        return stage;
      }
      const double unit = tuning * std::max(scale, floor);
      for (size_t f = 0; f < residuals.size(); ++f) {
        weights[f] = valid_[f] != 0.0 ? Weight(loss, residuals[f] / unit) : 0.0;
      }
      if (weights == stage.weights) {  // A fixed point: the same fit again.
        stage.converged = true;
        return stage;
      }
      if (solves == max_iterations) return stage;
      bool regularized = false;
      std::optional<std::vector<double>> next = Solve(weights, regularized);
      if (!next.has_value()) {
        return absl::InternalError(
            "bspline_robust: the penalized weighted normal matrix is singular");
      }
      double change = 0.0, size = 0.0;
      for (size_t i = 0; i < next->size(); ++i) {
        change = std::max(change, std::abs((*next)[i] - stage.coefficients[i]));
        size = std::max(size, std::abs((*next)[i]));
      }
      stage.coefficients = *std::move(next);
      stage.weights = weights;
      stage.regularized = regularized;
      ++stage.iterations;
      if (change <= tolerance * size) {
        stage.converged = true;
        return stage;
      }
    }
  }

  // y - C(t) at every frame (NaN at the missing samples).
  std::vector<double> Residuals(const std::vector<double>& coefficients) const {
    std::vector<double> r = design_.Evaluate(coefficients);
    for (size_t f = 0; f < r.size(); ++f) r[f] = y_[f] - r[f];
    return r;
  }

  // 1.4826 median|r - median(r)| over the valid samples.
  double Scale(const std::vector<double>& residuals) const {
    std::vector<double> v;
    v.reserve(residuals.size());
    for (size_t f = 0; f < residuals.size(); ++f) {
      if (valid_[f] != 0.0) v.push_back(residuals[f]);
    }
    const double center = Median(v);
    for (double& x : v) x = std::abs(x - center);
    return kMadToSigma * Median(v);
  }

  double floor() const { return kScaleFloor * max_abs_; }
  const std::vector<double>& valid() const { return valid_; }

  static double Weight(RobustLoss loss, double u) {
    const double a = std::abs(u);
    if (loss == RobustLoss::kHuber) return a <= 1.0 ? 1.0 : 1.0 / a;
    if (a >= 1.0) return 0.0;
    const double v = 1.0 - a * a;
    return v * v;
  }

 private:
  // The weighted fit; with FitBSpline's gap penalty where the weights leave it singular or a
  // basis function barely supported.
  std::optional<std::vector<double>> Solve(const std::vector<double>& weights,
                                           bool& regularized) const {
    const int p = design_.degree();
    const int64_t m = design_.control_points();
    std::vector<double> diagonal(static_cast<size_t>(m), 0.0);
    for (int64_t f = 0; f < design_.frames(); ++f) {
      const double w = weights[static_cast<size_t>(f)];
      if (w == 0.0) continue;
      const double* b = design_.row(f);
      double* d = diagonal.data() + design_.first(f);
      for (int a = 0; a <= p; ++a) d[a] += w * b[a] * b[a];
    }
    const auto [low, high] = std::minmax_element(diagonal.begin(), diagonal.end());
    regularized = false;
    if (!GapsLeaveAKnotSpanEmpty(design_.knots(), design_.frames(), frame_rate_, gaps_) &&
        *low >= BSplineParams::kWeakSupport * *high) {
      std::optional<PenalizedSolution> plain = SolvePenalized(design_, weights, y_, 2, 0.0, false);
      if (plain.has_value()) return std::move(plain->coefficients);
    }
    regularized = true;
    // Frames the weights reject are not gaps: without a missing sample, the old floor alone.
    if (gaps_.empty()) {
      std::optional<PenalizedSolution> penalized =
          SolvePenalized(design_, weights, y_, 2, params_.gap_penalty * *high, false);
      if (!penalized.has_value()) return std::nullopt;
      return std::move(penalized->coefficients);
    }
    const GapPenalty penalty =
        GapPenaltyBand(design_.knots(), design_.frames(), frame_rate_, gaps_, params_, *high);
    std::vector<double> system = design_.Gram(weights, penalty.bandwidth);
    for (size_t i = 0; i < system.size(); ++i) system[i] += penalty.band[i];
    std::optional<BandLdlt> solver = BandLdlt::Factor(
        std::move(system), m, penalty.bandwidth, BSplineParams::kSingularPivot * penalty.lambda);
    if (!solver.has_value()) return std::nullopt;
    std::vector<double> coefficients = design_.Rhs(weights, y_);
    solver->Solve(coefficients.data(), 1);
    return coefficients;
  }

  const BSplineDesign& design_;
  std::vector<double> y_;
  std::vector<double> valid_;  // 1 for a valid sample, 0 for a missing one.
  BSplineParams params_;
  std::vector<Gap> gaps_;
  double frame_rate_;
  double max_abs_ = 0.0;
};

}  // namespace

const ParamTable<RobustParams>& RobustParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<RobustParams>(
        "robust", "Iteratively reweighted least squares that ignores spikes.");
    t->Add(
        "loss", [](auto& p) -> auto& { return p.loss; },
        ParamSpec()
            .Choices({"huber", "tukey"})
            .Doc("When robust is set: iteratively reweighted least squares that ignores "
                 "spikes."));
    t->Add(
        "tuning", [](auto& p) -> auto& { return p.tuning; },
        ParamSpec()
            .Range(AtLeast(0.0))
            .Doc("In units of the residuals' robust scale (1.4826 MAD); 0: the loss's "
                 "95 %-efficiency constant.")
            .Default(absl::StrCat(RobustParams::kHuberTuning, " (Huber), ",
                                  RobustParams::kTukeyTuning, " (Tukey)")));
    t->Add(
        "max_iterations", [](auto& p) -> auto& { return p.max_iterations; },
        ParamSpec()
            .Range(Between(1, RobustParams::kMaxIterations))
            .Doc("Reweighting passes at most, per stage (Tukey starts from Huber)."));
    return t;
  }();
  return *table;
}

absl::Status ValidateRobustParams(const RobustParams& params) {
  if (absl::Status s = RobustParamTable().Check(params); !s.ok()) return s;
  if (!(params.tolerance > 0.0 && params.tolerance < 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("robust.tolerance = %g: must be above 0 and below 1", params.tolerance));
  }
  return absl::OkStatus();
}

absl::StatusOr<BSplineRobustFit> FitBSplineRobust(const ClipView& clip, const BSplineParams& params,
                                                  const RobustParams& robust) {
  if (absl::Status s = ValidateRobustParams(robust); !s.ok()) return s;
  // FitBSpline checks the B-spline parameters and the clip.
  absl::StatusOr<BSplineFit> ls = FitBSpline(clip, params);
  if (!ls.ok()) return ls.status();
  const BSplineDesign design(ls->curve.knots(), clip.frames, clip.frame_rate);
  const int64_t m = params.control_points;
  const double tuning = robust.EffectiveTuning();

  BSplineRobustFit out;
  for (int64_t c = 0; c < clip.channels; ++c) {
    std::vector<double> y(static_cast<size_t>(clip.frames));
    for (int64_t f = 0; f < clip.frames; ++f) y[static_cast<size_t>(f)] = clip.at(f, c);
    const ChannelIrls irls(design, std::move(y), params, ls->gaps[static_cast<size_t>(c)],
                           clip.frame_rate);
    std::vector<double> start(static_cast<size_t>(m));
    for (int64_t i = 0; i < m; ++i) start[static_cast<size_t>(i)] = ls->curve.coefficients()(i, c);
    absl::StatusOr<ChannelIrls::Stage> stage = irls.Run(
        irls.Start(std::move(start), ls->regularized[static_cast<size_t>(c)]), RobustLoss::kHuber,
        robust.loss == RobustLoss::kHuber ? tuning : RobustParams::kHuberTuning,
        robust.max_iterations, robust.tolerance);
    if (stage.ok() && robust.loss == RobustLoss::kTukey) {
      const int huber_iterations = stage->iterations;
      stage->iterations = 0;
      stage = irls.Run(*std::move(stage), RobustLoss::kTukey, tuning, robust.max_iterations,
                       robust.tolerance);
      if (stage.ok()) stage->iterations += huber_iterations;
    }
    if (!stage.ok()) {
      return absl::Status(stage.status().code(),
                          absl::StrFormat("%s (channel %d)", stage.status().message(), c));
    }

    // The final fit's scale, outliers and residual RMS.
    const std::vector<double> residuals = irls.Residuals(stage->coefficients);
    RobustChoice choice;
    choice.iterations = stage->iterations;
    choice.converged = stage->converged;
    choice.scale = irls.Scale(residuals);
    const double unit = tuning * std::max(choice.scale, irls.floor());
    double sum_squares = 0.0;
    int64_t valid = 0;
    for (size_t f = 0; f < residuals.size(); ++f) {
      if (irls.valid()[f] == 0.0) continue;
      ++valid;
      sum_squares += residuals[f] * residuals[f];
      if (unit == 0.0) continue;  // An exact fit of y = 0: no outlier.
      const double w = ChannelIrls::Weight(robust.loss, residuals[f] / unit);
      if (robust.loss == RobustLoss::kHuber ? w < 0.5 : w == 0.0) ++choice.outliers;
    }
    FrameMatrix coefficients(m, 1);
    for (int64_t i = 0; i < m; ++i)
      coefficients(i, 0) = stage->coefficients[static_cast<size_t>(i)];
    out.channels.push_back(ChannelSpline{BSplineCurve(ls->curve.knots(), std::move(coefficients)),
                                         m, stage->regularized, ls->gaps[static_cast<size_t>(c)],
                                         std::sqrt(sum_squares / static_cast<double>(valid))});
    out.robust.push_back(choice);
  }
  return out;
}

}  // namespace smoothd
