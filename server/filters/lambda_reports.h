// What the penalized smoothers (Whittaker, P-spline) report per channel: the lambda used, the
// fit's effective degrees of freedom, and, when lambda was chosen, the criterion and its score.
#ifndef SMOOTHD_SERVER_FILTERS_LAMBDA_REPORTS_H_
#define SMOOTHD_SERVER_FILTERS_LAMBDA_REPORTS_H_

#include <string>
#include <vector>

#include "core/penalized/lambda_search.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

// Sizes `reports` to the channels and fills those fields; `chosen`: lambda was not given.
inline void ReportLambdas(const std::vector<double>& lambda,
                          const std::vector<double>& effective_dof,
                          const std::vector<double>& score, bool chosen, LambdaCriterion criterion,
                          std::vector<v1::ChannelResult>& reports) {
  reports.resize(lambda.size());
  for (size_t k = 0; k < reports.size(); ++k) {
    v1::ChannelResult& r = reports[k];
    r.set_lambda(lambda[k]);
    r.set_effective_dof(effective_dof[k]);
    if (chosen) {
      r.mutable_auto_choice()->set_criterion(std::string(CriterionName(criterion)));
      r.mutable_auto_choice()->set_score(score[k]);
    }
  }
}

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_FILTERS_LAMBDA_REPORTS_H_
