// The choice of a linear smoother's smoothing parameter lambda by a cross-validation
// criterion, shared by the Whittaker smoother and the P-spline (both cited by the paper: Eilers
// & Marx 1996 chose lambda by AIC; Eilers 2003 by leave-one-out cross-validation).
//
// Both criteria need only the residuals and the hat matrix H (yhat = H y) over the n valid
// (weight > 0) samples:
//   GCV(lambda) = n RSS / (n - tr H)^2                      (Craven & Wahba 1979)
//   LOO(lambda) = (1/n) sum_i ((y_i - yhat_i) / (1 - h_ii))^2
// The LOO form is exact for a linear smoother whose leave-one-out fit is the same smoother
// with w_i = 0 (both smoothers here): (y_i - yhat_i) / (1 - h_ii) = y_i - yhat_{-i}.
#ifndef SMOOTHD_CORE_PENALIZED_LAMBDA_SEARCH_H_
#define SMOOTHD_CORE_PENALIZED_LAMBDA_SEARCH_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/params/param_table.h"
#include "core/signal/clip.h"
#include "core/signal/gaps.h"

namespace smoothd {

enum class LambdaCriterion { kGcv, kLeaveOneOut };

// "gcv" or "loo", for messages.
absl::string_view CriterionName(LambdaCriterion criterion);

// `field` = "whittaker.criterion": an out-of-range enum value (a cast from the wire) is refused.
absl::Status ValidateCriterion(LambdaCriterion criterion, absl::string_view field);

// The search range, for both smoothers, and the largest lambda a fit accepts. Above 1e12 the
// penalized systems lose too much precision: their condition number grows like 4^d lambda
// (measured against an 80-bit solve: at 1e12, n = 600, the solution is off by 6e-5 of the
// signal for d = 2 and 2e-3 for d = 4). At 1e-4 both are within rounding of no smoothing at
// all: the Whittaker smoother (d = 2) keeps 99.8 % of the amplitude even at the Nyquist
// frequency (1 / (1 + 16 lambda)), and the P-spline (whose lambda is ~(frames per knot span)^3
// times smaller for the same smoothing) is its least-squares spline. The optima measured on
// noisy signals sit well inside: Whittaker 1e1..1e4, P-spline 1e-1..1e3 (tests).
constexpr double kMinLambda = 1e-4;  // Lower end of the search (a given lambda may be smaller).
constexpr double kMaxLambda = 1e12;  // Upper end of the search and of a given lambda.
// The coarse grid's step (decades) and the refinement's tolerance (decades). The criteria are
// smooth in log lambda with minima that span decades, so a grid every decade finds the basin;
// Brent then locates the minimum to 0.01 decades (2 % in lambda), below what matters: on the
// tests' signals a 0.01-decade step from the chosen lambda changes the MSE by < 0.4 %.
constexpr double kLambdaGridStep = 1.0;
constexpr double kLambdaTolerance = 0.01;

// The rows `lambda` and `criterion` of a smoother whose P has both (std::optional<double>
// lambda, in (0, kMaxLambda]; LambdaCriterion criterion), as the Whittaker smoother's and the
// P-spline's tables list them; `lambda_doc` says what lambda weighs.
template <typename P>
void AddLambdaRows(ParamTable<P>& table, std::string lambda_doc) {
  table.Add(
      "lambda", [](auto& p) -> auto& { return p.lambda; },
      ParamSpec()
          .Range(AboveAtMost(0.0, kMaxLambda))
          .Doc(std::move(lambda_doc))
          .Limits("one too small for the clip's gaps (or a P-spline's knots) leaves the "
                  "system numerically singular: refused")
          .Default("chosen by criterion"));
  table.Add(
      "criterion", [](auto& p) -> auto& { return p.criterion; },
      ParamSpec()
          .Choices({"gcv", "leave_one_out"})
          .Doc("How lambda is chosen when not given.")
          .Limits("not read when lambda is given"));
}

// n RSS / (n - trace)^2; +Inf when n - trace <= 1e-9 n (no residual degrees of freedom left:
// the smoother interpolates and the criterion is undefined).
double GcvScore(double rss, double valid, double trace);

// One term ((y - yhat) / (1 - h))^2 of the LOO mean; +Inf when 1 - h <= 1e-10 (the sample is
// interpolated: its leave-one-out residual cannot be recovered from this fit).
double LooTerm(double residual, double leverage);

struct LambdaChoice {
  double lambda = 0.0;
  double score = 0.0;  // The criterion at lambda.
};

// Minimizes score(lambda) over log10 lambda in [log10_min, log10_max]: every kLambdaGridStep
// decades (both ends included), then Brent's parabolic/golden-section search (Brent 1973,
// "Algorithms for Minimization without Derivatives", ch. 5) in the two grid steps around the
// best grid point. Deterministic. NaN counts as +Inf; among equal scores the largest lambda
// wins (the smoother fit: what a score that is flat, e.g. exact at every lambda, should give),
// so a score whose minimum is at a bound returns that bound. Requires log10_min <= log10_max.
LambdaChoice MinimizeOverLogLambda(absl::FunctionRef<double(double lambda)> score, double log10_min,
                                   double log10_max);

// The same search for `count` problems that share their expensive part (channels with one gap
// pattern share the factorization at each lambda): the grid is evaluated once for all of them
// through `scores(lambda, members, out)` (out[i] is the score of problem members[i]), then each
// problem is refined alone (members of size 1). Returns one choice per problem, identical to
// MinimizeOverLogLambda on each problem alone.
std::vector<LambdaChoice> MinimizeOverLogLambdaShared(
    int64_t count,
    absl::FunctionRef<void(double lambda, absl::Span<const int64_t> members,
                           absl::Span<double> out)>
        scores,
    double log10_min, double log10_max);

// The driver both smoothers share: channels grouped by missing-sample pattern
// (ChannelsByGapPattern, core/signal/gaps.h), each pattern solved at the given lambda or at
// each channel's choice.

// The channels of one pattern as both smoothers read them: weight 1 at a valid frame and 0 in
// a gap, and each channel centred on the mean of its valid samples, which no lambda changes
// (constants are in the penalty's null space and W-weighted means are kept).
class PatternSamples {
 public:
  // `clip` must outlive this.
  PatternSamples(const ClipView& clip, std::vector<int64_t> channels, const std::vector<Gap>& gaps);

  const ClipView& clip() const { return clip_; }
  const std::vector<int64_t>& channels() const { return channels_; }
  const std::vector<double>& weights() const { return weights_; }  // Per frame.
  int64_t valid() const { return valid_; }                         // Frames of weight 1.
  // The first and the last frame of weight 1 (frames and -1 when there is none).
  int64_t first_valid() const { return first_valid_; }
  int64_t last_valid() const { return last_valid_; }

  // Of member `member` (an index into channels()): the mean of its valid samples, and its
  // sample at frame f minus that mean (NaN in a gap).
  double mean(int64_t member) const { return means_[static_cast<size_t>(member)]; }
  double Centred(int64_t f, int64_t member) const {
    return clip_.at(f, channels_[static_cast<size_t>(member)]) -
           means_[static_cast<size_t>(member)];
  }
  // All its centred samples, contiguous: cached for the member asked last, the one the search
  // refines.
  const double* Column(int64_t member);

 private:
  const ClipView& clip_;
  std::vector<int64_t> channels_;
  std::vector<double> weights_;
  int64_t valid_ = 0;
  int64_t first_valid_ = 0, last_valid_ = -1;
  std::vector<double> means_;
  std::vector<double> column_;
  int64_t cached_ = -1;
};

// A smoother's solve for the channels of one pattern at `lambda`: for `members` (indices into
// the pattern's channels), the criterion of members[j] into scores[j] and tr H into *trace;
// with `keep`, it also stores those members' smoothed output where the smoother returns it.
// False when the system is numerically singular.
using PatternSolve = absl::FunctionRef<bool(double lambda, absl::Span<const int64_t> members,
                                            absl::Span<double> scores, double* trace, bool keep)>;

// What SolveAtChosenLambda records, indexed by clip channel.
struct ChannelLambdas {
  explicit ChannelLambdas(int64_t channels)
      : lambda(static_cast<size_t>(channels)),
        effective_dof(static_cast<size_t>(channels)),
        score(static_cast<size_t>(channels)) {}
  std::vector<double> lambda;         // Chosen, or the given one.
  std::vector<double> effective_dof;  // tr H at that lambda.
  std::vector<double> score;          // The criterion at that lambda.
};

// Solves one pattern's `channels` (clip channels, ascending) through `solve`: with
// `fixed_lambda`, all of them in one solve with keep; without, each at the lambda of least
// criterion over [kMinLambda, kMaxLambda] (MinimizeOverLogLambdaShared: the grid shared by
// the pattern's channels, a singular system scoring +Inf so that it is never chosen), then
// once more alone at that lambda with keep. Records lambda, tr H and the criterion in *out.
// A singular system in a solve with keep is an error naming `lambda_field`:
// "whittaker.lambda = 1e-300: the system of channel 0 is numerically singular (...)".
absl::Status SolveAtChosenLambda(absl::Span<const int64_t> channels,
                                 std::optional<double> fixed_lambda, absl::string_view lambda_field,
                                 PatternSolve solve, ChannelLambdas* out);

}  // namespace smoothd

#endif  // SMOOTHD_CORE_PENALIZED_LAMBDA_SEARCH_H_
