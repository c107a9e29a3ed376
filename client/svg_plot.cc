#include "client/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace smoothd::client {
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// About five round tick values covering [lo, hi].
std::vector<double> Ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5;
  const double magnitude = std::pow(10, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * span; t += step) ticks.push_back(t);
  return ticks;
}

}  // namespace

std::string LinePlotSvg(const PlotOptions& o, const std::vector<PlotSeries>& series) {
  const double left = 64, right = 16, top = 28, bottom = 42;
  const double plot_w = o.width - left - right, plot_h = o.height - top - bottom;
  size_t n = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const PlotSeries& s : series) {
    n = std::max(n, s.values.size());
    for (double v : s.values) {
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!(hi > lo)) {  // Empty or constant: a unit band around it.
    lo = std::isfinite(lo) ? lo - 0.5 : 0;
    hi = lo + 1;
  }
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  const double x0 = o.x_start, x1 = o.x_start + o.x_step * static_cast<double>(n > 1 ? n - 1 : 1);
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * plot_w; };
  auto py = [&](double y) { return top + (hi - y) / (hi - lo) * plot_h; };

  std::string svg = absl::StrFormat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" "
      "fill=\"white\"/>\n<text x=\"%g\" y=\"17\" font-size=\"13\">%s</text>\n",
      o.width, o.height, o.width, o.height, left, Escape(o.title));
  for (double t : Ticks(lo, hi)) {
    absl::StrAppendFormat(
        &svg,
        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#e4e4e4\"/>"
        "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
        left, py(t), left + plot_w, py(t), left - 5, py(t) + 4, t);
  }
  for (double t : Ticks(x0, x1)) {
    absl::StrAppendFormat(
        &svg,
        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#e4e4e4\"/>"
        "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n",
        px(t), top, px(t), top + plot_h, px(t), top + plot_h + 15, t);
  }
  absl::StrAppendFormat(
      &svg,
      "<rect x=\"%g\" y=\"%g\" width=\"%g\" height=\"%g\" fill=\"none\" "
      "stroke=\"#888\"/>\n<text x=\"%g\" y=\"%d\" text-anchor=\"middle\">%s</text>\n"
      "<text transform=\"translate(14 %g) rotate(-90)\" text-anchor=\"middle\">%s</text>\n",
      left, top, plot_w, plot_h, left + plot_w / 2, o.height - 8, Escape(o.x_label),
      top + plot_h / 2, Escape(o.y_label));
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    std::string points;
    auto flush = [&] {
      if (points.empty()) return;
      absl::StrAppendFormat(&svg,
                            "<polyline class=\"series\" fill=\"none\" stroke=\"%s\" "
                            "stroke-width=\"%g\" points=\"%s\"/>\n",
                            s.color, s.stroke_width, points);
      points.clear();
    };
    for (size_t i = 0; i < s.values.size(); ++i) {
      if (std::isnan(s.values[i])) {
        flush();
        continue;
      }
      absl::StrAppendFormat(&points, "%.1f,%.1f ",
                            px(o.x_start + o.x_step * static_cast<double>(i)), py(s.values[i]));
    }
    flush();
    const double ly = top + 14 + 14 * static_cast<double>(k);
    absl::StrAppendFormat(&svg,
                          "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                          "stroke-width=\"2\"/><text x=\"%g\" y=\"%g\">%s</text>\n",
                          left + plot_w - 150, ly - 4, left + plot_w - 130, ly - 4, s.color,
                          left + plot_w - 125, ly, Escape(s.label));
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace smoothd::client
