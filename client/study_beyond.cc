#include "client/study_beyond.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace smoothd::client {
namespace {

// The server's default of `filter`'s `param` (GetCapabilities: the client sends none of them),
// "" when it did not say.
std::string DefaultOf(const v1::Capabilities& caps, const std::string& filter,
                      const std::string& param) {
  for (const v1::FilterInfo& f : caps.filters()) {
    if (f.name() != filter) continue;
    for (const v1::ParameterInfo& p : f.parameters()) {
      if (p.name() == param) return p.default_value();
    }
  }
  return "";
}

// "10-15": the server's default %SM1 band.
std::string Band(const v1::Capabilities& caps) {
  const std::string lo = DefaultOf(caps, "bspline", "auto_control_points.min_pct_sm1");
  const std::string hi = DefaultOf(caps, "bspline", "auto_control_points.max_pct_sm1");
  return lo.empty() || hi.empty() ? "default" : absl::StrCat(lo, "-", hi);
}

// "cutoff_hz 6, order 2": the filter's numbers the row set, then the server's defaults of the
// others (GetCapabilities); "server defaults" when the server did not list the filter.
std::string ParametersUsed(const v1::FilterSpec& spec, const v1::Capabilities& caps) {
  const google::protobuf::FieldDescriptor* chosen = spec.GetReflection()->GetOneofFieldDescriptor(
      spec, v1::FilterSpec::descriptor()->FindOneofByName("filter"));
  if (chosen == nullptr) return "";
  const google::protobuf::Message& message = spec.GetReflection()->GetMessage(spec, chosen);
  const google::protobuf::Reflection& r = *message.GetReflection();
  for (const v1::FilterInfo& f : caps.filters()) {
    if (f.name() != chosen->name()) continue;
    std::vector<std::string> set, defaults;  // What the row set first.
    for (const v1::ParameterInfo& p : f.parameters()) {
      if (p.type() != "int" && p.type() != "double") continue;
      const google::protobuf::FieldDescriptor* field =
          message.GetDescriptor()->FindFieldByName(p.name());
      std::string value = p.default_value();
      const bool given = field != nullptr && field->has_presence() && r.HasField(message, field);
      if (given) {
        switch (field->cpp_type()) {
          case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE:
            value = absl::StrCat(r.GetDouble(message, field));
            break;
          case google::protobuf::FieldDescriptor::CPPTYPE_INT32:
            value = absl::StrCat(r.GetInt32(message, field));
            break;
          case google::protobuf::FieldDescriptor::CPPTYPE_INT64:
            value = absl::StrCat(r.GetInt64(message, field));
            break;
          default:
            break;
        }
      }
      (given ? set : defaults).push_back(absl::StrCat(p.name(), " ", value));
    }
    set.insert(set.end(), defaults.begin(), defaults.end());
    return absl::StrJoin(set, ", ");
  }
  return "server defaults";
}

// The parameter a row's method used: what the server reports it chose or did (the robust fit's
// outliers, m, lambda), else the filter's numbers.
std::string BeyondParameter(const v1::FilterSpec& spec, const v1::ChannelResult& r,
                            const v1::Capabilities& caps) {
  const v1::AutoChoice& a = r.auto_choice();
  if (r.has_robust()) {
    return absl::StrFormat("%d outliers, %d iterations%s", r.robust().outliers(),
                           r.robust().iterations(),
                           r.robust().converged() ? "" : ", not converged");
  }
  if (a.criterion() == "sm1_band") {
    return absl::StrFormat("m = %d, %s the %s %%SM1 band", r.control_points(),
                           a.in_band() ? "in" : "closest to (outside)", Band(caps));
  }
  if (r.has_lambda()) {
    return absl::StrCat(absl::StrFormat("lambda = %.6g, dof %.1f", r.lambda(), r.effective_dof()),
                        r.control_points() > 0 ? absl::StrCat(", m = ", r.control_points()) : "");
  }
  if (r.has_auto_choice()) {
    return absl::StrFormat("m = %d, %s %.4g", r.control_points(), a.criterion(), a.score());
  }
  return ParametersUsed(spec, caps);
}

}  // namespace

std::vector<BeyondConfig> BeyondConfigs(int64_t valid_samples) {
  std::vector<BeyondConfig> configs(9);
  configs[0].method = "B-spline, auto m (GCV)";
  configs[0].filter.mutable_bspline()->mutable_auto_control_points()->set_criterion(
      v1::CONTROL_POINT_CRITERION_GCV);
  configs[1].method = "B-spline, auto m (%SM1 band)";
  configs[1].filter.mutable_bspline()->mutable_auto_control_points()->set_criterion(
      v1::CONTROL_POINT_CRITERION_SM1_BAND);
  configs[2].method = "P-spline (GCV)";
  configs[2].filter.mutable_pspline()->set_criterion(v1::LAMBDA_CRITERION_GCV);
  configs[3].method = "Whittaker (GCV)";
  configs[3].filter.mutable_whittaker()->set_criterion(v1::LAMBDA_CRITERION_GCV);
  configs[4].method = "Butterworth 6 Hz";
  configs[4].filter.mutable_butterworth()->set_cutoff_hz(6.0);
  configs[5].method = "Savitzky-Golay";
  configs[5].filter.mutable_savitzky_golay();
  configs[6].method = "1-euro (offline)";
  configs[6].filter.mutable_one_euro();
  configs[7].method = "Constant velocity (RTS)";
  configs[7].filter.mutable_constant_velocity();
  // The robust fit needs a fixed m: 200, the first of the paper's B-spline columns (Table 6),
  // where the least-squares fit is not yet too stiff for the channel (at 100 its %SM1 is past
  // the review mark, and the "outliers" would be the signal).
  const int64_t m = std::clamp<int64_t>(200, 4, valid_samples);
  configs[8].method = absl::StrCat("Robust B-spline (Huber), m = ", m);
  configs[8].filter.mutable_bspline()->set_control_points(m);
  configs[8].filter.mutable_bspline()->mutable_robust()->set_loss(v1::ROBUST_LOSS_HUBER);
  return configs;
}

StudyTable MakeBeyondTable(const std::vector<BeyondConfig>& configs, const v1::ClipSummary& summary,
                           const v1::Capabilities& caps) {
  StudyTable t;
  t.header = {"method", "parameter", "%SM1", "%SM2", "RMS dev", "review"};
  for (size_t k = 0; k < configs.size(); ++k) {
    const v1::ChannelResult& r = summary.results(static_cast<int>(k));
    const v1::ChannelMetrics& m = r.metrics();
    t.rows.push_back({configs[k].method, BeyondParameter(configs[k].filter, r, caps),
                      absl::StrFormat("%.2f", m.pct_sm1()), absl::StrFormat("%.2f", m.pct_sm2()),
                      absl::StrFormat("%.4g", m.rms_deviation()),
                      m.needs_review() ? "REVIEW" : "-"});
  }
  return t;
}

}  // namespace smoothd::client
