// A line plot as a standalone SVG document: the report's figures (like the paper's 5-11).
#ifndef SMOOTHD_CLIENT_SVG_PLOT_H_
#define SMOOTHD_CLIENT_SVG_PLOT_H_

#include <string>
#include <vector>

namespace smoothd::client {

struct PlotSeries {
  std::string label;           // Legend text.
  std::string color;           // Any SVG color.
  std::vector<double> values;  // One per x step; NaN breaks the line.
  double stroke_width = 1.2;
};

struct PlotOptions {
  std::string title;
  std::string x_label = "time (s)";
  std::string y_label;
  double x_start = 0.0;  // x of values[0].
  double x_step = 1.0;   // x between consecutive values.
  int width = 640;
  int height = 320;
};

// Every series on the same axes, with ticks, a grid and a legend.
std::string LinePlotSvg(const PlotOptions& options, const std::vector<PlotSeries>& series);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_SVG_PLOT_H_
