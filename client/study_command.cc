// smoothctl study IN --channel NAME: the paper's whole study (Section 3.2) on any clip's
// channel: Tables 4-7 for both conventions, then the service's other methods ("Beyond the
// paper"), and with --report an HTML page with the tables and figures.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/clip_request.h"
#include "client/commands.h"
#include "client/connection.h"
#include "client/exit_codes.h"
#include "client/formats/mocap_clip.h"
#include "client/results_table.h"
#include "client/study_beyond.h"
#include "client/study_table.h"
#include "client/svg_plot.h"

namespace smoothd::client {
namespace {

enum class Method { kMovingAverage, kBSpline, kKalman };

struct Config {
  Method method;
  std::string convention;  // "paper", "textbook"; "" for the B-spline (one method).
  std::string column;      // Table column: "asym. 2", "597", "0.005".
  v1::FilterSpec filter;
};

// The paper's configurations (Tables 4-7): moving average asym. 2, 3 and sym. 3, 5; cubic
// B-spline with n (the paper's "598"), 200, 100, 50, 25 control points, clipped to the clip;
// Kalman Emea 0.005, 0.01, 0.02.
std::vector<Config> PaperConfigs(int64_t valid_samples) {
  std::vector<Config> configs;
  for (const char* convention : {"paper", "textbook"}) {
    const v1::Convention c =
        std::string(convention) == "paper" ? v1::CONVENTION_PAPER : v1::CONVENTION_TEXTBOOK;
    for (auto [type, window, label] : {std::tuple{v1::WINDOW_TYPE_TRAILING, 2, "asym. 2"},
                                       std::tuple{v1::WINDOW_TYPE_TRAILING, 3, "asym. 3"},
                                       std::tuple{v1::WINDOW_TYPE_CENTERED, 3, "sym. 3"},
                                       std::tuple{v1::WINDOW_TYPE_CENTERED, 5, "sym. 5"}}) {
      Config config{Method::kMovingAverage, convention, label, {}};
      config.filter.mutable_moving_average()->set_window(window);
      config.filter.mutable_moving_average()->set_type(type);
      config.filter.mutable_moving_average()->set_convention(c);
      configs.push_back(config);
    }
  }
  std::vector<int64_t> counts = {valid_samples, 200, 100, 50, 25};
  std::vector<int64_t> used;
  for (int64_t m : counts) {
    m = std::clamp<int64_t>(m, 4, valid_samples);
    if (std::find(used.begin(), used.end(), m) != used.end()) continue;
    used.push_back(m);
    Config config{Method::kBSpline, "", absl::StrCat(m), {}};
    config.filter.mutable_bspline()->set_degree(3);
    config.filter.mutable_bspline()->set_control_points(m);
    configs.push_back(config);
  }
  for (const char* convention : {"paper", "textbook"}) {
    const v1::Convention c =
        std::string(convention) == "paper" ? v1::CONVENTION_PAPER : v1::CONVENTION_TEXTBOOK;
    for (double emea : {0.005, 0.01, 0.02}) {
      Config config{Method::kKalman, convention, absl::StrCat(emea), {}};
      config.filter.mutable_kalman()->set_measurement_error(emea);
      config.filter.mutable_kalman()->set_convention(c);
      configs.push_back(config);
    }
  }
  return configs;
}

const char* MethodName(Method m) {
  switch (m) {
    case Method::kMovingAverage:
      return "MA";
    case Method::kBSpline:
      return "B-spline";
    case Method::kKalman:
      return "Kalman";
  }
  return "";
}

// Table `which` (4: SM1, 5: SM2, 6: %SM1, 7: %SM2): one row per convention, the paper's columns.
StudyTable MakeTable(int which, const std::vector<Config>& configs,
                     const v1::ClipSummary& summary) {
  StudyTable t;
  t.header = {"convention"};
  if (which <= 5) t.header.push_back(which == 4 ? "SM10" : "SM20");
  for (const Config& c : configs) {
    if (c.convention == "textbook") continue;  // The paper row names the columns.
    t.header.push_back(absl::StrCat(MethodName(c.method), " ", c.column));
  }
  for (const char* convention : {"paper", "textbook"}) {
    std::vector<std::string> row = {convention};
    const v1::ChannelMetrics& first = summary.results(0).metrics();
    if (which <= 5) {
      row.push_back(absl::StrFormat("%.2f", which == 4 ? first.sm1_before() : first.sm2_before()));
    }
    for (size_t k = 0; k < configs.size(); ++k) {
      const Config& c = configs[k];
      if (!c.convention.empty() && c.convention != convention) continue;
      const v1::ChannelMetrics& m = summary.results(static_cast<int>(k)).metrics();
      const double v = which == 4   ? m.sm1_after()
                       : which == 5 ? m.sm2_after()
                       : which == 6 ? m.pct_sm1()
                                    : m.pct_sm2();
      row.push_back(
          absl::StrCat(absl::StrFormat("%.2f", v), which == 6 && m.needs_review() ? "*" : ""));
    }
    t.rows.push_back(row);
  }
  return t;
}

const char* const kTitles[] = {
    "Table 4. SM1 (Eq. 9)", "Table 5. SM2 (Eq. 11)",
    "Table 6. %SM1 = 100 (SM10 - SM11) / SM10 (Eq. 10); * above the review threshold",
    "Table 7. %SM2 = 100 (SM20 - SM21) / SM20 (Eq. 12)"};

// One call: the channel copied once per configuration, each copy with its own filter.
v1::ClipHeader StudyHeader(const MocapClip& clip, size_t column,
                           const std::vector<v1::FilterSpec>& filters,
                           const std::optional<double>& review_threshold) {
  v1::ClipHeader header;
  header.set_frame_rate(clip.frame_rate);
  header.set_frame_count(0);  // Buffered: exact max deviation for every B-spline.
  header.mutable_filter()->mutable_none();
  if (review_threshold) header.set_review_max_pct_sm1(*review_threshold);
  for (size_t k = 0; k < filters.size(); ++k) {
    const std::string name = absl::StrCat("config", k);
    v1::Channel* ch = header.add_channels();
    ch->set_name(name);
    ch->set_kind(clip.channels[column].kind);
    v1::ChannelOverride* o = header.add_overrides();
    o->add_channels(name);
    *o->mutable_filter() = filters[k];
  }
  return header;
}

std::vector<double> Copies(const MocapClip& clip, size_t column, size_t copies) {
  const size_t width_in = clip.channels.size();
  std::vector<double> samples(static_cast<size_t>(clip.frames) * copies);
  for (size_t f = 0; f < static_cast<size_t>(clip.frames); ++f) {
    for (size_t k = 0; k < copies; ++k)
      samples[f * copies + k] = clip.samples[f * width_in + column];
  }
  return samples;
}

// Column `k` of a study result (frames x configurations).
std::vector<double> Column(const ClipResult& result, size_t k, size_t width, int64_t frames) {
  std::vector<double> out(static_cast<size_t>(frames));
  for (size_t f = 0; f < out.size(); ++f) out[f] = result.samples[f * width + k];
  return out;
}

absl::Status WriteReport(const std::filesystem::path& dir, const std::string& clip_name,
                         const std::string& channel, const MocapClip& clip, size_t column,
                         const std::vector<Config>& configs, const ClipResult& result,
                         const Beyond& beyond) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": ", ec.message()));
  std::vector<double> original(static_cast<size_t>(clip.frames));
  for (size_t f = 0; f < original.size(); ++f) {
    original[f] = clip.samples[f * clip.channels.size() + column];
  }
  std::string html = absl::StrFormat(
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>smoothd study: %s %s</title>\n"
      "<style>body{font-family:sans-serif;margin:24px;color:#222}table{border-collapse:collapse;"
      "margin:8px 0 24px}td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}"
      "td:first-child,th:first-child{text-align:left}img{margin:4px}</style></head><body>\n"
      "<h1>Smoothing study: %s, channel %s</h1>\n<p>%lld frames at %g Hz. The methods and "
      "configurations of the paper's Section 3.2 (Tables 4-7), in the paper's convention and the "
      "textbook one. signal0_ is the original, signal1_ the smoothed signal.</p>\n",
      HtmlEscape(clip_name), HtmlEscape(channel), HtmlEscape(clip_name), HtmlEscape(channel),
      static_cast<long long>(clip.frames), clip.frame_rate);
  for (int which = 4; which <= 7; ++which) {
    absl::StrAppend(&html, "<h2>", HtmlEscape(kTitles[which - 4]), "</h2>\n",
                    HtmlTable(MakeTable(which, configs, result.summary)));
  }
  absl::StrAppend(&html, "<h2>Figures</h2>\n");
  int figure = 0;
  auto plot = [&](const std::string& title, const std::string& color,
                  const std::vector<double>& smoothed) {
    PlotOptions o;
    o.title = title;
    o.x_step = 1.0 / clip.frame_rate;
    o.y_label = channel;
    const std::string svg = LinePlotSvg(o, {{"signal0_ original", "#888888", original, 1.0},
                                            {"signal1_ smoothed", color, smoothed, 1.4}});
    const std::string name = absl::StrFormat("figure-%02d.svg", ++figure);
    std::ofstream(dir / name) << svg;
    absl::StrAppend(&html, "<img src=\"", name, "\" alt=\"", HtmlEscape(title), "\">\n");
  };
  for (size_t k = 0; k < configs.size(); ++k) {
    const Config& c = configs[k];
    if (c.convention == "textbook" && c.method != Method::kMovingAverage &&
        c.method != Method::kKalman)
      continue;
    plot(absl::StrCat(MethodName(c.method), " ", c.column,
                      c.convention.empty() ? "" : absl::StrCat(" (", c.convention, ")")),
         c.method == Method::kBSpline ? "#c0392b" : "#1f5fbf",
         Column(result, k, configs.size(), clip.frames));
  }
  absl::StrAppend(&html, "<h2>", HtmlEscape(kBeyondTitle), "</h2>\n");
  if (!beyond.result.has_value()) {
    absl::StrAppend(&html, "<p>The server did not run them: ", HtmlEscape(beyond.error), "</p>\n");
  } else {
    absl::StrAppend(
        &html,
        "<p>The parameter is what the server chose (m, lambda) or its default; RMS "
        "dev is in the channel's unit.</p>\n",
        HtmlTable(MakeBeyondTable(beyond.configs, beyond.result->summary, beyond.caps)));
    for (size_t k = 0; k < beyond.configs.size(); ++k) {
      plot(beyond.configs[k].method, "#2e8b57",
           Column(*beyond.result, k, beyond.configs.size(), clip.frames));
    }
  }
  absl::StrAppend(&html, "</body></html>\n");
  std::ofstream out(dir / "index.html");
  out << html;
  if (!out)
    return absl::InvalidArgumentError(
        absl::StrCat((dir / "index.html").string(), ": cannot write"));
  return absl::OkStatus();
}

int Study(const Command& cmd) {
  const Args& args = cmd.args;
  const std::string in = cmd.positional(0);
  absl::StatusOr<MocapClip> clip = ReadClipFromFlags(in, args);
  if (!clip.ok()) return cmd.Fail(kExitBadInput, clip.status().message());
  std::string channel = args.Get("channel");
  size_t column = 0;
  {
    auto named = [&](const std::string& name) {
      return std::find_if(clip->channels.begin(), clip->channels.end(),
                          [&](const MocapChannel& c) { return c.name == name; });
    };
    if (channel.empty())
      channel = named("root.RZ") != clip->channels.end() ? "root.RZ" : clip->channels[0].name;
    auto it = named(channel);
    if (it == clip->channels.end()) {
      return cmd.Fail(kExitUsage,
                      absl::StrFormat("--channel \"%s\": %s has no such channel (it has %s, ...)",
                                      channel, in, clip->channels[0].name));
    }
    column = static_cast<size_t>(it - clip->channels.begin());
  }
  const size_t width_in = clip->channels.size();
  int64_t valid = 0;
  for (int64_t f = 0; f < clip->frames; ++f) {
    if (clip->samples[static_cast<size_t>(f) * width_in + column] ==
        clip->samples[static_cast<size_t>(f) * width_in + column])
      ++valid;
  }
  std::optional<double> review_threshold;
  if (args.Has("review-threshold")) {
    absl::StatusOr<double> t = args.GetDouble("review-threshold");
    if (!t.ok()) return cmd.Fail(kExitUsage, t.status().message());
    review_threshold = *t;
  }
  const std::vector<Config> configs = PaperConfigs(valid);
  std::vector<v1::FilterSpec> filters;
  for (const Config& c : configs) filters.push_back(c.filter);
  Beyond beyond;
  beyond.configs = BeyondConfigs(valid);
  std::vector<v1::FilterSpec> beyond_filters;
  for (const BeyondConfig& c : beyond.configs) beyond_filters.push_back(c.filter);

  const Connection& connection = cmd.connection;
  const std::string& address = connection.address;
  absl::StatusOr<ClipResult> result =
      SmoothClip(connection, StudyHeader(*clip, column, filters, review_threshold),
                 Copies(*clip, column, filters.size()), cmd.timeout);
  if (!result.ok()) return cmd.ServerError(result.status());
  absl::StatusOr<ClipResult> more =
      SmoothClip(connection, StudyHeader(*clip, column, beyond_filters, review_threshold),
                 Copies(*clip, column, beyond_filters.size()), cmd.timeout);
  if (more.ok()) {
    beyond.result = *std::move(more);
    // Only the labels of the default parameters come from here: without it they say "server
    // defaults".
    auto stub = v1::Smoothd::NewStub(connection.channel);
    auto context = connection.Context(cmd.timeout);
    if (!stub->GetCapabilities(context.get(), {}, &beyond.caps).ok()) beyond.caps.Clear();
  } else {
    beyond.error = std::string(more.status().message());
  }
  std::printf("Study of %s, channel %s: %lld frames at %g Hz (smoothd at %s)\n", in.c_str(),
              channel.c_str(), static_cast<long long>(clip->frames), clip->frame_rate,
              address.c_str());
  for (int which = 4; which <= 7; ++which) {
    std::printf("\n%s\n%s", kTitles[which - 4],
                TextOf(MakeTable(which, configs, result->summary)).c_str());
  }
  std::printf("\nThe B-spline has one convention: its columns are the same in both rows.\n");
  for (size_t k = 0; k < configs.size(); ++k) {
    if (configs[k].method == Method::kBSpline &&
        result->summary.results(static_cast<int>(k)).regularized()) {
      std::printf(
          "B-spline %s: the plain fit was singular (uniform knots, m close to n); the gap "
          "penalty kept it well-posed.\n",
          configs[k].column.c_str());
    }
  }
  if (beyond.result.has_value()) {
    std::printf("\n%s\n%s", kBeyondTitle,
                TextOf(MakeBeyondTable(beyond.configs, beyond.result->summary, beyond.caps),
                       /*left_column=*/1)  // The parameter: words.
                    .c_str());
    std::printf(
        "\nThe parameter is what the server chose (m, lambda) or its default; RMS dev is "
        "in the channel's unit.\n");
  } else {
    std::fprintf(stderr, "smoothctl study: beyond the paper: %s (server %s)\n",
                 beyond.error.c_str(), address.c_str());
  }
  if (args.Has("report")) {
    const std::filesystem::path dir = args.Get("report");
    if (absl::Status s = WriteReport(dir, std::filesystem::path(in).filename().string(), channel,
                                     *clip, column, configs, *result, beyond);
        !s.ok()) {
      return cmd.Fail(kExitBadInput, s.message());
    }
    std::printf("Report: %s\n", (dir / "index.html").string().c_str());
  }
  return beyond.result.has_value() ? kExitOk : kExitServer;
}

}  // namespace

Subcommand StudySubcommand() {
  Subcommand s;
  s.name = "study";
  s.summary = "The paper's study on a clip's channel (Tables 4-7), and beyond.";
  s.usage =
      "Usage: smoothctl study IN [--channel NAME] [--report DIR] [flags]\n\n"
      "Runs the paper's study (Section 3.2) on one channel of any clip: moving average\n"
      "(asym. 2, 3; sym. 3, 5), cubic B-spline (n, 200, 100, 50, 25 control points,\n"
      "clipped to the clip) and Kalman (Emea 0.005, 0.01, 0.02), in the paper's\n"
      "convention and the textbook one, and prints Tables 4-7 for it. On CMU 11_01\n"
      "root.RZ the paper-convention moving-average columns equal the paper's.\n\n"
      "Then, beyond the paper, the service's other methods on the same channel, each\n"
      "with its automatic or default parameters: B-spline with m chosen by GCV and by\n"
      "the paper's %SM1 band, P-spline and Whittaker (lambda by GCV), Butterworth\n"
      "(6 Hz), Savitzky-Golay, 1-euro (offline), constant-velocity RTS, and a robust\n"
      "(Huber) B-spline: the parameter used, %SM1, %SM2, RMS deviation, review flag.\n"
      "Everything is computed by the server (SmoothClip).\n\n"
      "Example: smoothctl study 11_01.amc --channel root.RZ --report study/\n";
  s.min_positionals = s.max_positionals = 1;
  s.flags = ClipInputFlags();
  s.flags.push_back(
      {"channel", "NAME", "The channel to study.", "root.RZ if present, else the first", false});
  s.flags.push_back(
      {"report", "DIR", "Also write DIR/index.html with the tables and SVG figures.", ""});
  s.flags.push_back({"review-threshold", "PCT", "%SM1 above which a result is starred.",
                     "server default", false});
  s.run = Study;
  return s;
}

}  // namespace smoothd::client
