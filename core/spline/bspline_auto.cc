#include "core/spline/bspline_auto.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/signal/metrics.h"
#include "core/spline/bspline_basis.h"

namespace smoothd {
namespace {

// The GCV search's geometric steps: ratio 2^(1 / (2 4^k)), k = 0 (the grid, sqrt(2)) to
// kRefineStages (2^(1/32), 2.2 %: finer is below GCV's jitter, and a third stage costs a
// third more fits). Stage k >= 1 evaluates the lattice lowest x ratio^i within one
// stage-(k - 1) step of the best m so far: candidates on a lattice shared by all channels are
// what lets channels share the refinement's fits too.
constexpr int kRefineStages = 2;
// Residuals below this fraction of max|y| are rounding: the fit is exact (see the header).
constexpr double kExactFitRelative = 1e-12;
// Frames evaluated at a time when scoring a candidate: bounds the memory to this many rows.
constexpr int64_t kEvaluateChunk = 4096;

// What one candidate m gives one channel.
struct Candidate {
  double gcv = 0.0;
  double pct_sm1 = 0.0;
  double rss = 0.0;
  bool regularized = false;
};

struct ChannelStats {
  int64_t valid = 0;
  double sm1_before = 0.0;          // Eq. 9 over the pairs of valid samples.
  double max_abs = 0.0;             // Over the valid samples.
  int64_t lowest = 0, highest = 0;  // The m searched.
};

// One channel's search: asks for the m it needs next (nullopt when done) and is told each
// one's candidate. Next() only returns an m it has not been told; everything it decides
// depends on the candidates told so far.
class Search {
 public:
  virtual ~Search() = default;
  virtual std::optional<int64_t> Next() = 0;
  virtual int64_t best() const = 0;
  virtual bool in_band() const { return false; }

  void Report(int64_t m, const Candidate& candidate) { known_[m] = candidate; }
  const Candidate& at(int64_t m) const { return known_.at(m); }
  bool known(int64_t m) const { return known_.contains(m); }
  int64_t evaluated() const { return static_cast<int64_t>(known_.size()); }

 protected:
  std::map<int64_t, Candidate> known_;
};

double LatticeRatio(int stage) { return std::exp2(1.0 / (2.0 * std::pow(4.0, stage))); }

class GcvSearch final : public Search {
 public:
  GcvSearch(int64_t lowest, int64_t highest) : lowest_(lowest), highest_(highest) {
    const double r = LatticeRatio(0);
    for (int64_t m = lowest; m < highest;) {
      candidates_.push_back(m);
      m = std::max(m + 1, static_cast<int64_t>(std::llround(static_cast<double>(m) * r)));
    }
    candidates_.push_back(highest);
  }

  std::optional<int64_t> Next() override {
    for (;;) {
      for (int64_t m : candidates_) {
        if (!known(m)) return m;
      }
      if (last_stage_ || stage_ == kRefineStages) return std::nullopt;
      ++stage_;
      // Within one step of the previous lattice around the best so far.
      const double b = static_cast<double>(best());
      const double previous = LatticeRatio(stage_ - 1), r = LatticeRatio(stage_);
      const int64_t from =
          std::max<int64_t>(lowest_, static_cast<int64_t>(std::floor(b / previous)));
      const int64_t to = std::min<int64_t>(highest_, static_cast<int64_t>(std::ceil(b * previous)));
      candidates_.clear();
      if ((r - 1.0) * b < 1.0) {  // The lattice is denser than the integers here: all of them.
        for (int64_t m = from; m <= to; ++m) candidates_.push_back(m);
        last_stage_ = true;
        continue;
      }
      const double base = static_cast<double>(lowest_), log_r = std::log(r);
      const int64_t first = static_cast<int64_t>(
          std::ceil(std::log(static_cast<double>(from) / base) / log_r - 1e-9));
      const int64_t last =
          static_cast<int64_t>(std::floor(std::log(static_cast<double>(to) / base) / log_r + 1e-9));
      for (int64_t i = first; i <= last; ++i) {
        const int64_t m = std::llround(base * std::pow(r, static_cast<double>(i)));
        if (m >= from && m <= to) candidates_.push_back(m);
      }
    }
  }

  int64_t best() const override {
    int64_t best = known_.begin()->first;
    for (const auto& [m, candidate] : known_) {
      if (Better(m, best)) best = m;
    }
    return best;
  }

 private:
  // A lower GCV, or the same and fewer control points.
  bool Better(int64_t m, int64_t than) const {
    const double x = at(m).gcv, y = at(than).gcv;
    return x < y || (x == y && m < than);
  }

  int64_t lowest_, highest_;
  std::vector<int64_t> candidates_;  // This stage's.
  int stage_ = 0;
  bool last_stage_ = false;
};

class BandSearch final : public Search {
 public:
  BandSearch(int64_t lowest, int64_t highest, double min_pct, double max_pct)
      : a_(lowest),
        c_(highest),
        lowest_(lowest),
        highest_(highest),
        min_pct_(min_pct),
        max_pct_(max_pct) {}

  std::optional<int64_t> Next() override {
    for (;;) {
      if (accepted_.has_value()) return std::nullopt;
      if (scanning_) {
        // %SM1 is not monotonic in m on every channel (a jagged one can fall below the band
        // and come back): a lattice over the whole range, until some m is inside.
        if (Distance(at(best()).pct_sm1) == 0.0) return std::nullopt;
        for (int64_t m : scan_) {
          if (!known(m)) return m;
        }
        return std::nullopt;
      }
      if (c_ - a_ <= 1) {  // Closed without reaching the band: both ends, then the scan.
        for (int64_t m : {a_, c_}) {
          if (!known(m)) return m;
        }
        scanning_ = true;
        for (int64_t m = lowest_; m < highest_;) {
          scan_.push_back(m);
          m = std::max(m + 1,
                       static_cast<int64_t>(std::llround(static_cast<double>(m) * kScanRatio)));
        }
        scan_.push_back(highest_);
        continue;
      }
      // The geometric middle: %SM1 changes about as much per octave of m.
      const int64_t x = std::clamp<int64_t>(
          std::llround(std::sqrt(static_cast<double>(a_) * static_cast<double>(c_))), a_ + 1,
          c_ - 1);
      if (!known(x)) return x;
      const double pct = at(x).pct_sm1;
      if (Distance(pct) == 0.0) {
        accepted_ = x;
      } else if (pct > max_pct_) {
        a_ = x;  // Smooths too much: more control points.
      } else {
        c_ = x;
      }
    }
  }

  int64_t best() const override {
    if (accepted_.has_value()) return *accepted_;
    const double middle = 0.5 * (min_pct_ + max_pct_);
    int64_t best = known_.begin()->first;
    for (const auto& [m, candidate] : known_) {
      const double d = Distance(candidate.pct_sm1), e = Distance(at(best).pct_sm1);
      if (d < e ||
          (d == e && std::abs(candidate.pct_sm1 - middle) < std::abs(at(best).pct_sm1 - middle))) {
        best = m;
      }
    }
    return best;
  }

  bool in_band() const override { return Distance(at(best()).pct_sm1) == 0.0; }

 private:
  // NaN (a %SM1 whose SM1 overflowed) is never in the band, nor near it.
  double Distance(double pct) const {
    if (std::isnan(pct)) return std::numeric_limits<double>::infinity();
    return pct < min_pct_ ? min_pct_ - pct : pct > max_pct_ ? pct - max_pct_ : 0.0;
  }

  static constexpr double kScanRatio = 1.189207115002721;  // 2^(1/4): four a doubling of m.

  int64_t a_, c_;  // The bracket; its ends are only evaluated when it closes.
  int64_t lowest_, highest_;
  double min_pct_, max_pct_;
  std::optional<int64_t> accepted_;
  bool scanning_ = false;  // The bisection closed outside the band.
  std::vector<int64_t> scan_;
};

// Fits `channels` of the clip with m control points and scores each: RSS and SM1 from the
// curve evaluated at every frame. The coefficients are m x channels.size().
// `by_channel` is the clip channel-major, so that gathering a few channels reads each one
// contiguously (from the frame-major clip, one channel's samples are a cache line apart).
using ChannelMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;

absl::Status Evaluate(const ClipView& clip, const ChannelMatrix& by_channel,
                      const BSplineParams& base, int64_t m, const std::vector<int64_t>& channels,
                      const std::vector<ChannelStats>& stats, std::vector<Candidate>& out,
                      FrameMatrix& coefficients) {
  const int64_t k = static_cast<int64_t>(channels.size());
  FrameMatrix gathered;
  ClipView view = clip;
  if (k != clip.channels) {
    gathered.resize(clip.frames, k);
    for (int64_t j = 0; j < k; ++j) {
      const double* column = by_channel.col(channels[static_cast<size_t>(j)]).data();
      double* target = gathered.data() + j;
      for (int64_t f = 0; f < clip.frames; ++f) target[f * k] = column[f];
    }
    view = ClipView::Of(gathered, clip.frame_rate);
  }
  BSplineParams params = base;
  params.control_points = m;
  absl::StatusOr<BSplineFit> fit = FitBSpline(view, params);
  if (!fit.ok()) return fit.status();

  // Branch-free, so that the per-frame loop over the channels vectorizes: a missing sample
  // contributes 0 to RSS and breaks the SM1 pairs it is in (the input's Eq. 9 convention).
  std::vector<double> rss(static_cast<size_t>(k), 0.0), sm1(static_cast<size_t>(k), 0.0);
  std::vector<double> previous(static_cast<size_t>(k), 0.0),
      previous_valid(static_cast<size_t>(k), 0.0);
  double* rss_p = rss.data();
  double* sm1_p = sm1.data();
  double* prev_p = previous.data();
  double* prev_valid_p = previous_valid.data();
  for (int64_t first = 0; first < clip.frames; first += kEvaluateChunk) {
    const int64_t count = std::min(kEvaluateChunk, clip.frames - first);
    const FrameMatrix fitted = fit->curve.EvaluateFrames(first, count, clip.frame_rate);
    for (int64_t i = 0; i < count; ++i) {
      const double* y = view.samples.data() + (first + i) * k;
      const double* c = fitted.data() + i * k;
      for (int64_t j = 0; j < k; ++j) {
        const bool valid = y[j] == y[j];
        const double r = valid ? y[j] - c[j] : 0.0;
        rss_p[j] += r * r;
        sm1_p[j] += (valid ? prev_valid_p[j] : 0.0) * std::abs(c[j] - prev_p[j]);  // Eq. 9.
        prev_p[j] = c[j];
        prev_valid_p[j] = valid ? 1.0 : 0.0;
      }
    }
  }
  out.resize(static_cast<size_t>(k));
  for (int64_t j = 0; j < k; ++j) {
    const size_t s = static_cast<size_t>(j);
    const ChannelStats& st = stats[static_cast<size_t>(channels[s])];
    const double n = static_cast<double>(st.valid);
    const double floor = kExactFitRelative * st.max_abs;
    const double scored = std::max(rss[s], n * floor * floor);
    const double dof = n - static_cast<double>(m);
    out[s].rss = rss[s];
    out[s].gcv = dof > 0.0 ? n * scored / (dof * dof) : std::numeric_limits<double>::infinity();
    out[s].pct_sm1 = PercentChange(st.sm1_before, sm1[s]);  // Eq. 10.
    out[s].regularized = fit->regularized[s];
  }
  coefficients = fit->curve.coefficients();
  return absl::OkStatus();
}

}  // namespace

const ParamTable<AutoControlPointsParams>& AutoControlPointsParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<AutoControlPointsParams>(
        "auto_control_points",
        "m chosen per channel: by generalized cross-validation, or so that %SM1 falls in "
        "[min_pct_sm1, max_pct_sm1].");
    t->Add(
        "criterion", [](auto& p) -> auto& { return p.criterion; },
        ParamSpec()
            .Choices({"gcv", "sm1_band"})
            .Doc("m chosen per channel: by generalized cross-validation, or so that %SM1 falls "
                 "in [min_pct_sm1, max_pct_sm1]."));
    t->Add(
        "min_pct_sm1", [](auto& p) -> auto& { return p.min_pct_sm1; },
        ParamSpec()
            .Range(AtLeastBelow(0.0, 100.0))
            .Doc("SM1_BAND: the band's lower end (the paper's 10 %).")
            .Limits("below max_pct_sm1"));
    t->Add(
        "max_pct_sm1", [](auto& p) -> auto& { return p.max_pct_sm1; },
        ParamSpec()
            .Range(AboveAtMost(0.0, 100.0))
            .Doc("SM1_BAND: the band's upper end (the paper's 15 %).")
            .Limits("above min_pct_sm1"));
    t->Add(
        "min_control_points", [](auto& p) -> auto& { return p.min_control_points; },
        ParamSpec()
            .Range(AtLeast(0))
            .Doc("The smallest m tried; 0: degree + 1.")
            .Default("degree + 1"));
    t->Add(
        "max_control_points", [](auto& p) -> auto& { return p.max_control_points; },
        ParamSpec()
            .Range(AtLeast(0))
            .Doc("The largest m tried (capped at each channel's valid samples); 0: half the "
                 "valid samples.")
            .Limits("at least min_control_points when both are set")
            .Default("half the valid samples"));
    return t;
  }();
  return *table;
}

absl::Status ValidateAutoControlPointsParams(const AutoControlPointsParams& params) {
  if (absl::Status s = AutoControlPointsParamTable().Check(params); !s.ok()) return s;
  if (!(params.max_pct_sm1 > params.min_pct_sm1 && params.max_pct_sm1 <= 100.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "auto_control_points.max_pct_sm1 = %g: must be above min_pct_sm1 = %g and at most 100",
        params.max_pct_sm1, params.min_pct_sm1));
  }
  if (params.min_control_points > 0 && params.max_control_points > 0 &&
      params.max_control_points < params.min_control_points) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "auto_control_points.max_control_points = %d is below min_control_points = %d",
        params.max_control_points, params.min_control_points));
  }
  return absl::OkStatus();
}

absl::StatusOr<BSplineAutoFit> FitBSplineAuto(const ClipView& clip, const BSplineParams& base,
                                              const AutoControlPointsParams& params) {
  if (absl::Status s = ValidateAutoControlPointsParams(params); !s.ok()) return s;
  BSplineParams checked = base;
  checked.control_points = base.degree + 1;  // Ignored: only the degree and penalty matter.
  if (absl::Status s = ValidateBSplineParams(checked); !s.ok()) return s;
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  const int p = base.degree;
  const int64_t lowest = params.min_control_points > 0 ? params.min_control_points : p + 1;
  if (lowest < p + 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "auto_control_points.min_control_points = %d is below degree + 1 = %d", lowest, p + 1));
  }
  if (params.max_control_points > 0 && params.max_control_points < lowest) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "auto_control_points.max_control_points = %d is below the lowest m = degree + 1 = %d",
        params.max_control_points, lowest));
  }

  const int64_t channels = clip.channels;
  std::vector<ChannelStats> stats(static_cast<size_t>(channels));
  std::vector<std::unique_ptr<Search>> searches(static_cast<size_t>(channels));
  for (int64_t c = 0; c < channels; ++c) {
    ChannelStats& st = stats[static_cast<size_t>(c)];
    SmoothnessSeries series;
    for (int64_t f = 0; f < clip.frames; ++f) {
      const double y = clip.at(f, c);
      series.Add(y);
      if (std::isnan(y)) continue;
      ++st.valid;
      st.max_abs = std::max(st.max_abs, std::abs(y));
    }
    st.sm1_before = series.sm1;
    if (lowest > st.valid) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "auto_control_points.min_control_points: the lowest m = %d exceeds the %d valid "
          "samples of channel %d",
          lowest, st.valid, c));
    }
    st.lowest = lowest;
    st.highest = params.max_control_points > 0 ? std::min(params.max_control_points, st.valid)
                                               : std::max(lowest, st.valid / 2);
    if (params.criterion == ControlPointCriterion::kGcv) {
      searches[static_cast<size_t>(c)] = std::make_unique<GcvSearch>(st.lowest, st.highest);
    } else {
      searches[static_cast<size_t>(c)] = std::make_unique<BandSearch>(
          st.lowest, st.highest, params.min_pct_sm1, params.max_pct_sm1);
    }
  }

  // Lock step: each round, every unfinished channel names the m it needs, and the channels
  // naming the same m share one fit. The chosen fit's coefficients are kept as they appear.
  const ChannelMatrix by_channel = clip.matrix();
  std::vector<FrameMatrix> kept(static_cast<size_t>(channels));
  std::vector<Candidate> kept_candidate(static_cast<size_t>(channels));
  std::vector<char> done(static_cast<size_t>(channels), 0);
  BSplineAutoFit result;
  std::vector<Candidate> scored;
  FrameMatrix coefficients;
  for (;;) {
    std::map<int64_t, std::vector<int64_t>> requests;
    for (int64_t c = 0; c < channels; ++c) {
      if (done[static_cast<size_t>(c)]) continue;
      const std::optional<int64_t> m = searches[static_cast<size_t>(c)]->Next();
      if (m.has_value()) {
        requests[*m].push_back(c);
      } else {
        done[static_cast<size_t>(c)] = 1;
      }
    }
    if (requests.empty()) break;
    for (const auto& [m, members] : requests) {
      if (absl::Status s =
              Evaluate(clip, by_channel, base, m, members, stats, scored, coefficients);
          !s.ok()) {
        return s;
      }
      ++result.fits;
      for (size_t j = 0; j < members.size(); ++j) {
        const size_t c = static_cast<size_t>(members[j]);
        searches[c]->Report(m, scored[j]);
        if (searches[c]->best() == m) {
          kept[c] = coefficients.col(static_cast<Eigen::Index>(j));
          kept_candidate[c] = scored[j];
        }
      }
    }
  }

  const double end = FrameTime(clip.frames - 1, clip.frame_rate);
  for (int64_t c = 0; c < channels; ++c) {
    const size_t s = static_cast<size_t>(c);
    const int64_t m = searches[s]->best();
    const Candidate& chosen = kept_candidate[s];
    result.channels.push_back(
        ChannelSpline{BSplineCurve(KnotVector::ClampedUniform(p, m, 0.0, end), std::move(kept[s])),
                      m, chosen.regularized, FindGaps(clip, c),
                      std::sqrt(chosen.rss / static_cast<double>(stats[s].valid))});
    result.choices.push_back(
        AutoChoice{chosen.gcv, chosen.pct_sm1, searches[s]->in_band(), searches[s]->evaluated()});
  }
  return result;
}

}  // namespace smoothd
