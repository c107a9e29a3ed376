#include "core/penalized/pspline.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "Eigen/Dense"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/linalg/band_ldlt.h"
#include "core/linalg/band_qr.h"
#include "core/linalg/difference_penalty.h"
#include "core/signal/gaps.h"
#include "core/spline/bspline_design.h"

namespace smoothd {
namespace {

// As in whittaker.cc: 16 ulps of the largest diagonal entry; a floor relative to the penalized
// diagonal must stay far below the pivots of the penalty's null space, which are set by the
// data's B^T W B alone, ~1e-12 of it at lambda = 1e12.
constexpr double kPivotFloor = 16 * std::numeric_limits<double>::epsilon();

// The p + 1 uniform B-splines non-zero on a span, at fraction u of it (knots on the integers):
// Piegl & Tiller's A2.2 with knot distances u + j - 1 and j - u.
void UniformBasis(int p, double u, double* out) {
  std::array<double, kMaxBSplineDegree + 1> left{}, right{};
  out[0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[static_cast<size_t>(j)] = u + j - 1;
    right[static_cast<size_t>(j)] = j - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double temp =
          out[r] / (right[static_cast<size_t>(r + 1)] + left[static_cast<size_t>(j - r)]);
      out[r] = saved + right[static_cast<size_t>(r + 1)] * temp;
      saved = left[static_cast<size_t>(j - r)] * temp;
    }
    out[j] = saved;
  }
}

// T with c_clamped = T c_extended (see pspline.h): B_extended = B_clamped T on [start, end].
// T(k, j) = 0 for |k - j| > p (both bases are local); stored by columns, T(k, j) at
// t[j * (2p + 1) + (k - j + p)]. Only the columns of the p extended B-splines that cross each
// end differ from the identity; each span they touch gives them exactly: there both bases are
// p + 1 independent polynomials, so T's block = M_clamped^-1 M_extended from p + 1 points.
class ExtendedToClamped {
 public:
  explicit ExtendedToClamped(const KnotVector& knots)
      : p_(knots.degree()),
        m_(knots.control_points()),
        t_(static_cast<size_t>(m_ * (2 * p_ + 1)), 0.0) {
    const int p = p_;
    const int64_t m = m_;
    for (int64_t j = 0; j < m; ++j) at(j, j) = 1.0;
    const int64_t spans = m - p;
    const double h = (knots.end() - knots.start()) / static_cast<double>(spans);
    auto crosses_an_end = [&](int64_t j) { return j < p || j >= m - p; };
    Eigen::MatrixXd clamped(p + 1, p + 1), extended(p + 1, p + 1);
    std::array<double, kMaxBSplineDegree + 1> values{};
    for (int i = 0; i <= p; ++i) {
      UniformBasis(p, (i + 0.5) / (p + 1), values.data());
      for (int j = 0; j <= p; ++j) extended(i, j) = values[static_cast<size_t>(j)];
    }
    for (int64_t s = 0; s < spans; ++s) {
      if (!(s < p || s + p >= m - p)) continue;  // Touches no crossing column.
      for (int i = 0; i <= p; ++i) {
        const double x = knots.start() + (static_cast<double>(s) + (i + 0.5) / (p + 1)) * h;
        knots.Basis(s + p, x, values.data());
        for (int k = 0; k <= p; ++k) clamped(i, k) = values[static_cast<size_t>(k)];
      }
      const Eigen::MatrixXd block = clamped.partialPivLu().solve(extended);
      for (int j = 0; j <= p; ++j) {
        if (!crosses_an_end(s + j)) continue;
        for (int k = 0; k <= p; ++k) at(s + k, s + j) = block(k, j);
      }
    }
  }

  // c_clamped = T c_extended, for `count` channels (row-major m x count, both).
  void ToClamped(const double* extended, int64_t count, double* clamped) const {
    std::fill_n(clamped, m_ * count, 0.0);
    for (int64_t j = 0; j < m_; ++j) {
      for (int64_t k = std::max<int64_t>(0, j - p_); k <= std::min(m_ - 1, j + p_); ++k) {
        const double t = at(k, j);
        if (t == 0.0) continue;
        for (int64_t c = 0; c < count; ++c) clamped[k * count + c] += t * extended[j * count + c];
      }
    }
  }

  // The extended basis values at a point from the clamped ones: b_ext = T^T b_clamped, both the
  // p + 1 values of functions first .. first + p (the same functions are non-zero in both).
  void ToExtendedRow(int64_t first, const double* clamped, double* extended) const {
    for (int a = 0; a <= p_; ++a) {
      const int64_t j = first + a;
      double sum = 0.0;
      for (int b = 0; b <= p_; ++b) {
        const int64_t k = first + b;
        if (std::abs(k - j) <= p_) sum += at(k, j) * clamped[b];
      }
      extended[a] = sum;
    }
  }

 private:
  double& at(int64_t k, int64_t j) {
    return t_[static_cast<size_t>(j * (2 * p_ + 1) + (k - j + p_))];
  }
  double at(int64_t k, int64_t j) const {
    return t_[static_cast<size_t>(j * (2 * p_ + 1) + (k - j + p_))];
  }

  int p_;
  int64_t m_;
  std::vector<double> t_;
};

// The extended-basis design: frame f's p + 1 values of functions first(f) .. first(f) + p.
struct ExtendedDesign {
  int p = 0;
  int64_t m = 0;
  std::vector<int64_t> first;
  std::vector<double> values;  // frames x (p + 1).
  const double* row(int64_t f) const { return values.data() + f * (p + 1); }
};

ExtendedDesign MakeExtendedDesign(const BSplineDesign& design, const ExtendedToClamped& t) {
  ExtendedDesign out;
  out.p = design.degree();
  out.m = design.control_points();
  const int64_t n = design.frames();
  out.first.resize(static_cast<size_t>(n));
  out.values.resize(static_cast<size_t>(n * (out.p + 1)));
  for (int64_t f = 0; f < n; ++f) {
    out.first[static_cast<size_t>(f)] = design.first(f);
    t.ToExtendedRow(design.first(f), design.row(f), out.values.data() + f * (out.p + 1));
  }
  return out;
}

// The channels of one missing-sample pattern: they share G = B^T W B and its QR.
class Group {
 public:
  // penalty: D_d^T D_d's lower band, half-bandwidth max(p, d), shared by every group.
  Group(const ClipView& clip, const ExtendedDesign& design, std::vector<int64_t> channels,
        const std::vector<Gap>& gaps, int order, const std::vector<double>& penalty)
      : samples_(clip, std::move(channels), gaps),
        design_(design),
        penalty_(penalty),
        order_(order),
        w_(std::max(design.p, order)),
        data_(design.m, design.p, static_cast<int64_t>(samples_.channels().size())) {
    const int p = design.p;
    const int64_t m = design.m, k = static_cast<int64_t>(samples_.channels().size());
    const int64_t stride = w_ + 1;
    const std::vector<double>& weights = samples_.weights();
    gram_.assign(static_cast<size_t>(m * stride), 0.0);
    rhs_.assign(static_cast<size_t>(m * k), 0.0);
    sum_squares_.assign(static_cast<size_t>(k), 0.0);
    std::vector<double> row_rhs(static_cast<size_t>(k));
    // The centred samples (PatternSamples; the B-splines sum to 1, so here too no lambda
    // changes the mean): the residual sum of squares from the normal equations then cancels
    // only the signal's variation, not its offset. G and B^T W y give tr H and GCV's residuals;
    // the data's rows, reduced once to R0 (data_), give the solution (Evaluate).
    for (int64_t f = 0; f < clip.frames; ++f) {
      const double weight = weights[static_cast<size_t>(f)];
      if (weight == 0.0) continue;
      const double* b = design.row(f);
      const int64_t first = design.first[static_cast<size_t>(f)];
      for (int a = 0; a <= p; ++a) {
        double* column = gram_.data() + (first + a) * stride;
        for (int d = 0; a + d <= p; ++d) column[d] += weight * b[a] * b[a + d];
      }
      for (int64_t j = 0; j < k; ++j) {
        const double y = samples_.Centred(f, j);
        sum_squares_[static_cast<size_t>(j)] += weight * y * y;
        for (int a = 0; a <= p; ++a)
          rhs_[static_cast<size_t>((first + a) * k + j)] += weight * b[a] * y;
        row_rhs[static_cast<size_t>(j)] = y;
      }
      data_.AddRow(first, absl::MakeConstSpan(b, static_cast<size_t>(p + 1)), row_rhs.data(),
                   weight);
    }
    rhs_columns_.resize(rhs_.size());
    for (int64_t i = 0; i < m; ++i) {
      for (int64_t j = 0; j < k; ++j)
        rhs_columns_[static_cast<size_t>(j * m + i)] = rhs_[static_cast<size_t>(i * k + j)];
    }
    // The coefficients the samples reach: those of the first sample's span to the last's.
    // Outside them only the penalty acts, and its rows there can be made 0 (each reaches a
    // coefficient of its own beyond), so they are left out of the system and continue the
    // fit's end polynomial of degree d - 1 (as whittaker.cc's frames beyond the samples).
    // Not when d or fewer coefficients are reached: with fewer than d a penalty row reaches
    // past both ends, and with d the whole system is as cheap.
    const int64_t first_frame = samples_.first_valid(), last_frame = samples_.last_valid();
    first_ = 0, last_ = m - 1;
    if (first_frame < clip.frames) {  // Else no sample: refused before any Evaluate.
      first_ = design.first[static_cast<size_t>(first_frame)];
      last_ = design.first[static_cast<size_t>(last_frame)] + p;
      if (last_ - first_ < order) first_ = 0, last_ = m - 1;
    }
  }

  int64_t valid() const { return samples_.valid(); }
  double mean(int64_t member) const { return samples_.mean(member); }

  // Solves min |W^1/2 (y - B c)|^2 + lambda |D c|^2 for members (indices into the pattern's
  // channels) on the reached coefficients, as least squares: R0's rows (the data's) and the
  // penalty's rows lambda^1/2 D, by QR (band_qr.h: the normal equations G + lambda D^T D square
  // the condition number; measured, they bent a line by 0.03 of its 600 at d = 2, lambda = 1e12,
  // and by 20 at d = 4 with 180 missing frames at the end). Criterion values go into scores,
  // tr H into *trace, the extended coefficients of member j into coefficients[i * members + j]
  // when given (m x members). False when the system is numerically singular.
  bool Evaluate(double lambda, LambdaCriterion criterion, absl::Span<const int64_t> members,
                absl::Span<double> scores, double* trace, std::vector<double>* coefficients) {
    const int p = design_.p;
    const int64_t m = design_.m;
    const int w = w_;
    const int64_t stride = w + 1;
    const int64_t k = static_cast<int64_t>(members.size());
    const int64_t all = static_cast<int64_t>(samples_.channels().size());
    const int64_t reached = last_ - first_ + 1;  // Unknowns: coefficients first_ + i.
    double max_diagonal = 0.0;
    for (int64_t j = first_; j <= last_; ++j) {
      max_diagonal = std::max(max_diagonal, gram_[static_cast<size_t>(j * stride)] +
                                                lambda * penalty_[static_cast<size_t>(j * stride)]);
    }
    const double floor = kPivotFloor * max_diagonal;

    // Rows in order of their first column: the penalty's row i (weight lambda), then R0's
    // (weight D0(i)), d + 1 and p + 1 rotations at most: O(m w^2). (R0's rows all first would
    // leave no row of R empty, and each penalty row would be rotated down the whole band.)
    const std::vector<double> differences = DifferenceCoefficients(order_);
    std::vector<double> row_rhs(static_cast<size_t>(k));
    if (qr_.has_value()) {
      qr_->Reset(k);
    } else {
      qr_.emplace(reached, w, k);
    }
    BandQr& qr = *qr_;
    for (int64_t i = 0; i < reached; ++i) {
      if (i + order_ < reached) qr.AddRow(i, differences, nullptr, lambda);
      const int64_t j = first_ + i;
      const double* q = data_.rhs_row(j);
      for (int64_t c = 0; c < k; ++c)
        row_rhs[static_cast<size_t>(c)] = q[members[static_cast<size_t>(c)]];
      qr.AddRow(i,
                absl::MakeConstSpan(data_.u_row(j),
                                    static_cast<size_t>(std::min<int64_t>(p, last_ - j) + 1)),
                row_rhs.data(), data_.pivot(j));
    }
    const std::optional<BandLdlt> factor = qr.Ldlt(floor);
    if (!factor.has_value()) return false;
    // tr(A^-1 G) = sum_ij Z(i, j) G(j, i): G lies within A's band, so Z's band suffices (and
    // within the reached coefficients: G is 0 outside them).
    const std::vector<double> z = factor->InverseBand();
    double tr = 0.0;
    for (size_t i = 0; i < z.size(); ++i) {
      tr += (i % static_cast<size_t>(stride) == 0 ? 1.0 : 2.0) * z[i] *
            gram_[static_cast<size_t>(first_ * stride) + i];
    }
    *trace = tr;

    // The members' coefficients, m x k: solved where reached, the end polynomials beyond.
    std::vector<double> c(static_cast<size_t>(m * k));
    qr.Solve(floor, c.data() + first_ * k);
    ContinueEnds(order_, first_, last_, k, absl::MakeSpan(c));
    const bool everyone = k == all;  // members = 0 .. all - 1, in order (the grid).
    auto rhs = [&](int64_t i, int64_t j) {
      return everyone ? rhs_[static_cast<size_t>(i * all + j)]
                      : rhs_columns_[static_cast<size_t>(members[static_cast<size_t>(j)] * m + i)];
    };

    const double valid = static_cast<double>(samples_.valid());
    if (criterion == LambdaCriterion::kGcv) {
      // |y - B c|^2 = y^T W y - 2 c^T r + c^T G c, row by row of the band, every member.
      cross_.assign(static_cast<size_t>(k), 0.0);
      quadratic_.assign(static_cast<size_t>(k), 0.0);
      for (int64_t i = 0; i < m; ++i) {
        const double* g = gram_.data() + i * stride;
        const double* ci = c.data() + i * k;
        for (int64_t j = 0; j < k; ++j) {
          double q = g[0] * ci[j];
          for (int d = 1; d <= p && i + d < m; ++d) q += 2.0 * g[d] * ci[d * k + j];
          quadratic_[static_cast<size_t>(j)] += ci[j] * q;
          cross_[static_cast<size_t>(j)] += ci[j] * rhs(i, j);
        }
      }
      for (int64_t j = 0; j < k; ++j) {
        const int64_t member = members[static_cast<size_t>(j)];
        const double rss = std::max(0.0, sum_squares_[static_cast<size_t>(member)] -
                                             2.0 * cross_[static_cast<size_t>(j)] +
                                             quadratic_[static_cast<size_t>(j)]);
        scores[static_cast<size_t>(j)] = GcvScore(rss, valid, tr);
      }
    } else {
      // h_ff = b_f^T Z b_f over the p + 1 functions of frame f (within Z's band, w >= p).
      std::fill(scores.begin(), scores.end(), 0.0);
      const double* column = k == 1 ? samples_.Column(members[0]) : nullptr;
      const std::vector<double>& weights = samples_.weights();
      for (int64_t f = 0; f < samples_.clip().frames; ++f) {
        if (weights[static_cast<size_t>(f)] == 0.0) continue;
        const double* b = design_.row(f);
        const int64_t first = design_.first[static_cast<size_t>(f)];
        double h = 0.0;
        for (int a = 0; a <= p; ++a) {
          const double* z_column = z.data() + (first + a - first_) * stride;
          h += b[a] * b[a] * z_column[0];
          for (int d = 1; a + d <= p; ++d) h += 2.0 * b[a] * b[a + d] * z_column[d];
        }
        const double* cf = c.data() + first * k;
        for (int64_t j = 0; j < k; ++j) {
          const int64_t member = members[static_cast<size_t>(j)];
          double fitted = 0.0;
          for (int a = 0; a <= p; ++a) fitted += b[a] * cf[a * k + j];
          const double y = column != nullptr ? column[f] : samples_.Centred(f, member);
          scores[static_cast<size_t>(j)] += LooTerm(y - fitted, h);
        }
      }
      for (double& s : scores) s /= valid;
    }
    if (coefficients != nullptr) *coefficients = std::move(c);
    return true;
  }

 private:
  PatternSamples samples_;
  const ExtendedDesign& design_;
  const std::vector<double>& penalty_;
  int order_;                        // d.
  int w_;                            // The system's half-bandwidth, max(p, d).
  BandQr data_;                      // W^1/2 B and W^1/2 (y - mean), every channel, as R0.
  int64_t first_ = 0, last_ = 0;     // The coefficients the samples reach.
  std::optional<BandQr> qr_;         // Scratch: the system of the last lambda (its storage).
  std::vector<double> gram_;         // G, lower band of half-bandwidth w_ (p used).
  std::vector<double> rhs_;          // B^T W (y - mean), m x channels (row-major).
  std::vector<double> rhs_columns_;  // The same, channels x m.
  std::vector<double> sum_squares_;  // (y - mean)^T W (y - mean), per channel.
  // Scratch.
  std::vector<double> cross_, quadratic_;
};

}  // namespace

const ParamTable<PSplineParams>& PSplineParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<PSplineParams>(
        "pspline",
        "P-spline (Eilers & Marx 1996): many knots and a difference penalty on the control "
        "points, lambda chosen per channel by GCV or leave-one-out; fills gaps.");
    t->Add(
        "degree", [](auto& p) -> auto& { return p.degree; }, SplineDegreeSpec());
    t->Add(
        "control_points", [](auto& p) -> auto& { return p.control_points; },
        ParamSpec()
            .Range(AtLeast(0))
            .Doc("Control points m; 0 for the default rule.")
            .Limits("0, or degree + 1 to the clip's frames")
            .Default(absl::StrCat(PSplineParams::kDefaultKnotsPerSecond,
                                  " knot spans a second + degree")));
    t->Add(
        "penalty_order", [](auto& p) -> auto& { return p.penalty_order; },
        ParamSpec()
            .Range(Between(1, kMaxDifferenceOrder))
            .Doc("d, the order of the differences penalized."));
    AddLambdaRows(*t, "The penalty weight; set to fix it.");
    t->Add(
        "derivatives", [](auto& p) -> auto& { return p.derivatives; }, CurveDerivativesSpec());
    return t;
  }();
  return *table;
}

absl::Status ValidatePSplineParams(const PSplineParams& params) {
  if (absl::Status s = PSplineParamTable().Check(params); !s.ok()) return s;
  if (params.control_points != 0 && params.control_points < params.degree + 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "pspline.control_points = %d is below degree + 1 = %d (0 chooses the default)",
        params.control_points, params.degree + 1));
  }
  return absl::OkStatus();
}

int64_t DefaultPSplineControlPoints(int degree, int64_t frames, double frame_rate) {
  const double duration = FrameTime(frames - 1, frame_rate);
  const double spans = std::ceil(duration * PSplineParams::kDefaultKnotsPerSecond);
  // Compared as doubles: a long clip at a low rate cannot overflow the conversion.
  const double m = std::min(spans + degree, static_cast<double>(frames));
  return std::max<int64_t>(degree + 1, static_cast<int64_t>(m));
}

absl::StatusOr<PSplineFit> FitPSpline(const ClipView& clip, const PSplineParams& params) {
  if (absl::Status s = ValidatePSplineParams(params); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  const int p = params.degree;
  if (clip.frames < p + 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "clip.frames = %d: a degree-%d P-spline needs at least degree + 1 = %d frames", clip.frames,
        p, p + 1));
  }
  const int64_t m = params.control_points == 0
                        ? DefaultPSplineControlPoints(p, clip.frames, clip.frame_rate)
                        : params.control_points;
  if (m > clip.frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "pspline.control_points = %d exceeds the clip's %d frames", m, clip.frames));
  }
  KnotVector knots =
      KnotVector::ClampedUniform(p, m, 0.0, FrameTime(clip.frames - 1, clip.frame_rate));
  const ExtendedToClamped transform(knots);
  const ExtendedDesign design =
      MakeExtendedDesign(BSplineDesign(knots, clip.frames, clip.frame_rate), transform);

  ChannelLambdas chosen(clip.channels);
  std::vector<double> extended(static_cast<size_t>(m * clip.channels));  // m x channels.
  const int w = std::max(p, params.penalty_order);
  std::vector<double> penalty(static_cast<size_t>(m * (w + 1)), 0.0);
  AddDifferencePenalty(penalty, m, w, params.penalty_order, 1.0);
  // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
  for (auto& entry : ChannelsByGapPattern(clip)) {
    const std::vector<Gap>& pattern = entry.first;
    std::vector<int64_t>& members = entry.second;
    Group group(clip, design, members, pattern, params.penalty_order, penalty);
    if (group.valid() <= params.penalty_order) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "clip channel %d has %d valid samples: pspline.penalty_order = %d needs at least %d",
          members.front(), group.valid(), params.penalty_order, params.penalty_order + 1));
    }
    // Kept: the members' extended coefficients, m x which.size(), into the clip-wide matrix
    // (plus each member's mean).
    auto solve = [&](double lambda, absl::Span<const int64_t> which, absl::Span<double> scores,
                     double* trace, bool keep) {
      std::vector<double> c;
      if (!group.Evaluate(lambda, params.criterion, which, scores, trace, keep ? &c : nullptr)) {
        return false;
      }
      if (keep) {
        const int64_t count = static_cast<int64_t>(which.size());
        for (int64_t from = 0; from < count; ++from) {
          const int64_t j = which[static_cast<size_t>(from)];
          const int64_t channel = members[static_cast<size_t>(j)];
          for (int64_t i = 0; i < m; ++i) {
            extended[static_cast<size_t>(i * clip.channels + channel)] =
                c[static_cast<size_t>(i * count + from)] + group.mean(j);
          }
        }
      }
      return true;
    };
    if (absl::Status s =
            SolveAtChosenLambda(members, params.lambda, "pspline.lambda", solve, &chosen);
        !s.ok()) {
      return s;
    }
  }
  FrameMatrix coefficients(m, clip.channels);
  transform.ToClamped(extended.data(), clip.channels, coefficients.data());
  return PSplineFit{BSplineCurve(std::move(knots), std::move(coefficients)),
                    std::move(chosen.lambda), std::move(chosen.effective_dof),
                    std::move(chosen.score), m};
}

}  // namespace smoothd
