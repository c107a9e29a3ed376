#include "client/report/report_page.h"

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/formats/figure.h"
#include "client/json_quote.h"
#include "client/report/report_assets.h"
#include "client/results_table.h"

namespace smoothd::client {
namespace {

const char* KindName(v1::ChannelKind kind) {
  switch (kind) {
    case v1::CHANNEL_KIND_POSITION:
      return "position";
    case v1::CHANNEL_KIND_ROTATION_DEGREES:
      return "rotation";
    default:
      return "other";
  }
}

std::string Number(double v) {
  if (!std::isfinite(v)) return "null";
  return absl::StrCat(v);
}

std::string Numbers(const double* v, size_t n) {
  std::vector<std::string> parts;
  for (size_t i = 0; i < n; ++i) parts.push_back(Number(v[i]));
  return absl::StrCat("[", absl::StrJoin(parts, ","), "]");
}

// Column `c` of a frame-major matrix as little-endian float32, base64.
std::string Column(const std::vector<double>& samples, size_t width, size_t c) {
  const size_t frames = samples.size() / width;
  std::string bytes(frames * sizeof(float), '\0');
  for (size_t f = 0; f < frames; ++f) {
    const float v = static_cast<float>(samples[f * width + c]);
    std::memcpy(&bytes[f * sizeof(float)], &v, sizeof(float));
  }
  return absl::Base64Escape(bytes);
}

std::string FigureJson(const Figure& figure) {
  const char* kind = figure.kind == Figure::Kind::kSkeleton  ? "skeleton"
                     : figure.kind == Figure::Kind::kMarkers ? "markers"
                                                             : "none";
  std::vector<std::string> nodes;
  for (const FigureNode& n : figure.nodes) {
    auto ops = [](const std::vector<FigureOp>& list) {
      std::vector<std::string> parts;
      for (const FigureOp& op : list) {
        parts.push_back(absl::StrCat("[", op.channel, ",", op.axis, ",", Number(op.scale), "]"));
      }
      return absl::StrCat("[", absl::StrJoin(parts, ","), "]");
    };
    nodes.push_back(
        absl::StrCat("{\"name\":", JsonQuote(n.name), ",\"parent\":", n.parent,
                     ",\"offset\":", Numbers(n.offset.data(), 3),
                     ",\"pre\":", Numbers(n.pre.data(), 9), ",\"post\":", Numbers(n.post.data(), 9),
                     ",\"rot\":", ops(n.rotations), ",\"trans\":", ops(n.translations), "}"));
  }
  return absl::StrCat(
      "{\"kind\":\"", kind, "\",\"ownFrame\":", figure.offset_in_own_frame ? "true" : "false",
      ",\"up\":", figure.up_axis, ",\"nodes\":[", absl::StrJoin(nodes, ",\n"), "]}");
}

// Inside <script>: no "</" may end it early (JSON allows "<\/" in strings).
std::string ScriptSafe(const std::string& text) {
  return absl::StrReplaceAll(text, {{"</", "<\\/"}});
}

std::string HtmlEscape(const std::string& text) {
  return absl::StrReplaceAll(text,
                             {{"&", "&amp;"}, {"<", "&lt;"}, {">", "&gt;"}, {"\"", "&quot;"}});
}

}  // namespace

absl::StatusOr<std::string> ReportHtml(const ReportInput& in) {
  const MocapClip& clip = *in.original;
  const size_t width = clip.channels.size();
  const auto& results = in.summary->results();
  std::map<std::string, size_t> column;
  for (size_t c = 0; c < width; ++c) column[clip.channels[c].name] = c;
  std::set<std::string> wanted(in.channels.begin(), in.channels.end());
  std::set<std::string> in_summary;
  for (const v1::ChannelResult& r : results) in_summary.insert(r.name());
  for (const std::string& name : in.channels) {
    if (!in_summary.contains(name)) {
      return absl::InvalidArgumentError(absl::StrCat("--channels: '", name, "' is not a ",
                                                     column.contains(name) ? "smoothed " : "",
                                                     "channel of ", in.original_name));
    }
  }
  absl::StatusOr<Figure> figure = FigureOf(clip);
  if (!figure.ok()) return figure.status();

  // The columns the page needs: the report's channels and the figure's.
  std::set<size_t> needed;
  const FitCells fit = FitCellsOf(results);
  std::vector<std::string> channels;
  for (int i = 0; i < results.size(); ++i) {
    const v1::ChannelResult& r = results[i];
    const auto c = column.find(r.name());
    if (c == column.end() || (!wanted.empty() && !wanted.contains(r.name()))) continue;
    needed.insert(c->second);
    std::vector<std::string> gaps, chosen;
    for (const v1::Gap& g : r.gaps()) {
      gaps.push_back(absl::StrCat("[", g.first_frame(), ",", g.frame_count(), ",",
                                  g.filled() ? "true" : "false", "]"));
    }
    for (size_t k = 0; k < fit.headers.size(); ++k) {
      chosen.push_back(
          absl::StrCat("[", JsonQuote(fit.headers[k]), ",", JsonQuote(fit.rows[i][k]), "]"));
    }
    channels.push_back(absl::StrCat(
        "{\"name\":", JsonQuote(r.name()), ",\"result\":", i, ",\"column\":", c->second,
        ",\"kind\":\"", KindName(clip.channels[c->second].kind), "\",\"gaps\":[",
        absl::StrJoin(gaps, ","),
        "],\"gapsText\":", JsonQuote(r.gaps_size() > 0 ? GapsSummary(r) : ""), ",\"chosen\":[",
        absl::StrJoin(chosen, ","), "]}"));
  }
  for (const FigureNode& n : figure->nodes) {
    for (const auto* ops : {&n.rotations, &n.translations}) {
      for (const FigureOp& op : *ops) needed.insert(op.channel);
    }
  }
  const bool fit_derivatives =
      in.velocity != nullptr && in.velocity->size() == clip.samples.size() &&
      in.acceleration != nullptr && in.acceleration->size() == clip.samples.size();
  std::string data;
  for (size_t c : needed) {
    absl::StrAppend(&data, "<script type=\"text/plain\" id=\"raw-", c, "\">",
                    Column(clip.samples, width, c),
                    "</script>\n<script type=\"text/plain\" id=\"smooth-", c, "\">",
                    Column(*in.smoothed, width, c), "</script>\n");
    if (fit_derivatives) {
      absl::StrAppend(&data, "<script type=\"text/plain\" id=\"vel-", c, "\">",
                      Column(*in.velocity, width, c),
                      "</script>\n<script type=\"text/plain\" id=\"acc-", c, "\">",
                      Column(*in.acceleration, width, c), "</script>\n");
    }
  }
  std::vector<std::string> names;
  for (const MocapChannel& ch : clip.channels) names.push_back(JsonQuote(ch.name));
  const std::string meta = absl::StrCat(
      "{\"original\":", JsonQuote(in.original_name), ",\"smoothed\":", JsonQuote(in.smoothed_name),
      ",\"madeBy\":", JsonQuote(in.made_by), ",\"frameRate\":", Number(clip.frame_rate),
      ",\"frames\":", clip.frames, ",\"lengthUnit\":", JsonQuote(clip.length_unit),
      ",\"fitDerivatives\":", fit_derivatives ? "true" : "false", ",\n\"columns\":[",
      absl::StrJoin(names, ","), "],\n\"channels\":[", absl::StrJoin(channels, ",\n"),
      "],\n\"figure\":", FigureJson(*figure), ",\n\"summary\":", ToJson(*in.summary), "}");
  const std::string title =
      HtmlEscape(absl::StrCat("smoothd report: ", in.original_name, " vs ", in.smoothed_name));
  return absl::StrReplaceAll(ReportTemplate(), {{"{{TITLE}}", title},
                                                {"{{STYLE}}", ReportStyle()},
                                                {"{{SCRIPT}}", ReportScript()},
                                                {"{{META}}", ScriptSafe(meta)},
                                                {"{{DATA}}", data}});
}

}  // namespace smoothd::client
