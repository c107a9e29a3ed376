// FilterSpec.whittaker: Eilers' Whittaker smoother, lambda given or chosen per channel
// (core/penalized/whittaker.h). Offline only.
#include <string>

#include "server/filters/filter.h"
#include "server/filters/lambda_reports.h"

namespace smoothd::server {
namespace {

class Whittaker final : public TypedFilter<v1::Whittaker, WhittakerParams> {
 public:
  Whittaker()
      : TypedFilter(v1::FilterSpec::kWhittakerFieldNumber,
                    "the Whittaker smoother solves for whole clips", WhittakerParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "penalty"; }
  // Measured (bench/capacity.py, docs/operations.md): 33.9 bytes a sample with the input.
  int64_t working_bytes_per_sample(const ResolvedFilter&, bool) const override { return 32; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter& filter,
                                    const ClipView& clip) const override {
    const WhittakerParams& params = Of(filter);
    absl::StatusOr<WhittakerFit> fit = FitWhittaker(clip, params);
    if (!fit.ok()) return fit.status();
    OfflineResult result;
    ReportLambdas(fit->lambda, fit->effective_dof, fit->score, !params.lambda.has_value(),
                  params.criterion, result.reports);
    result.output = std::move(fit->output);
    return result;
  }

 protected:
  absl::Status Validate(const WhittakerParams& params) const override {
    return ValidateWhittakerParams(params);
  }
};

}  // namespace

template <>
const Filter& DescriptorOf<WhittakerParams>() {
  static const Whittaker* const filter = new Whittaker;
  return *filter;
}

}  // namespace smoothd::server
