#include "server/capabilities.h"

#include <initializer_list>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/filters/butterworth.h"
#include "core/filters/kalman.h"
#include "core/filters/kalman_cv.h"
#include "core/filters/moving_average.h"
#include "core/filters/one_euro.h"
#include "core/filters/savitzky_golay.h"
#include "core/linalg/difference_penalty.h"
#include "core/penalized/pspline.h"
#include "core/penalized/whittaker.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_basis.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"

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
      "Moving average (paper Section 2.1): centered (offline) or trailing (causal) window.", true,
      true);
  Add(mavg, {"window",
             "int",
             Num(ma.window),
             1,
             std::nullopt,
             false,
             {},
             "Samples in the window; odd when centered; at most the clip's frames."});
  Add(mavg, {"type",
             "enum",
             "WINDOW_TYPE_CENTERED offline, WINDOW_TYPE_TRAILING streaming",
             std::nullopt,
             std::nullopt,
             false,
             {"WINDOW_TYPE_CENTERED", "WINDOW_TYPE_TRAILING"},
             "Centered (the paper's symmetric) or trailing (asymmetric, causal)."});
  Add(mavg, {"convention",
             "enum",
             "CONVENTION_TEXTBOOK",
             std::nullopt,
             std::nullopt,
             false,
             {"CONVENTION_TEXTBOOK", "CONVENTION_PAPER"},
             "Textbook (windows truncated at the ends) or the paper's in-place average "
             "(offline only)."});

  const BSplineParams bs;
  v1::FilterInfo& bspline = NewFilter(
      caps, "bspline",
      "Least-squares B-spline (paper Section 2.2): smooth to the degree, fills gaps, gives "
      "velocities and accelerations.",
      true, false);
  Add(bspline,
      {"degree", "int", Num(bs.degree), 1, kMaxBSplineDegree, false, {}, "Polynomial degree p."});
  Add(bspline, {"control_points",
                "int",
                "required",
                std::nullopt,
                std::nullopt,
                false,
                {},
                "Control points m: degree + 1 <= m <= the valid samples of every channel."});
  Add(bspline, {"control_points_per_second",
                "double",
                "(or this)",
                0,
                std::nullopt,
                true,
                {},
                "Control points per second of clip, rounded."});
  const AutoControlPointsParams ac;
  Add(bspline, {"auto_control_points.criterion",
                "enum",
                "CONTROL_POINT_CRITERION_GCV",
                std::nullopt,
                std::nullopt,
                false,
                {"CONTROL_POINT_CRITERION_GCV", "CONTROL_POINT_CRITERION_SM1_BAND"},
                "(or this) m chosen per channel: by generalized cross-validation, or so that "
                "%SM1 falls in [min_pct_sm1, max_pct_sm1]."});
  Add(bspline, {"auto_control_points.min_pct_sm1",
                "double",
                Num(ac.min_pct_sm1),
                0,
                100,
                false,
                {},
                "SM1_BAND: the band's lower end (the paper's 10 %)."});
  Add(bspline, {"auto_control_points.max_pct_sm1",
                "double",
                Num(ac.max_pct_sm1),
                0,
                100,
                false,
                {},
                "SM1_BAND: the band's upper end (the paper's 15 %)."});
  Add(bspline, {"auto_control_points.min_control_points",
                "int",
                "degree + 1",
                0,
                std::nullopt,
                false,
                {},
                "The smallest m tried."});
  Add(bspline, {"auto_control_points.max_control_points",
                "int",
                "half the valid samples",
                0,
                std::nullopt,
                false,
                {},
                "The largest m tried."});
  const RobustParams rp;
  Add(bspline, {"robust.loss",
                "enum",
                "ROBUST_LOSS_HUBER",
                std::nullopt,
                std::nullopt,
                false,
                {"ROBUST_LOSS_HUBER", "ROBUST_LOSS_TUKEY"},
                "When robust is set: iteratively reweighted least squares that ignores spikes."});
  Add(bspline, {"robust.tuning",
                "double",
                "1.345 (Huber), 4.685 (Tukey)",
                0,
                std::nullopt,
                true,
                {},
                "In units of the residuals' robust scale (1.4826 MAD)."});
  Add(bspline, {"robust.max_iterations",
                "int",
                Num(rp.max_iterations),
                1,
                std::nullopt,
                false,
                {},
                "Reweighting passes at most."});
  Add(bspline, {"derivatives",
                "int",
                "0",
                0,
                2,
                false,
                {},
                "0 none, 1 velocity, 2 velocity and acceleration (per second)."});
  Add(bspline, {"gap_penalty",
                "double",
                Num(bs.gap_penalty),
                0,
                std::nullopt,
                true,
                {},
                "Floor: relative weight of the control points' second-difference penalty of a "
                "fit regularized by its gaps."});
  Add(bspline, {"gap_curvature_weight",
                "double",
                Num(bs.gap_curvature_weight),
                0,
                1e8,
                false,
                {},
                "Weight (a sample's is 1) of the curve's second differences across missing "
                "frames, where a gap empties a knot span: the fill is the smoothest curve."});

  const KalmanParams k;
  v1::FilterInfo& kalman =
      NewFilter(caps, "kalman", "Scalar Kalman filter per channel (paper Section 2.3, Eqs. 6-8).",
                true, true);
  Add(kalman, {"measurement_error",
               "double",
               Num(k.measurement_error),
               0,
               std::nullopt,
               true,
               {},
               "Emea, in squared signal units."});
  Add(kalman, {"initial_estimate_error",
               "double",
               absl::StrCat("measurement_error (textbook), ", KalmanParams::kPaperEstimateError,
                            " (paper)"),
               0,
               std::nullopt,
               true,
               {},
               "Eest at the first step."});
  Add(kalman, {"process_noise",
               "double",
               Num(k.process_noise),
               0,
               std::nullopt,
               false,
               {},
               "q added to Eest every frame (textbook convention)."});
  Add(kalman, {"adaptive_process_noise",
               "double",
               Num(k.adaptive_process_noise),
               0,
               std::nullopt,
               false,
               {},
               "q_a x |EST_t - EST_t-1| added to Eest (textbook)."});
  Add(kalman, {"initial_estimate",
               "double",
               "the first valid measurement",
               std::nullopt,
               std::nullopt,
               false,
               {},
               "The estimate before the first measurement."});
  Add(kalman, {"convention",
               "enum",
               "CONVENTION_TEXTBOOK",
               std::nullopt,
               std::nullopt,
               false,
               {"CONVENTION_TEXTBOOK", "CONVENTION_PAPER"},
               "Textbook (with process noise) or the paper's constant gain (Eest held)."});

  const PSplineParams ps;
  v1::FilterInfo& pspline = NewFilter(
      caps, "pspline",
      "P-spline (Eilers & Marx 1996): many knots and a difference penalty on the control points, "
      "lambda chosen per channel by GCV or leave-one-out; fills gaps.",
      true, false);
  Add(pspline,
      {"degree", "int", Num(ps.degree), 1, kMaxBSplineDegree, false, {}, "Polynomial degree p."});
  Add(pspline,
      {"control_points",
       "int",
       absl::StrCat(PSplineParams::kDefaultKnotsPerSecond, " knot spans a second + degree"),
       0,
       std::nullopt,
       false,
       {},
       "Control points; 0 for the default rule."});
  Add(pspline, {"penalty_order",
                "int",
                Num(ps.penalty_order),
                1,
                kMaxDifferenceOrder,
                false,
                {},
                "d, the order of the differences penalized."});
  Add(pspline, {"lambda",
                "double",
                "chosen by criterion",
                0,
                std::nullopt,
                true,
                {},
                "The penalty weight; set to fix it."});
  Add(pspline, {"criterion",
                "enum",
                "LAMBDA_CRITERION_GCV",
                std::nullopt,
                std::nullopt,
                false,
                {"LAMBDA_CRITERION_GCV", "LAMBDA_CRITERION_LEAVE_ONE_OUT"},
                "How lambda is chosen when not given."});
  Add(pspline, {"derivatives",
                "int",
                "0",
                0,
                2,
                false,
                {},
                "0 none, 1 velocity, 2 velocity and acceleration (per second)."});

  const WhittakerParams wh;
  v1::FilterInfo& whittaker = NewFilter(
      caps, "whittaker",
      "Whittaker smoother (Eilers 2003): penalized least squares on the samples, lambda chosen "
      "per channel by GCV or leave-one-out; fills gaps.",
      true, false);
  Add(whittaker, {"order",
                  "int",
                  Num(wh.order),
                  1,
                  kMaxDifferenceOrder,
                  false,
                  {},
                  "d, the order of the differences penalized."});
  Add(whittaker, {"lambda",
                  "double",
                  "chosen by criterion",
                  0,
                  std::nullopt,
                  true,
                  {},
                  "The penalty weight (per sample); set to fix it."});
  Add(whittaker, {"criterion",
                  "enum",
                  "LAMBDA_CRITERION_GCV",
                  std::nullopt,
                  std::nullopt,
                  false,
                  {"LAMBDA_CRITERION_GCV", "LAMBDA_CRITERION_LEAVE_ONE_OUT"},
                  "How lambda is chosen when not given."});

  const ButterworthParams bw;
  v1::FilterInfo& butterworth = NewFilter(
      caps, "butterworth",
      "Zero-phase Butterworth low-pass, scipy.signal.filtfilt(butter(order, cutoff)): odd "
      "padding of 3 (order + 1) samples (frames - 1 on shorter clips); gaps interpolated.",
      true, false);
  Add(butterworth, {"order",
                    "int",
                    Num(bw.order),
                    1,
                    ButterworthParams::kMaxOrder,
                    false,
                    {},
                    "Of the designed filter; forward-backward doubles it."});
  Add(butterworth, {"cutoff_hz",
                    "double",
                    Num(bw.cutoff_hz),
                    0,
                    std::nullopt,
                    true,
                    {},
                    "Below half the frame rate."});

  const SavitzkyGolayParams sg;
  v1::FilterInfo& savgol = NewFilter(
      caps, "savitzky_golay",
      "Savitzky-Golay, scipy.signal.savgol_filter(mode='interp'); gaps interpolated.", true, false);
  Add(savgol, {"window",
               "int",
               Num(sg.window),
               1,
               std::nullopt,
               false,
               {},
               "Odd samples, > polyorder, at most the clip's frames."});
  Add(savgol, {"polyorder",
               "int",
               Num(sg.polyorder),
               0,
               std::nullopt,
               false,
               {},
               "The local polynomial's degree."});

  const OneEuroParams oe;
  v1::FilterInfo& one_euro = NewFilter(
      caps, "one_euro",
      "The 1-euro filter (Casiez, Roussel & Vogel 2012): adaptive low-pass, little lag when "
      "moving fast; needs the frame rate.",
      true, true);
  Add(one_euro, {"min_cutoff",
                 "double",
                 Num(oe.min_cutoff),
                 0,
                 std::nullopt,
                 true,
                 {},
                 "Hz: the cutoff at rest."});
  Add(one_euro, {"beta",
                 "double",
                 Num(oe.beta),
                 0,
                 std::nullopt,
                 false,
                 {},
                 "Cutoff increase per unit of speed."});
  Add(one_euro, {"d_cutoff",
                 "double",
                 Num(oe.d_cutoff),
                 0,
                 std::nullopt,
                 true,
                 {},
                 "Hz: of the speed estimate's low-pass."});

  const ConstantVelocityParams cv;
  v1::FilterInfo& constant_velocity = NewFilter(
      caps, "constant_velocity",
      "Constant-velocity Kalman filter (position and velocity, white-noise acceleration); "
      "offline followed by the Rauch-Tung-Striebel smoother; needs the frame rate.",
      true, true);
  Add(constant_velocity, {"measurement_noise",
                          "double",
                          Num(cv.measurement_noise),
                          0,
                          std::nullopt,
                          true,
                          {},
                          "Standard deviation of a sample."});
  Add(constant_velocity, {"process_noise",
                          "double",
                          Num(cv.process_noise),
                          0,
                          std::nullopt,
                          true,
                          {},
                          "Acceleration spectral density q, unit^2/s^3."});
  Add(constant_velocity, {"forward_only",
                          "bool",
                          "false",
                          std::nullopt,
                          std::nullopt,
                          false,
                          {},
                          "SmoothClip: the causal filter without the smoother."});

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
