// FilterSpec.bspline: the paper's least-squares B-spline (Section 2.2), with m given, per
// second of clip, or chosen per channel, optionally robust (core/spline/). Offline only. A plain
// fit whose clip length is declared is fitted as the chunks arrive, without keeping the samples.
#include <string>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"
#include "server/filters/filter.h"
#include "server/offline_filter.h"

namespace smoothd::server {
namespace {

void AddChannelSpline(const ChannelSpline& spline, v1::ChannelResult& out) {
  out.set_control_points(spline.control_points);
  out.set_regularized(spline.regularized);
  AddGaps(spline.gaps, out);
}

// The paper's fit, one knot vector for every channel.
OfflineResult ResultOfFit(BSplineFit fit, int64_t control_points) {
  OfflineResult result;
  result.reports.resize(fit.gaps.size());
  for (size_t k = 0; k < result.reports.size(); ++k) {
    result.reports[k].set_control_points(control_points);
    result.reports[k].set_regularized(fit.regularized[k]);
    AddGaps(fit.gaps[k], result.reports[k]);
  }
  result.gaps_listed = true;
  result.curve.emplace(std::move(fit.curve));
  return result;
}

class BSplineChunks final : public ClipAccumulator {
 public:
  BSplineChunks(BSplineAccumulator accumulator, int64_t control_points)
      : accumulator_(std::move(accumulator)), control_points_(control_points) {}

  absl::Status AddFrames(absl::Span<const double> frames) override {
    return accumulator_.AddFrames(frames);
  }
  absl::StatusOr<OfflineResult> Finish() override {
    absl::StatusOr<BSplineFit> fit = accumulator_.Solve();
    if (!fit.ok()) return fit.status();
    std::vector<double> residual_rms = std::move(fit->residual_rms);
    OfflineResult result = ResultOfFit(*std::move(fit), control_points_);
    result.residual_rms = std::move(residual_rms);  // The samples were not kept.
    return result;
  }

 private:
  BSplineAccumulator accumulator_;
  int64_t control_points_;
};

class BSpline final : public TypedFilter<v1::BSpline, BSplineSmootherParams> {
 public:
  BSpline()
      : TypedFilter(v1::FilterSpec::kBsplineFieldNumber, "a B-spline fits whole clips",
                    BSplineSmootherParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "spline"; }
  int derivatives(const ResolvedFilter& filter) const override { return Of(filter).derivatives; }
  // Measured (bench/capacity.py, docs/operations.md): 2.0 bytes a sample in all fitted as the
  // chunks arrive, 11.7 with the clip's input kept; the curve is evaluated chunk by chunk.
  int64_t working_bytes_per_sample(const ResolvedFilter&, bool accumulating) const override {
    return accumulating ? 4 : 8;
  }

  // m from control_points_per_second, once the clip's length is known.
  absl::Status Prepare(ResolvedFilter& filter, const ClipShape& clip) const override {
    if (clip.frames == 0) return absl::OkStatus();
    return ResolveControlPointsPerSecond(Of(filter), clip.frames, clip.frame_rate);
  }

  absl::Status CheckChannel(const ResolvedFilter& filter, int64_t valid_samples,
                            absl::string_view channel) const override {
    const BSplineSmootherParams& params = Of(filter);
    if (params.auto_control_points.has_value() || valid_samples >= params.fit.control_points) {
      return absl::OkStatus();
    }
    return absl::InvalidArgumentError(absl::StrFormat(
        "bspline.control_points = %d exceeds the %d valid samples of channel \"%s\"",
        params.fit.control_points, valid_samples, channel));
  }

  absl::StatusOr<std::unique_ptr<ClipAccumulator>> Accumulate(const ResolvedFilter& filter,
                                                              const ClipShape& clip,
                                                              int64_t channels) const override {
    const BSplineSmootherParams& params = Of(filter);
    if (params.auto_control_points.has_value() || params.robust.has_value() || clip.frames == 0) {
      return nullptr;
    }
    absl::StatusOr<BSplineAccumulator> accumulator =
        BSplineAccumulator::Create(params.fit, clip.frames, channels, clip.frame_rate);
    if (!accumulator.ok()) return accumulator.status();
    return std::make_unique<BSplineChunks>(*std::move(accumulator), params.fit.control_points);
  }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    const BSplineSmootherParams& params = Of(filter);
    if (params.auto_control_points.has_value()) return RunAuto(params, clip);
    if (params.robust.has_value()) return RunRobust(params, clip);
    absl::StatusOr<BSplineFit> fit = FitBSpline(clip, params.fit);
    if (!fit.ok()) return fit.status();
    return ResultOfFit(*std::move(fit), params.fit.control_points);
  }

 protected:
  absl::Status Validate(const BSplineSmootherParams& params) const override {
    return ValidateBSplineSmootherParams(params);
  }

 private:
  static absl::StatusOr<OfflineResult> RunAuto(const BSplineSmootherParams& params,
                                               const ClipView& clip) {
    absl::StatusOr<BSplineAutoFit> fit =
        FitBSplineAuto(clip, params.fit, *params.auto_control_points);
    if (!fit.ok()) return fit.status();
    const bool gcv = params.auto_control_points->criterion == ControlPointCriterion::kGcv;
    OfflineResult result;
    result.reports.resize(fit->channels.size());
    for (size_t k = 0; k < fit->channels.size(); ++k) {
      AddChannelSpline(fit->channels[k], result.reports[k]);
      v1::AutoChoice* choice = result.reports[k].mutable_auto_choice();
      choice->set_criterion(gcv ? "gcv" : "sm1_band");
      choice->set_score(gcv ? fit->choices[k].score : fit->choices[k].pct_sm1);
      choice->set_in_band(!gcv && fit->choices[k].in_band);
      result.channel_curves.push_back(std::move(fit->channels[k].curve));
    }
    result.gaps_listed = true;
    return result;
  }

  static absl::StatusOr<OfflineResult> RunRobust(const BSplineSmootherParams& params,
                                                 const ClipView& clip) {
    absl::StatusOr<BSplineRobustFit> fit = FitBSplineRobust(clip, params.fit, *params.robust);
    if (!fit.ok()) return fit.status();
    OfflineResult result;
    result.reports.resize(fit->channels.size());
    for (size_t k = 0; k < fit->channels.size(); ++k) {
      AddChannelSpline(fit->channels[k], result.reports[k]);
      v1::RobustReport* robust = result.reports[k].mutable_robust();
      robust->set_outliers(fit->robust[k].outliers);
      robust->set_iterations(fit->robust[k].iterations);
      robust->set_converged(fit->robust[k].converged);
      robust->set_scale(fit->robust[k].scale);
      result.channel_curves.push_back(std::move(fit->channels[k].curve));
    }
    result.gaps_listed = true;
    return result;
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<BSplineSmootherParams>() {
  static const BSpline* const filter = new BSpline;
  return *filter;
}

}  // namespace smoothd::server
