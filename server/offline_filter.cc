#include "server/offline_filter.h"

#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/signal/gaps.h"
#include "server/status.h"

namespace smoothd::server {
namespace {

void AddGaps(const std::vector<Gap>& gaps, v1::ChannelResult& out) {
  for (const Gap& gap : gaps) {
    v1::Gap* g = out.add_gaps();
    g->set_first_frame(gap.first);
    g->set_frame_count(gap.count);
    g->set_filled(true);  // The session clears it where the output is NaN.
  }
}

void AddChannelSpline(const ChannelSpline& spline, v1::ChannelResult& out) {
  out.set_control_points(spline.control_points);
  out.set_regularized(spline.regularized);
  AddGaps(spline.gaps, out);
}

}  // namespace

std::vector<v1::ChannelResult> ReportsOfFit(const BSplineFit& fit, int64_t control_points) {
  std::vector<v1::ChannelResult> reports(fit.gaps.size());
  for (size_t k = 0; k < reports.size(); ++k) {
    reports[k].set_control_points(control_points);
    reports[k].set_regularized(fit.regularized[k]);
    reports[k].set_gap_fill("spline");
    AddGaps(fit.gaps[k], reports[k]);
  }
  return reports;
}

FrameMatrix OfflineResult::Rows(int64_t first, int64_t count, double frame_rate,
                                int derivative) const {
  if (fit.has_value()) return fit->curve.EvaluateFrames(first, count, frame_rate, derivative);
  if (curve.has_value()) return curve->EvaluateFrames(first, count, frame_rate, derivative);
  if (!channel_curves.empty()) {
    FrameMatrix rows(count, static_cast<int64_t>(channel_curves.size()));
    for (size_t k = 0; k < channel_curves.size(); ++k) {
      rows.col(static_cast<int64_t>(k)) =
          channel_curves[k].EvaluateFrames(first, count, frame_rate, derivative).col(0);
    }
    return rows;
  }
  return output.middleRows(first, count);
}

absl::StatusOr<OfflineResult> RunOffline(const ResolvedFilter& filter, const ClipView& clip,
                                         absl::string_view field) {
  OfflineResult result;
  result.reports.resize(static_cast<size_t>(clip.channels));
  auto fail = [&](const absl::Status& s) { return Prefixed(field, s); };
  bool gaps_reported = false;  // By the fit; else found here.
  switch (filter.kind) {
    case FilterKind::kNone:
      result.output = clip.matrix();
      break;
    case FilterKind::kMovingAverage: {
      absl::StatusOr<FrameMatrix> out = FilterMovingAverage(clip, filter.moving_average);
      if (!out.ok()) return fail(out.status());
      result.output = *std::move(out);
      break;
    }
    case FilterKind::kKalman: {
      absl::StatusOr<FrameMatrix> out = FilterKalman(clip, filter.kalman);
      if (!out.ok()) return fail(out.status());
      result.output = *std::move(out);
      break;
    }
    case FilterKind::kBSpline: {
      gaps_reported = true;
      if (filter.auto_control_points.has_value()) {
        absl::StatusOr<BSplineAutoFit> fit =
            FitBSplineAuto(clip, filter.bspline, *filter.auto_control_points);
        if (!fit.ok()) return fail(fit.status());
        const bool gcv = filter.auto_control_points->criterion == ControlPointCriterion::kGcv;
        for (size_t k = 0; k < fit->channels.size(); ++k) {
          AddChannelSpline(fit->channels[k], result.reports[k]);
          v1::AutoChoice* choice = result.reports[k].mutable_auto_choice();
          choice->set_criterion(gcv ? "gcv" : "sm1_band");
          choice->set_score(gcv ? fit->choices[k].score : fit->choices[k].pct_sm1);
          choice->set_in_band(!gcv && fit->choices[k].in_band);
          result.channel_curves.push_back(std::move(fit->channels[k].curve));
        }
      } else if (filter.robust.has_value()) {
        absl::StatusOr<BSplineRobustFit> fit =
            FitBSplineRobust(clip, filter.bspline, *filter.robust);
        if (!fit.ok()) return fail(fit.status());
        for (size_t k = 0; k < fit->channels.size(); ++k) {
          AddChannelSpline(fit->channels[k], result.reports[k]);
          v1::RobustReport* robust = result.reports[k].mutable_robust();
          robust->set_outliers(fit->robust[k].outliers);
          robust->set_iterations(fit->robust[k].iterations);
          robust->set_converged(fit->robust[k].converged);
          robust->set_scale(fit->robust[k].scale);
          result.channel_curves.push_back(std::move(fit->channels[k].curve));
        }
      } else {
        absl::StatusOr<BSplineFit> fit = FitBSpline(clip, filter.bspline);
        if (!fit.ok()) return fail(fit.status());
        result.reports = ReportsOfFit(*fit, filter.bspline.control_points);
        result.fit.emplace(*std::move(fit));
      }
      break;
    }
    case FilterKind::kPSpline: {
      absl::StatusOr<PSplineFit> fit = FitPSpline(clip, filter.pspline);
      if (!fit.ok()) return fail(fit.status());
      for (size_t k = 0; k < result.reports.size(); ++k) {
        v1::ChannelResult& r = result.reports[k];
        r.set_control_points(fit->control_points);
        r.set_lambda(fit->lambda[k]);
        r.set_effective_dof(fit->effective_dof[k]);
        if (!filter.pspline.lambda.has_value()) {
          r.mutable_auto_choice()->set_criterion(
              std::string(CriterionName(filter.pspline.criterion)));
          r.mutable_auto_choice()->set_score(fit->score[k]);
        }
      }
      result.curve.emplace(std::move(fit->curve));
      break;
    }
    case FilterKind::kWhittaker: {
      absl::StatusOr<WhittakerFit> fit = FitWhittaker(clip, filter.whittaker);
      if (!fit.ok()) return fail(fit.status());
      for (size_t k = 0; k < result.reports.size(); ++k) {
        v1::ChannelResult& r = result.reports[k];
        r.set_lambda(fit->lambda[k]);
        r.set_effective_dof(fit->effective_dof[k]);
        if (!filter.whittaker.lambda.has_value()) {
          r.mutable_auto_choice()->set_criterion(
              std::string(CriterionName(filter.whittaker.criterion)));
          r.mutable_auto_choice()->set_score(fit->score[k]);
        }
      }
      result.output = std::move(fit->output);
      break;
    }
    case FilterKind::kButterworth: {
      absl::StatusOr<FrameMatrix> out = FilterButterworth(clip, filter.butterworth);
      if (!out.ok()) return fail(out.status());
      result.output = *std::move(out);
      break;
    }
    case FilterKind::kSavitzkyGolay: {
      absl::StatusOr<FrameMatrix> out = FilterSavitzkyGolay(clip, filter.savitzky_golay);
      if (!out.ok()) return fail(out.status());
      result.output = *std::move(out);
      break;
    }
    case FilterKind::kOneEuro: {
      absl::StatusOr<FrameMatrix> out = FilterOneEuro(clip, filter.one_euro);
      if (!out.ok()) return fail(out.status());
      result.output = *std::move(out);
      break;
    }
    case FilterKind::kConstantVelocity: {
      if (filter.forward_only) {
        absl::StatusOr<FrameMatrix> out = FilterConstantVelocity(clip, filter.constant_velocity);
        if (!out.ok()) return fail(out.status());
        result.output = *std::move(out);
      } else {
        absl::StatusOr<ConstantVelocityFit> out =
            FitConstantVelocity(clip, filter.constant_velocity);
        if (!out.ok()) return fail(out.status());
        result.output = std::move(out->position);
      }
      break;
    }
  }
  for (int64_t c = 0; c < clip.channels; ++c) {
    v1::ChannelResult& r = result.reports[static_cast<size_t>(c)];
    r.set_gap_fill(std::string(filter.gap_fill()));
    if (!gaps_reported) AddGaps(FindGaps(clip, c), r);
  }
  return result;
}

}  // namespace smoothd::server
