// smoothctl report IN SMOOTHED: the HTML report (client/report/report_page.h) of a clip and a
// smoothed file of it, measured as the server measures a call (client/report/clip_compare.h).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/clip_request.h"
#include "client/commands.h"
#include "client/exit_codes.h"
#include "client/formats/file_io.h"
#include "client/formats/mocap_clip.h"
#include "client/report/clip_compare.h"
#include "client/report/report_page.h"
#include "client/rotation_flags.h"
#include "core/signal/metrics.h"

namespace smoothd::client {

std::string DefaultReportPath(const std::string& smoothed) {
  std::filesystem::path path(smoothed == kStdioPath ? "smoothd" : smoothed);
  return path.replace_extension(".report.html").string();
}

namespace {

int Report(const Command& cmd) {
  const Args& args = cmd.args;
  const std::string in = cmd.positional(0), out = cmd.positional(1);
  if (in == kStdioPath && out == kStdioPath) {
    return cmd.Fail(kExitUsage, "IN and SMOOTHED cannot both be - (stdin)");
  }
  const std::string html = args.Has("html") ? args.Get("html") : DefaultReportPath(out);
  double threshold = ReviewThresholds{}.max_pct_sm1;
  if (args.Has("review-threshold")) {
    absl::StatusOr<double> t = args.GetDouble("review-threshold");
    if (!t.ok()) return cmd.Fail(kExitUsage, t.status().message());
    threshold = *t;
  }
  absl::StatusOr<RotationChoice> rotations = RotationChoiceFromFlags(args);
  if (!rotations.ok()) return cmd.Fail(kExitUsage, rotations.status().message());
  absl::StatusOr<MocapClip> original = ReadClipFromFlags(in, args);
  if (!original.ok()) return cmd.Fail(kExitBadInput, original.status().message());
  absl::StatusOr<MocapClip> smoothed = ReadClipFromFlags(out, args);
  if (!smoothed.ok()) return cmd.Fail(kExitBadInput, smoothed.status().message());
  FilterChoice filter;
  filter.rotations = *rotations;
  absl::StatusOr<std::vector<v1::RotationGroup>> groups = RotationGroupsFor(*original, filter);
  if (!groups.ok()) return cmd.Fail(kExitUsage, groups.status().message());
  absl::StatusOr<v1::ClipSummary> summary = CompareClips(*original, *smoothed, *groups, threshold);
  if (!summary.ok()) {
    return cmd.Fail(kExitBadInput, absl::StrCat(InputName(out), " against ", InputName(in), ": ",
                                                summary.status().message()));
  }
  ReportInput report;
  report.original = &*original;
  report.smoothed = &smoothed->samples;
  report.summary = &*summary;
  report.original_name = InputName(in);
  report.smoothed_name = InputName(out);
  report.made_by = "measured from the two files by smoothctl report";
  if (args.Has("channels")) {
    report.channels = absl::StrSplit(args.Get("channels"), ',', absl::SkipEmpty());
  }
  absl::StatusOr<std::string> page = ReportHtml(report);
  if (!page.ok()) return cmd.Fail(kExitUsage, page.status().message());
  if (absl::Status s = WriteFileBytes(html, *page); !s.ok()) return cmd.WriteError(s);
  std::printf("%s: %lld frames x %zu channels, %lld need review -> %s\n", InputName(out).c_str(),
              static_cast<long long>(original->frames), original->channels.size(),
              static_cast<long long>(summary->channels_needing_review()), html.c_str());
  return kExitOk;
}

}  // namespace

Subcommand ReportSubcommand() {
  Subcommand s;
  s.name = "report";
  s.summary =
      "Write an HTML report of a clip and a smoothed file of it (playback, plots, metrics).";
  s.usage =
      "Usage: smoothctl report IN SMOOTHED [--html FILE] [--channels A,B] [flags]\n\n"
      "Writes one self-contained HTML file (no network needed to view it) comparing the\n"
      "mocap file IN with SMOOTHED, a smoothed file of the same clip in any format\n"
      "smoothctl reads: the motion played back (a BVH or ASF/AMC skeleton, C3D or TRC\n"
      "markers), original and smoothed, the joints or markers needing review in red;\n"
      "each channel's raw and smoothed signal, residual, velocity and acceleration\n"
      "(central differences) with a brush to zoom and its gaps shaded; the per-channel\n"
      "table (SM1, SM2, their %, deviations), channels needing review first, sortable.\n"
      "The metrics are smoothd's (same rule as a SmoothClip call), computed here from\n"
      "the two files; the joints of a BVH or ASF/AMC are measured as rotations.\n"
      "smoothctl smooth IN OUT --report DIR smooths and writes the report at once, with\n"
      "what the server chose per channel (and the fit's derivatives with --derivatives 2).\n\n"
      "Examples: smoothctl report walk.c3d smooth.c3d\n"
      "          smoothctl report 01_01.bvh smooth.bvh --html walk.html --channels "
      "Hips.Zrotation\n";
  s.min_positionals = s.max_positionals = 2;
  s.connects = false;
  s.flags = ClipInputFlags();
  s.flags.push_back({"html", "FILE", "Where to write the report.", "SMOOTHED.report.html", false});
  s.flags.push_back(
      {"channels", "A,B", "Only these channels in the per-channel views.", "all", false});
  s.flags.push_back({"review-threshold", "PCT", "%SM1 above which a channel needs review.",
                     "30 (the server's)", false});
  for (FlagSpec& f : RotationFlags()) s.flags.push_back(std::move(f));
  s.run = Report;
  return s;
}

}  // namespace smoothd::client
