// FilterSpec.pspline: Eilers & Marx's P-spline, lambda given or chosen per channel
// (core/penalized/pspline.h). Offline only.
#include <string>

#include "server/filters/filter.h"
#include "server/filters/lambda_reports.h"

namespace smoothd::server {
namespace {

class PSpline final : public TypedFilter<v1::PSpline, PSplineParams> {
 public:
  PSpline()
      : TypedFilter(v1::FilterSpec::kPsplineFieldNumber, "a P-spline fits whole clips",
                    PSplineParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "spline"; }
  int derivatives(const ResolvedFilter& filter) const override { return Of(filter).derivatives; }
  // Measured (bench/capacity.py, docs/operations.md): 26.1 bytes a sample with the input.
  int64_t working_bytes_per_sample(const ResolvedFilter&, bool) const override { return 24; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    const PSplineParams& params = Of(filter);
    absl::StatusOr<PSplineFit> fit = FitPSpline(clip, params);
    if (!fit.ok()) return fit.status();
    OfflineResult result;
    ReportLambdas(fit->lambda, fit->effective_dof, fit->score, !params.lambda.has_value(),
                  params.criterion, result.reports);
    for (v1::ChannelResult& r : result.reports) r.set_control_points(fit->control_points);
    result.curve.emplace(std::move(fit->curve));
    return result;
  }

 protected:
  absl::Status Validate(const PSplineParams& params) const override {
    return ValidatePSplineParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<PSplineParams>() {
  static const PSpline* const filter = new PSpline;
  return *filter;
}

}  // namespace smoothd::server
