// smoothctl's report: one self-contained HTML file (no network at view time) showing what
// smoothing did to a clip: the motion played back (the figure of client/formats/figure.h,
// original and smoothed), each channel's signal, residual, velocity and acceleration with a
// brush to zoom and its gaps, and the summary table, channels needing review first. The page's
// code is client/report/report.html, report.css and report_*.js, built into smoothctl.
//
// The page draws float32 copies of the samples, decimated to the pixels (a min/max per column)
// and redrawn from the samples when zoomed; every number it prints comes from `summary`.
#ifndef SMOOTHD_CLIENT_REPORT_REPORT_PAGE_H_
#define SMOOTHD_CLIENT_REPORT_REPORT_PAGE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/formats/mocap_clip.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

struct ReportInput {
  const MocapClip* original = nullptr;            // As read.
  const std::vector<double>* smoothed = nullptr;  // Its channels, frames x channels.
  // The fit's derivatives, per second (SmoothClip's velocity, acceleration), or empty: the
  // page then differentiates the samples (central differences).
  const std::vector<double>* velocity = nullptr;
  const std::vector<double>* acceleration = nullptr;
  const v1::ClipSummary* summary = nullptr;  // The results shown; their names are channels.
  std::string original_name, smoothed_name;  // As the user named the files.
  std::string made_by;                       // One line: how the smoothed clip was made.
  std::vector<std::string> channels;         // Only these in the per-channel views; empty: all.
};

// INVALID_ARGUMENT naming a --channels entry that is not a channel of the summary.
absl::StatusOr<std::string> ReportHtml(const ReportInput& input);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_REPORT_REPORT_PAGE_H_
