#include "client/filter_flags.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/filter_builders.h"

namespace smoothd::client {
namespace {

// Parameter flags that take no value (a bare "forward-only" in a --per-channel spec).
bool IsSwitch(absl::string_view key) { return key == "forward-only"; }

// The flags, with the filters that read them named in the help. A default is "server default"
// where the flag, absent, leaves the field unset; the number where the client sends it. Streams
// take the same flags: the server, not the client, refuses an offline filter there.
constexpr char kServerDefault[] = "server default";

std::vector<FlagSpec> AllFilterFlags(FilterCall call) {
  auto server = [](const char* name, const char* value, const std::string& help) {
    return FlagSpec{name, value, help, kServerDefault, false};
  };
  return {
      call == FilterCall::kStream
          ? FlagSpec{"filter", "NAME",
                     "A causal filter: " + FilterNames(true) + " (the server refuses the others).",
                     "kalman"}
          : FlagSpec{"filter", "NAME", "The filter: " + FilterNames(false) + ".", "bspline"},
      {"control-points", "N|auto|auto:sm1",
       "B-spline: control points m, or m chosen per channel by GCV (auto) or so that %SM1 falls "
       "in the --sm1-band (auto:sm1); P-spline: m.",
       "B-spline: required; P-spline: server default", false},
      server("control-points-per-second", "X", "B-spline: control points per second of clip."),
      server("sm1-band", "LO,HI", "B-spline auto:sm1: the %SM1 band aimed at, in percent."),
      server("min-control-points", "N", "B-spline auto, auto:sm1: the smallest m tried."),
      server("max-control-points", "N", "B-spline auto, auto:sm1: the largest m tried."),
      server("degree", "P", "B-spline, P-spline: the degree, 1..7."),
      {"derivatives", "K",
       "B-spline, P-spline: also write OUT.velocity.csv (1) and OUT.acceleration.csv (2), per "
       "second.",
       "0"},
      server("gap-penalty", "X",
             "B-spline: the floor penalty's weight on the control points of a fit regularized "
             "by its gaps."),
      server("gap-curvature-weight", "W",
             "B-spline: the weight of the curve's curvature across gaps that empty a knot span "
             "(a sample weighs 1)."),
      {"robust", "huber|tukey", "B-spline: a robust fit (IRLS) that ignores spikes.", "off", false},
      server("robust-tuning", "X",
             "B-spline --robust: the tuning constant, in robust scales (1.4826 MAD)."),
      server("robust-iterations", "N", "B-spline --robust: reweighting passes at most."),
      server("penalty-order", "D", "P-spline, Whittaker: the order of the differences penalized."),
      {"lambda", "X", "P-spline, Whittaker: the penalty weight, fixed.",
       "server default, chosen per channel by --criterion", false},
      server("criterion", "gcv|loo",
             "P-spline, Whittaker: how lambda is chosen (GCV or leave-one-out)."),
      server("order", "N",
             "Butterworth: the designed filter's order (forward-backward doubles it)."),
      server("cutoff", "HZ", "Butterworth: the cutoff frequency, below half the frame rate."),
      server("window", "N", "Moving average, Savitzky-Golay: the window in samples."),
      server("window-type", "centered|trailing",
             "Moving average: centered (offline) or trailing (causal; streams' only window)."),
      server("polyorder", "P", "Savitzky-Golay: the local polynomial's degree."),
      server("convention", "textbook|paper", "Moving average, Kalman: the convention."),
      server("min-cutoff", "HZ", "1-euro (one_euro): the cutoff at rest."),
      server("beta", "X", "1-euro: the cutoff's increase per unit of speed (per unit/s)."),
      server("d-cutoff", "HZ", "1-euro: the cutoff of the speed's own low-pass."),
      server("measurement-error", "E", "Kalman: Emea, a sample's error variance."),
      server("initial-estimate-error", "E", "Kalman: Eest at the start."),
      server("initial-estimate", "X",
             "Kalman: the estimate before the first sample (server: the first valid one)."),
      server("process-noise", "Q",
             "Kalman: q added to Eest every frame (squared units); constant_velocity: the "
             "acceleration's spectral density q (units^2/s^3)."),
      server("adaptive-process-noise", "Q", "Kalman: q_a, adds q_a |EST_t - EST_t-1| to Eest."),
      server("measurement-noise", "S",
             "constant_velocity: a sample's noise standard deviation (not a variance)."),
      {"forward-only", "",
       "constant_velocity in SmoothClip: the causal filter alone, without the RTS smoother (a "
       "stream always is).",
       ""},
      {"raw-rotations", "", "Smooth rotation channels as given (no unwrapping of +-180 crossings).",
       ""},
      {"channels", "A,B,...", "Smooth only these channels; the others pass unchanged.", "all",
       false},
      {"per-channel", "SEL=FILTER[:k=v,...]",
       "Another filter for a channel or kind:rotation|position|other (repeatable).", ""},
      {"review-threshold", "PCT", "%SM1 above which a channel is flagged for review.",
       kServerDefault, false},
  };
}

// Every parameter flag some filter reads.
std::vector<std::string> ParameterKeys() {
  std::vector<std::string> keys;
  for (const FilterDef& f : Filters()) {
    for (const char* k : f.keys) {
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  }
  return keys;
}

// "SEL=FILTER[:key=value,...]" -> (FILTER, its parameters).
absl::Status ParsePerChannel(const std::string& text, std::string& filter, FilterParams& params) {
  std::vector<std::string> parts = absl::StrSplit(text, absl::MaxSplits(':', 1));
  filter = parts[0];
  if (parts.size() < 2) return absl::OkStatus();
  std::string last;
  for (absl::string_view piece : absl::StrSplit(parts[1], ',', absl::SkipEmpty())) {
    const size_t eq = piece.find('=');
    if (eq == absl::string_view::npos) {
      if (IsSwitch(piece)) {
        params[std::string(piece)] = "true";
        last.clear();
      } else if (!last.empty()) {
        absl::StrAppend(&params[last], ",", piece);  // "sm1-band=10,15".
      } else {
        return absl::InvalidArgumentError(absl::StrCat("\"", piece, "\" is not key=value"));
      }
      continue;
    }
    last = std::string(piece.substr(0, eq));
    if (!params.emplace(last, std::string(piece.substr(eq + 1))).second) {
      return absl::InvalidArgumentError(absl::StrCat(last, ": given twice"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<FlagSpec> FilterFlags(FilterCall call) { return AllFilterFlags(call); }

std::string FilterParametersHelp(FilterCall call) {
  const bool stream = call == FilterCall::kStream;
  std::string out = absl::StrCat(
      "Filters and the flags each reads (another filter's flag is an error; an absent one\n"
      "leaves the server's default, see `smoothctl capabilities`",
      stream ? ";\n* offline only: the server refuses it in a stream" : "", "):\n");
  for (const FilterDef& f : Filters()) {
    std::string line =
        absl::StrFormat("  %-18s", absl::StrCat(f.name, stream && !f.streams ? "*" : ""));
    size_t width = line.size();
    if (f.keys.empty()) absl::StrAppend(&line, " (no parameters)");
    for (const char* k : f.keys) {
      const std::string word = absl::StrCat(" --", k);
      if (width + word.size() > 96) {
        absl::StrAppend(&line, "\n", std::string(20, ' '));
        width = 20;
      }
      absl::StrAppend(&line, word);
      width += word.size();
    }
    absl::StrAppend(&out, line, "\n");
  }
  return out;
}

absl::StatusOr<FilterChoice> FilterFromFlags(const Args& args) {
  FilterParams params;
  for (const std::string& key : ParameterKeys()) {
    if (args.Has(key)) params[key] = args.Get(key);
  }
  FilterChoice choice;
  absl::StatusOr<v1::FilterSpec> main = BuildFilterSpec(args.Get("filter"), params);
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
      return absl::InvalidArgumentError(
          absl::StrCat("--per-channel \"", per, "\": expected SELECTOR=FILTER[:key=value,...]"));
    }
    const std::string selector = per.substr(0, eq);
    std::string filter;
    FilterParams own;
    absl::Status parsed = ParsePerChannel(per.substr(eq + 1), filter, own);
    absl::StatusOr<v1::FilterSpec> spec =
        parsed.ok() ? BuildFilterSpec(filter, own) : absl::StatusOr<v1::FilterSpec>(parsed);
    if (!spec.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--per-channel \"", per, "\": ", spec.status().message()));
    }
    v1::ChannelOverride o;
    if (selector.rfind("kind:", 0) == 0) {
      const std::string kind = selector.substr(5);
      if (kind == "rotation")
        o.set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
      else if (kind == "position")
        o.set_kind(v1::CHANNEL_KIND_POSITION);
      else if (kind == "other")
        o.set_kind(v1::CHANNEL_KIND_OTHER);
      else {
        return absl::InvalidArgumentError(absl::StrCat("--per-channel \"", per, "\": kind \"", kind,
                                                       "\": expected rotation, position or other"));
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
  choice.raw_rotations = args.Has("raw-rotations");
  return choice;
}

}  // namespace smoothd::client
