#include "client/results_table.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/table.h"
#include "google/protobuf/util/json_util.h"

namespace smoothd::client {

std::string ResultsTable(const google::protobuf::RepeatedPtrField<v1::ChannelResult>& results) {
  TextTable table({"channel", "filter", "SM10", "SM11", "%SM1", "SM20", "SM21", "%SM2",
                   "RMS dev", "max dev", "review"});
  auto f = [](double v) { return absl::StrFormat("%.2f", v); };
  for (const v1::ChannelResult& r : results) {
    const v1::ChannelMetrics& m = r.metrics();
    std::string filter = r.filter();
    if (r.control_points() > 0) absl::StrAppend(&filter, " m=", r.control_points());
    if (r.regularized()) absl::StrAppend(&filter, " (gap penalty)");
    table.AddRow({r.name(), filter, f(m.sm1_before()), f(m.sm1_after()), f(m.pct_sm1()),
                  f(m.sm2_before()), f(m.sm2_after()), f(m.pct_sm2()),
                  absl::StrFormat("%.4g", m.rms_deviation()),
                  m.has_max_abs_deviation() ? absl::StrFormat("%.4g", m.max_abs_deviation()) : "-",
                  m.needs_review() ? "REVIEW" : ""});
  }
  return table.Render();
}

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

}  // namespace smoothd::client
