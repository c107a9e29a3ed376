#include "client/filter_flags.h"

#include <map>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace smoothd::client {
namespace {

// The parameter flags, by name, as (key, value) pairs from flags or a --per-channel spec.
using Params = std::map<std::string, std::string>;

absl::StatusOr<double> Number(const Params& p, const std::string& key) {
  double v = 0;
  if (!absl::SimpleAtod(p.at(key), &v)) {
    return absl::InvalidArgumentError(absl::StrCat(key, " = \"", p.at(key), "\": not a number"));
  }
  return v;
}

absl::StatusOr<long long> Integer(const Params& p, const std::string& key) {
  long long v = 0;
  if (!absl::SimpleAtoi(p.at(key), &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat(key, " = \"", p.at(key), "\": not a whole number"));
  }
  return v;
}

#define SMOOTHD_ASSIGN_OR_RETURN(lhs, expr) \
  auto lhs##_or = (expr);                   \
  if (!lhs##_or.ok()) return lhs##_or.status(); \
  auto lhs = *lhs##_or

absl::StatusOr<v1::Convention> ConventionOf(const std::string& text) {
  if (text == "textbook") return v1::CONVENTION_TEXTBOOK;
  if (text == "paper") return v1::CONVENTION_PAPER;
  return absl::InvalidArgumentError(
      absl::StrCat("convention = \"", text, "\": expected textbook or paper"));
}

absl::StatusOr<v1::FilterSpec> Build(const std::string& name, const Params& p) {
  v1::FilterSpec spec;
  if (name == "none") {
    spec.mutable_none();
  } else if (name == "moving_average" || name == "moving-average" || name == "ma") {
    v1::MovingAverage* ma = spec.mutable_moving_average();
    if (p.count("window")) {
      SMOOTHD_ASSIGN_OR_RETURN(w, Integer(p, "window"));
      ma->set_window(static_cast<int>(w));
    }
    if (p.count("window-type")) {
      const std::string& t = p.at("window-type");
      if (t == "centered" || t == "symmetric") {
        ma->set_type(v1::WINDOW_TYPE_CENTERED);
      } else if (t == "trailing" || t == "asymmetric") {
        ma->set_type(v1::WINDOW_TYPE_TRAILING);
      } else {
        return absl::InvalidArgumentError(
            absl::StrCat("window-type = \"", t, "\": expected centered or trailing"));
      }
    }
    if (p.count("convention")) {
      SMOOTHD_ASSIGN_OR_RETURN(c, ConventionOf(p.at("convention")));
      ma->set_convention(c);
    }
  } else if (name == "bspline" || name == "b-spline") {
    v1::BSpline* b = spec.mutable_bspline();
    if (p.count("degree")) {
      SMOOTHD_ASSIGN_OR_RETURN(d, Integer(p, "degree"));
      b->set_degree(static_cast<int>(d));
    }
    if (p.count("control-points") && p.count("control-points-per-second")) {
      return absl::InvalidArgumentError(
          "control-points and control-points-per-second: give one of them");
    }
    if (p.count("control-points")) {
      SMOOTHD_ASSIGN_OR_RETURN(m, Integer(p, "control-points"));
      b->set_control_points(m);
    } else if (p.count("control-points-per-second")) {
      SMOOTHD_ASSIGN_OR_RETURN(m, Number(p, "control-points-per-second"));
      b->set_control_points_per_second(m);
    } else {
      return absl::InvalidArgumentError(
          "bspline needs --control-points N or --control-points-per-second X");
    }
    if (p.count("derivatives")) {
      SMOOTHD_ASSIGN_OR_RETURN(d, Integer(p, "derivatives"));
      b->set_derivatives(static_cast<int>(d));
    }
  } else if (name == "kalman") {
    v1::Kalman* k = spec.mutable_kalman();
    if (p.count("measurement-error")) {
      SMOOTHD_ASSIGN_OR_RETURN(v, Number(p, "measurement-error"));
      k->set_measurement_error(v);
    }
    if (p.count("initial-estimate-error")) {
      SMOOTHD_ASSIGN_OR_RETURN(v, Number(p, "initial-estimate-error"));
      k->set_initial_estimate_error(v);
    }
    if (p.count("process-noise")) {
      SMOOTHD_ASSIGN_OR_RETURN(v, Number(p, "process-noise"));
      k->set_process_noise(v);
    }
    if (p.count("adaptive-process-noise")) {
      SMOOTHD_ASSIGN_OR_RETURN(v, Number(p, "adaptive-process-noise"));
      k->set_adaptive_process_noise(v);
    }
    if (p.count("convention")) {
      SMOOTHD_ASSIGN_OR_RETURN(c, ConventionOf(p.at("convention")));
      k->set_convention(c);
    }
  } else {
    return absl::InvalidArgumentError(absl::StrCat(
        "filter = \"", name, "\": expected none, moving_average, bspline or kalman"));
  }
  return spec;
}

const char* const kParamFlags[] = {
    "degree", "control-points", "control-points-per-second", "derivatives", "window",
    "window-type", "convention", "measurement-error", "initial-estimate-error", "process-noise",
    "adaptive-process-noise"};

}  // namespace

std::vector<FlagSpec> FilterFlags(const std::string& default_filter) {
  return {
      {"filter", "NAME", "none, moving_average, bspline or kalman.", default_filter},
      {"control-points", "N", "B-spline control points.", ""},
      {"control-points-per-second", "X", "B-spline control points per second of clip.", ""},
      {"degree", "P", "B-spline degree, 1..7.", "3"},
      {"derivatives", "K", "B-spline derivatives to return: 1 velocity, 2 and acceleration.", "0"},
      {"window", "N", "Moving-average window in samples.", "3"},
      {"window-type", "TYPE", "Moving average: centered or trailing.", "centered (trailing for streams)", false},
      {"convention", "NAME", "textbook or paper (moving average, Kalman).", "textbook"},
      {"measurement-error", "E", "Kalman Emea.", "0.01"},
      {"initial-estimate-error", "E", "Kalman Eest at the start.", "Emea", false},
      {"process-noise", "Q", "Kalman process noise per frame.", "1e-4"},
      {"adaptive-process-noise", "Q", "Kalman adaptive process noise.", "0"},
      {"channels", "A,B,...", "Smooth only these channels; the others pass unchanged.", "all", false},
      {"per-channel", "SEL=FILTER[:k=v,...]",
       "Other settings for a channel or kind:rotation|position|other (repeatable).", ""},
      {"review-threshold", "PCT", "%SM1 above which a channel is flagged for review.", "30"},
  };
}

absl::StatusOr<FilterChoice> FilterFromFlags(const Args& args) {
  Params params;
  for (const char* key : kParamFlags) {
    if (args.Has(key)) params[key] = args.Get(key);
  }
  FilterChoice choice;
  absl::StatusOr<v1::FilterSpec> main = Build(args.Get("filter"), params);
  if (!main.ok()) return absl::InvalidArgumentError(absl::StrCat("--", main.status().message()));
  if (args.Has("channels")) {
    choice.filter.mutable_none();
    v1::ChannelOverride o;
    for (absl::string_view name : absl::StrSplit(args.Get("channels"), ',', absl::SkipEmpty())) {
      o.add_channels(std::string(name));
    }
    *o.mutable_filter() = *main;
    choice.overrides.push_back(std::move(o));
  } else {
    choice.filter = *main;
  }
  for (const std::string& per : args.GetAll("per-channel")) {
    const size_t eq = per.find('=');
    if (eq == std::string::npos || eq == 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--per-channel \"", per, "\": expected SELECTOR=FILTER[:key=value,...]"));
    }
    const std::string selector = per.substr(0, eq);
    std::vector<std::string> parts = absl::StrSplit(per.substr(eq + 1), absl::MaxSplits(':', 1));
    Params own;
    if (parts.size() == 2) {
      for (absl::string_view kv : absl::StrSplit(parts[1], ',', absl::SkipEmpty())) {
        std::vector<std::string> pair = absl::StrSplit(kv, absl::MaxSplits('=', 1));
        if (pair.size() != 2) {
          return absl::InvalidArgumentError(
              absl::StrCat("--per-channel \"", per, "\": \"", kv, "\" is not key=value"));
        }
        own[pair[0]] = pair[1];
      }
    }
    absl::StatusOr<v1::FilterSpec> spec = Build(parts[0], own);
    if (!spec.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--per-channel \"", per, "\": ", spec.status().message()));
    }
    v1::ChannelOverride o;
    if (selector.rfind("kind:", 0) == 0) {
      const std::string kind = selector.substr(5);
      if (kind == "rotation") o.set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
      else if (kind == "position") o.set_kind(v1::CHANNEL_KIND_POSITION);
      else if (kind == "other") o.set_kind(v1::CHANNEL_KIND_OTHER);
      else {
        return absl::InvalidArgumentError(absl::StrCat(
            "--per-channel \"", per, "\": kind \"", kind, "\": expected rotation, position or other"));
      }
    } else {
      o.add_channels(selector);
    }
    *o.mutable_filter() = *spec;
    choice.overrides.push_back(std::move(o));
  }
  if (args.Has("review-threshold")) {
    absl::StatusOr<double> t = args.GetDouble("review-threshold");
    if (!t.ok()) return t.status();
    choice.has_review_threshold = true;
    choice.review_threshold = *t;
  }
  return choice;
}

}  // namespace smoothd::client
