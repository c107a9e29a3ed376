#include "client/filter_builders.h"

#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace smoothd::client {
namespace {

#define SMOOTHD_RETURN_IF_ERROR(expr)                  \
  do {                                                 \
    if (absl::Status s_ = (expr); !s_.ok()) return s_; \
  } while (0)

const std::string* Find(const FilterParams& p, const char* key) {
  const auto it = p.find(key);
  return it == p.end() ? nullptr : &it->second;
}

absl::Status Refused(const std::string& key, const std::string& value, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat(key, " = \"", value, "\": ", why));
}

absl::Status Misplaced(const char* key, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat(key, ": ", why));
}

// Each Set* applies p[key] when it is present; absent, the field stays unset (the server's
// default). Ranges are left to the server, whose message names the field.
template <typename F>
absl::Status SetDouble(const FilterParams& p, const char* key, F set) {
  const std::string* v = Find(p, key);
  if (v == nullptr) return absl::OkStatus();
  double x = 0;
  if (!absl::SimpleAtod(*v, &x)) return Refused(key, *v, "not a number");
  set(x);
  return absl::OkStatus();
}

// A whole number: a value past Int's range is refused here, not wrapped into another number.
template <typename Int, typename F>
absl::Status SetInt(const FilterParams& p, const char* key, F set) {
  const std::string* v = Find(p, key);
  if (v == nullptr) return absl::OkStatus();
  int64_t x = 0;
  if (!absl::SimpleAtoi(*v, &x)) return Refused(key, *v, "not a whole number");
  if (x < std::numeric_limits<Int>::min() || x > std::numeric_limits<Int>::max()) {
    return Refused(key, *v, "out of range");
  }
  set(static_cast<Int>(x));
  return absl::OkStatus();
}

template <typename Enum, typename F>
absl::Status SetChoice(const FilterParams& p, const char* key,
                       std::initializer_list<std::pair<const char*, Enum>> choices,
                       const char* expected, F set) {
  const std::string* v = Find(p, key);
  if (v == nullptr) return absl::OkStatus();
  for (const auto& [text, value] : choices) {
    if (*v == text) {
      set(value);
      return absl::OkStatus();
    }
  }
  return Refused(key, *v, absl::StrCat("expected ", expected));
}

template <typename F>
absl::Status SetSwitch(const FilterParams& p, const char* key, F set) {
  const std::string* v = Find(p, key);
  if (v == nullptr) return absl::OkStatus();
  if (*v != "true" && *v != "false") return Refused(key, *v, "expected true or false");
  set(*v == "true");
  return absl::OkStatus();
}

template <typename F>
absl::Status SetConvention(const FilterParams& p, F set) {
  return SetChoice<v1::Convention>(
      p, "convention", {{"textbook", v1::CONVENTION_TEXTBOOK}, {"paper", v1::CONVENTION_PAPER}},
      "textbook or paper", set);
}

template <typename F>
absl::Status SetLambdaCriterion(const FilterParams& p, F set) {
  if (p.count("lambda") && p.count("criterion")) {
    return Misplaced("criterion", "not read when lambda is given (the criterion chooses lambda)");
  }
  return SetChoice<v1::LambdaCriterion>(p, "criterion",
                                        {{"gcv", v1::LAMBDA_CRITERION_GCV},
                                         {"loo", v1::LAMBDA_CRITERION_LEAVE_ONE_OUT},
                                         {"leave-one-out", v1::LAMBDA_CRITERION_LEAVE_ONE_OUT},
                                         {"leave_one_out", v1::LAMBDA_CRITERION_LEAVE_ONE_OUT}},
                                        "gcv or loo (leave-one-out)", set);
}

absl::Status BuildNone(const FilterParams&, v1::FilterSpec& spec) {
  spec.mutable_none();
  return absl::OkStatus();
}

absl::Status BuildMovingAverage(const FilterParams& p, v1::FilterSpec& spec) {
  v1::MovingAverage* ma = spec.mutable_moving_average();
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "window", [&](int32_t v) { ma->set_window(v); }));
  SMOOTHD_RETURN_IF_ERROR(SetChoice<v1::WindowType>(p, "window-type",
                                                    {{"centered", v1::WINDOW_TYPE_CENTERED},
                                                     {"symmetric", v1::WINDOW_TYPE_CENTERED},
                                                     {"trailing", v1::WINDOW_TYPE_TRAILING},
                                                     {"asymmetric", v1::WINDOW_TYPE_TRAILING}},
                                                    "centered or trailing",
                                                    [&](v1::WindowType t) { ma->set_type(t); }));
  return SetConvention(p, [&](v1::Convention c) { ma->set_convention(c); });
}

// --control-points auto[:gcv] | auto:sm1, with its search bounds and band.
absl::Status BuildAutoControlPoints(const FilterParams& p, const std::string& text,
                                    v1::AutoControlPoints& a) {
  if (text == "auto" || text == "auto:gcv") {
    a.set_criterion(v1::CONTROL_POINT_CRITERION_GCV);
  } else if (text == "auto:sm1" || text == "auto:sm1-band" || text == "auto:sm1_band") {
    a.set_criterion(v1::CONTROL_POINT_CRITERION_SM1_BAND);
  } else {
    return Refused("control-points", text,
                   "expected a whole number, auto (GCV) or auto:sm1 (the %SM1 band)");
  }
  SMOOTHD_RETURN_IF_ERROR(
      SetInt<int64_t>(p, "min-control-points", [&](int64_t v) { a.set_min_control_points(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetInt<int64_t>(p, "max-control-points", [&](int64_t v) { a.set_max_control_points(v); }));
  const std::string* band = Find(p, "sm1-band");
  if (band == nullptr) return absl::OkStatus();
  if (a.criterion() != v1::CONTROL_POINT_CRITERION_SM1_BAND) {
    return Misplaced("sm1-band", "only with control-points auto:sm1 (GCV has no band)");
  }
  const std::vector<std::string> ends = absl::StrSplit(*band, ',');
  double lo = 0, hi = 0;
  if (ends.size() != 2 || !absl::SimpleAtod(ends[0], &lo) || !absl::SimpleAtod(ends[1], &hi)) {
    return Refused("sm1-band", *band, "expected LO,HI (percent, e.g. 10,15)");
  }
  a.set_min_pct_sm1(lo);
  a.set_max_pct_sm1(hi);
  return absl::OkStatus();
}

absl::Status BuildBSpline(const FilterParams& p, v1::FilterSpec& spec) {
  v1::BSpline* b = spec.mutable_bspline();
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "degree", [&](int32_t v) { b->set_degree(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetInt<int32_t>(p, "derivatives", [&](int32_t v) { b->set_derivatives(v); }));
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "gap-penalty", [&](double v) { b->set_gap_penalty(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "gap-curvature-weight", [&](double v) { b->set_gap_curvature_weight(v); }));
  const std::string* m = Find(p, "control-points");
  const bool per_second = p.count("control-points-per-second") > 0;
  if (m != nullptr && per_second) {
    return Misplaced("control-points", "give it or control-points-per-second, not both");
  }
  if (m == nullptr && !per_second) {
    return Misplaced("control-points",
                     "bspline needs N, auto or auto:sm1 (or "
                     "control-points-per-second X)");
  }
  if (m != nullptr && absl::StartsWith(*m, "auto")) {
    SMOOTHD_RETURN_IF_ERROR(BuildAutoControlPoints(p, *m, *b->mutable_auto_control_points()));
  } else {
    for (const char* key : {"sm1-band", "min-control-points", "max-control-points"}) {
      if (p.count(key)) return Misplaced(key, "only with control-points auto or auto:sm1");
    }
    SMOOTHD_RETURN_IF_ERROR(
        SetInt<int64_t>(p, "control-points", [&](int64_t v) { b->set_control_points(v); }));
    SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "control-points-per-second",
                                      [&](double v) { b->set_control_points_per_second(v); }));
  }
  if (!p.count("robust")) {
    for (const char* key : {"robust-tuning", "robust-iterations"}) {
      if (p.count(key)) return Misplaced(key, "only with robust huber or tukey");
    }
    return absl::OkStatus();
  }
  v1::Robust* r = b->mutable_robust();
  SMOOTHD_RETURN_IF_ERROR(SetChoice<v1::RobustLoss>(
      p, "robust", {{"huber", v1::ROBUST_LOSS_HUBER}, {"tukey", v1::ROBUST_LOSS_TUKEY}},
      "huber or tukey", [&](v1::RobustLoss l) { r->set_loss(l); }));
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "robust-tuning", [&](double v) { r->set_tuning(v); }));
  return SetInt<int32_t>(p, "robust-iterations", [&](int32_t v) { r->set_max_iterations(v); });
}

absl::Status BuildPSpline(const FilterParams& p, v1::FilterSpec& spec) {
  v1::PSpline* s = spec.mutable_pspline();
  if (const std::string* m = Find(p, "control-points");
      m != nullptr && absl::StartsWith(*m, "auto")) {
    return Refused("control-points", *m,
                   "a P-spline chooses lambda, not m; give a number, or leave it out for the "
                   "server's rule");
  }
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "degree", [&](int32_t v) { s->set_degree(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetInt<int64_t>(p, "control-points", [&](int64_t v) { s->set_control_points(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetInt<int32_t>(p, "penalty-order", [&](int32_t v) { s->set_penalty_order(v); }));
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "lambda", [&](double v) { s->set_lambda(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetLambdaCriterion(p, [&](v1::LambdaCriterion c) { s->set_criterion(c); }));
  return SetInt<int32_t>(p, "derivatives", [&](int32_t v) { s->set_derivatives(v); });
}

absl::Status BuildWhittaker(const FilterParams& p, v1::FilterSpec& spec) {
  v1::Whittaker* w = spec.mutable_whittaker();
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "penalty-order", [&](int32_t v) { w->set_order(v); }));
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "lambda", [&](double v) { w->set_lambda(v); }));
  return SetLambdaCriterion(p, [&](v1::LambdaCriterion c) { w->set_criterion(c); });
}

absl::Status BuildButterworth(const FilterParams& p, v1::FilterSpec& spec) {
  v1::Butterworth* b = spec.mutable_butterworth();
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "order", [&](int32_t v) { b->set_order(v); }));
  return SetDouble(p, "cutoff", [&](double v) { b->set_cutoff_hz(v); });
}

absl::Status BuildSavitzkyGolay(const FilterParams& p, v1::FilterSpec& spec) {
  v1::SavitzkyGolay* g = spec.mutable_savitzky_golay();
  SMOOTHD_RETURN_IF_ERROR(SetInt<int32_t>(p, "window", [&](int32_t v) { g->set_window(v); }));
  return SetInt<int32_t>(p, "polyorder", [&](int32_t v) { g->set_polyorder(v); });
}

absl::Status BuildOneEuro(const FilterParams& p, v1::FilterSpec& spec) {
  v1::OneEuro* e = spec.mutable_one_euro();
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "min-cutoff", [&](double v) { e->set_min_cutoff(v); }));
  SMOOTHD_RETURN_IF_ERROR(SetDouble(p, "beta", [&](double v) { e->set_beta(v); }));
  return SetDouble(p, "d-cutoff", [&](double v) { e->set_d_cutoff(v); });
}

absl::Status BuildConstantVelocity(const FilterParams& p, v1::FilterSpec& spec) {
  v1::ConstantVelocityKalman* k = spec.mutable_constant_velocity();
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "measurement-noise", [&](double v) { k->set_measurement_noise(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "process-noise", [&](double v) { k->set_process_noise(v); }));
  return SetSwitch(p, "forward-only", [&](bool v) { k->set_forward_only(v); });
}

absl::Status BuildKalman(const FilterParams& p, v1::FilterSpec& spec) {
  v1::Kalman* k = spec.mutable_kalman();
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "measurement-error", [&](double v) { k->set_measurement_error(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "initial-estimate-error", [&](double v) { k->set_initial_estimate_error(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "process-noise", [&](double v) { k->set_process_noise(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "adaptive-process-noise", [&](double v) { k->set_adaptive_process_noise(v); }));
  SMOOTHD_RETURN_IF_ERROR(
      SetDouble(p, "initial-estimate", [&](double v) { k->set_initial_estimate(v); }));
  return SetConvention(p, [&](v1::Convention c) { k->set_convention(c); });
}

bool Reads(const FilterDef& f, absl::string_view key) {
  for (const char* k : f.keys) {
    if (key == k) return true;
  }
  return false;
}

const FilterDef* FindFilter(const std::string& name) {
  for (const FilterDef& f : Filters()) {
    if (name == f.name) return &f;
    for (const char* alias : f.aliases) {
      if (name == alias) return &f;
    }
  }
  return nullptr;
}

// "--cutoff: not a parameter of bspline (butterworth reads it)": says where the flag belongs.
absl::Status NotRead(const std::string& key, const FilterDef& filter) {
  std::vector<std::string> readers;
  for (const FilterDef& f : Filters()) {
    if (Reads(f, key)) readers.push_back(f.name);
  }
  const std::string where = readers.empty()
                                ? "no filter reads it"
                                : absl::StrCat(absl::StrJoin(readers, " and "),
                                               readers.size() > 1 ? " read it" : " reads it");
  return absl::InvalidArgumentError(
      absl::StrCat(key, ": not a parameter of ", filter.name, " (", where, ")"));
}

}  // namespace

const std::vector<FilterDef>& Filters() {
  static const std::vector<FilterDef>* const filters = new std::vector<FilterDef>{
      {"none", {}, {}, true, BuildNone},
      {"moving_average",
       {"moving-average", "ma"},
       {"window", "window-type", "convention"},
       true,
       BuildMovingAverage},
      {"bspline",
       {"b-spline"},
       {"control-points", "control-points-per-second", "sm1-band", "min-control-points",
        "max-control-points", "degree", "derivatives", "gap-penalty", "gap-curvature-weight",
        "robust", "robust-tuning", "robust-iterations"},
       false,
       BuildBSpline},
      {"pspline",
       {"p-spline"},
       {"control-points", "degree", "penalty-order", "lambda", "criterion", "derivatives"},
       false,
       BuildPSpline},
      {"whittaker", {}, {"penalty-order", "lambda", "criterion"}, false, BuildWhittaker},
      {"butterworth", {}, {"order", "cutoff"}, false, BuildButterworth},
      {"savitzky_golay",
       {"savitzky-golay", "savgol"},
       {"window", "polyorder"},
       false,
       BuildSavitzkyGolay},
      {"one_euro", {"one-euro", "1euro"}, {"min-cutoff", "beta", "d-cutoff"}, true, BuildOneEuro},
      {"constant_velocity",
       {"constant-velocity", "cv"},
       {"measurement-noise", "process-noise", "forward-only"},
       true,
       BuildConstantVelocity},
      {"kalman",
       {},
       {"measurement-error", "initial-estimate-error", "process-noise", "adaptive-process-noise",
        "initial-estimate", "convention"},
       true,
       BuildKalman},
  };
  return *filters;
}

std::string FilterNames(bool streaming_only) {
  std::vector<std::string> names;
  for (const FilterDef& f : Filters()) {
    if (streaming_only && !f.streams) continue;
    std::string name = f.name;
    const char* shorthand = nullptr;  // "ma", "savgol", "1euro", "cv".
    for (const char* alias : f.aliases) {
      if (std::strlen(alias) < std::strlen(shorthand ? shorthand : f.name)) shorthand = alias;
    }
    if (shorthand != nullptr) absl::StrAppend(&name, " (", shorthand, ")");
    names.push_back(name);
  }
  return absl::StrJoin(names, ", ");
}

absl::StatusOr<v1::FilterSpec> BuildFilterSpec(const std::string& name,
                                               const FilterParams& params) {
  const FilterDef* filter = FindFilter(name);
  if (filter == nullptr) {
    return Refused("filter", name, absl::StrCat("expected ", FilterNames(false)));
  }
  for (const auto& [key, value] : params) {
    if (!Reads(*filter, key)) return NotRead(key, *filter);
  }
  v1::FilterSpec spec;
  SMOOTHD_RETURN_IF_ERROR(filter->build(params, spec));
  return spec;
}

}  // namespace smoothd::client
