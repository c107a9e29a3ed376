#include "client/results_table.h"

#include <functional>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/table.h"
#include "google/protobuf/util/json_util.h"

namespace smoothd::client {
namespace {

using Results = google::protobuf::RepeatedPtrField<v1::ChannelResult>;

// A column shown only when some channel has something to say in it, so that a plain run keeps
// the paper's metrics readable at ~100 channels; "-" where one channel has nothing.
struct OptionalColumn {
  const char* header;
  std::function<bool(const v1::ChannelResult&)> has;
  std::function<std::string(const v1::ChannelResult&)> cell;
};

std::string ChosenBy(const v1::AutoChoice& a) {
  if (a.criterion() == "sm1_band") {
    return absl::StrFormat("sm1_band %.2f%%%s", a.score(), a.in_band() ? "" : " (outside band)");
  }
  return absl::StrFormat("%s %.4g", a.criterion(), a.score());
}

std::string RobustCell(const v1::RobustReport& r) {
  return absl::StrCat(r.outliers(), " outliers, ", r.iterations(), " it",
                      r.converged() ? "" : ", not converged");
}

const std::vector<OptionalColumn>& FitColumns() {
  static const std::vector<OptionalColumn>* const columns = new std::vector<OptionalColumn>{
      {"group", [](const v1::ChannelResult& r) { return !r.rotation_group().empty(); },
       [](const v1::ChannelResult& r) { return r.rotation_group(); }},
      {"m", [](const v1::ChannelResult& r) { return r.control_points() > 0; },
       [](const v1::ChannelResult& r) { return absl::StrCat(r.control_points()); }},
      {"lambda", [](const v1::ChannelResult& r) { return r.has_lambda(); },
       [](const v1::ChannelResult& r) { return absl::StrFormat("%.4g", r.lambda()); }},
      {"dof", [](const v1::ChannelResult& r) { return r.has_effective_dof(); },
       [](const v1::ChannelResult& r) { return absl::StrFormat("%.1f", r.effective_dof()); }},
      {"chosen by", [](const v1::ChannelResult& r) { return r.has_auto_choice(); },
       [](const v1::ChannelResult& r) { return ChosenBy(r.auto_choice()); }},
      {"robust", [](const v1::ChannelResult& r) { return r.has_robust(); },
       [](const v1::ChannelResult& r) { return RobustCell(r.robust()); }},
  };
  return *columns;
}

std::vector<const OptionalColumn*> Shown(const std::vector<OptionalColumn>& columns,
                                         const Results& results) {
  std::vector<const OptionalColumn*> shown;
  for (const OptionalColumn& c : columns) {
    for (const v1::ChannelResult& r : results) {
      if (c.has(r)) {
        shown.push_back(&c);
        break;
      }
    }
  }
  return shown;
}

// Rotation channels are unwrapped by default, so most of a skeleton's channels are: one line
// under the table rather than a column that says "yes" on most rows.
std::string UnwrappedNote(const Results& results) {
  std::vector<std::string> names;
  for (const v1::ChannelResult& r : results) {
    if (r.unwrapped()) names.push_back(r.name());
  }
  if (names.empty()) return "";
  const std::string which = names.size() <= 6
                                ? absl::StrJoin(names, ", ")
                                : absl::StrCat(names.size(), " of ", results.size(), " channels");
  return absl::StrCat(
      "Unwrapped before smoothing, wrapped back after (rotations; "
      "--raw-rotations smooths them as given): ",
      which, ".\n");
}

}  // namespace

FitCells FitCellsOf(const Results& results) {
  FitCells out;
  const std::vector<const OptionalColumn*> fit = Shown(FitColumns(), results);
  for (const OptionalColumn* c : fit) out.headers.push_back(c->header);
  for (const v1::ChannelResult& r : results) {
    std::vector<std::string>& row = out.rows.emplace_back();
    for (const OptionalColumn* c : fit) row.push_back(c->has(r) ? c->cell(r) : "-");
  }
  return out;
}

// "2 (14 fr) spline": how many runs of missing samples, how many frames, how they were filled.
std::string GapsSummary(const v1::ChannelResult& r) {
  int64_t frames = 0, unfilled = 0;
  for (const v1::Gap& g : r.gaps()) {
    frames += g.frame_count();
    if (!g.filled()) ++unfilled;
  }
  std::string cell =
      absl::StrCat(r.gaps_size(), " (", frames, " fr) ", r.gap_fill().empty() ? "?" : r.gap_fill());
  if (unfilled > 0 && r.gap_fill() != "none") absl::StrAppend(&cell, ", ", unfilled, " unfilled");
  return cell;
}

std::string ResultsTable(const Results& results) {
  const FitCells fit = FitCellsOf(results);
  bool any_gaps = false;
  for (const v1::ChannelResult& r : results) any_gaps |= r.gaps_size() > 0;
  std::vector<std::string> header = {"channel", "filter"};
  header.insert(header.end(), fit.headers.begin(), fit.headers.end());
  for (const char* h : {"SM10", "SM11", "%SM1", "SM20", "SM21", "%SM2", "RMS dev", "max dev"}) {
    header.push_back(h);
  }
  if (any_gaps) header.push_back("gaps");
  header.push_back("review");
  TextTable table(header);
  for (size_t i = 0; i < header.size(); ++i) {
    for (const char* words : {"filter", "group", "chosen by", "robust", "gaps"}) {
      if (header[i] == words) table.SetLeftAligned(i);
    }
  }
  auto f = [](double v) { return absl::StrFormat("%.2f", v); };
  for (int i = 0; i < results.size(); ++i) {
    const v1::ChannelResult& r = results[i];
    const v1::ChannelMetrics& m = r.metrics();
    std::vector<std::string> row = {
        r.name(), r.regularized() ? absl::StrCat(r.filter(), " (gap penalty)") : r.filter()};
    row.insert(row.end(), fit.rows[i].begin(), fit.rows[i].end());
    for (double v :
         {m.sm1_before(), m.sm1_after(), m.pct_sm1(), m.sm2_before(), m.sm2_after(), m.pct_sm2()}) {
      row.push_back(f(v));
    }
    row.push_back(absl::StrFormat("%.4g", m.rms_deviation()));
    row.push_back(m.has_max_abs_deviation() ? absl::StrFormat("%.4g", m.max_abs_deviation()) : "-");
    if (any_gaps) row.push_back(r.gaps_size() > 0 ? GapsSummary(r) : "-");
    row.push_back(m.needs_review() ? "REVIEW" : "");
    table.AddRow(std::move(row));
  }
  return table.Render() + UnwrappedNote(results);
}

std::string RotationsTable(
    const google::protobuf::RepeatedPtrField<v1::RotationResult>& rotations) {
  if (rotations.empty()) return "";
  TextTable table({"rotation", "channels", "SM10", "SM11", "%SM1", "SM20", "SM21", "%SM2",
                   "RMS dev", "max dev", "review"});
  table.SetLeftAligned(1);
  auto f = [](double v) { return absl::StrFormat("%.2f", v); };
  for (const v1::RotationResult& r : rotations) {
    const v1::ChannelMetrics& m = r.metrics();
    std::vector<std::string> row = {r.name(), absl::StrJoin(r.channels(), ",")};
    for (double v :
         {m.sm1_before(), m.sm1_after(), m.pct_sm1(), m.sm2_before(), m.sm2_after(), m.pct_sm2()}) {
      row.push_back(f(v));
    }
    row.push_back(absl::StrFormat("%.4g", m.rms_deviation()));
    row.push_back(m.has_max_abs_deviation() ? absl::StrFormat("%.4g", m.max_abs_deviation()) : "-");
    row.push_back(m.needs_review() ? "REVIEW" : "");
    table.AddRow(std::move(row));
  }
  return absl::StrCat(
      "Rotation groups, smoothed as rotations (SM1, SM2 and deviations of the geodesic angle, "
      "in each group's unit):\n",
      table.Render());
}

int64_t RotationsNeedingReview(
    const google::protobuf::RepeatedPtrField<v1::RotationResult>& rotations) {
  int64_t n = 0;
  for (const v1::RotationResult& r : rotations) n += r.metrics().needs_review() ? 1 : 0;
  return n;
}

std::string ReviewCount(int64_t channels, int64_t rotations) {
  std::vector<std::string> parts;
  if (channels > 0) parts.push_back(absl::StrCat(channels, " channel(s)"));
  if (rotations > 0) parts.push_back(absl::StrCat(rotations, " rotation group(s)"));
  return absl::StrJoin(parts, " and ");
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
