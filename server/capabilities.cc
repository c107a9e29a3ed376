#include "server/capabilities.h"

#include <initializer_list>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/bspline_basis.h"
#include "core/bspline_fit.h"
#include "core/kalman.h"
#include "core/moving_average.h"

#ifndef SMOOTHD_VERSION
#define SMOOTHD_VERSION "unknown"
#endif

namespace smoothd::server {
namespace {

struct Param {
  const char* name;
  const char* type;
  std::string default_value;
  std::optional<double> min, max;
  bool min_exclusive = false;
  std::initializer_list<const char*> choices = {};
  const char* description = "";
};

void Add(v1::FilterInfo& info, const Param& p) {
  v1::ParameterInfo* out = info.add_parameters();
  out->set_name(p.name);
  out->set_type(p.type);
  out->set_default_value(p.default_value);
  if (p.min) out->set_min(*p.min);
  if (p.max) out->set_max(*p.max);
  out->set_min_exclusive(p.min_exclusive);
  for (const char* c : p.choices) out->add_choices(c);
  out->set_description(p.description);
}

v1::FilterInfo& NewFilter(v1::Capabilities& caps, const char* name, const char* description,
                          bool offline, bool streaming) {
  v1::FilterInfo* f = caps.add_filters();
  f->set_name(name);
  f->set_description(description);
  f->set_offline(offline);
  f->set_streaming(streaming);
  return *f;
}

std::string Num(double v) { return absl::StrCat(v); }

}  // namespace

v1::Capabilities MakeCapabilities(const ServerLimits& limits) {
  v1::Capabilities caps;
  caps.set_version(SMOOTHD_VERSION);

  NewFilter(caps, "none", "Returns the input unchanged, with its metrics.", true, true);

  const MovingAverageParams ma;
  v1::FilterInfo& mavg = NewFilter(
      caps, "moving_average",
      "Moving average (paper Section 2.1): centered (offline) or trailing (causal) window.",
      true, true);
  Add(mavg, {"window", "int", Num(ma.window), 1, std::nullopt, false, {},
             "Samples in the window; odd when centered; at most the clip's frames."});
  Add(mavg, {"type", "enum", "WINDOW_TYPE_CENTERED offline, WINDOW_TYPE_TRAILING streaming",
             std::nullopt, std::nullopt, false, {"WINDOW_TYPE_CENTERED", "WINDOW_TYPE_TRAILING"},
             "Centered (the paper's symmetric) or trailing (asymmetric, causal)."});
  Add(mavg, {"convention", "enum", "CONVENTION_TEXTBOOK", std::nullopt, std::nullopt, false,
             {"CONVENTION_TEXTBOOK", "CONVENTION_PAPER"},
             "Textbook (windows truncated at the ends) or the paper's in-place average "
             "(offline only)."});

  const BSplineParams bs;
  v1::FilterInfo& bspline = NewFilter(
      caps, "bspline",
      "Least-squares B-spline (paper Section 2.2): smooth to the degree, fills gaps, gives "
      "velocities and accelerations.",
      true, false);
  Add(bspline, {"degree", "int", Num(bs.degree), 1, kMaxBSplineDegree, false, {},
                "Polynomial degree p."});
  Add(bspline, {"control_points", "int", "required", std::nullopt, std::nullopt, false, {},
                "Control points m: degree + 1 <= m <= the valid samples of every channel."});
  Add(bspline, {"control_points_per_second", "double", "(or this)", 0, std::nullopt, true, {},
                "Control points per second of clip, rounded."});
  Add(bspline, {"derivatives", "int", "0", 0, 2, false, {},
                "0 none, 1 velocity, 2 velocity and acceleration (per second)."});
  Add(bspline, {"gap_penalty", "double", Num(bs.gap_penalty), 0, std::nullopt, true, {},
                "Relative weight of the second-difference penalty used where gaps leave knot "
                "spans without enough data."});

  const KalmanParams k;
  v1::FilterInfo& kalman = NewFilter(
      caps, "kalman", "Scalar Kalman filter per channel (paper Section 2.3, Eqs. 6-8).", true,
      true);
  Add(kalman, {"measurement_error", "double", Num(k.measurement_error), 0, std::nullopt, true, {},
               "Emea, in squared signal units."});
  Add(kalman, {"initial_estimate_error", "double",
               absl::StrCat("measurement_error (textbook), ", KalmanParams::kPaperEstimateError,
                            " (paper)"),
               0, std::nullopt, true, {}, "Eest at the first step."});
  Add(kalman, {"process_noise", "double", Num(k.process_noise), 0, std::nullopt, false, {},
               "q added to Eest every frame (textbook convention)."});
  Add(kalman, {"adaptive_process_noise", "double", Num(k.adaptive_process_noise), 0,
               std::nullopt, false, {}, "q_a x |EST_t - EST_t-1| added to Eest (textbook)."});
  Add(kalman, {"initial_estimate", "double", "the first valid measurement", std::nullopt,
               std::nullopt, false, {}, "The estimate before the first measurement."});
  Add(kalman, {"convention", "enum", "CONVENTION_TEXTBOOK", std::nullopt, std::nullopt, false,
               {"CONVENTION_TEXTBOOK", "CONVENTION_PAPER"},
               "Textbook (with process noise) or the paper's constant gain (Eest held)."});

  v1::Limits* l = caps.mutable_limits();
  l->set_max_clip_samples(limits.max_clip_samples);
  l->set_max_channels(limits.max_channels);
  l->set_max_message_bytes(limits.max_message_bytes);
  l->set_max_concurrent_streams(limits.max_concurrent_streams);
  l->set_idle_timeout_seconds(limits.idle_timeout == absl::InfiniteDuration()
                                  ? 0.0
                                  : absl::ToDoubleSeconds(limits.idle_timeout));
  return caps;
}

}  // namespace smoothd::server
