// smoothctl smooth IN OUT: a mocap file through SmoothClip, written back in its format.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/clip_request.h"
#include "client/commands.h"
#include "client/exit_codes.h"
#include "client/formats/file_io.h"
#include "client/formats/mocap_clip.h"
#include "client/progress.h"
#include "client/report/report_page.h"
#include "client/results_table.h"
#include "client/retry.h"

namespace smoothd::client {
namespace {

int Smooth(const Command& cmd) {
  const Args& args = cmd.args;
  const std::string in = cmd.positional(0), out = cmd.positional(1);
  const bool to_stdout = out == kStdioPath;
  absl::StatusOr<std::optional<ClipFormat>> format = OutputFormatFromFlags(out, args);
  if (!format.ok()) return cmd.Fail(kExitUsage, format.status().message());
  absl::StatusOr<RetryPolicy> retry = RetryPolicyFromFlags(args, /*unavailable=*/false);
  if (!retry.ok()) return cmd.Fail(kExitUsage, retry.status().message());
  if (to_stdout && args.Has("derivatives") && args.Get("derivatives") != "0") {
    return cmd.Fail(kExitUsage,
                    "--derivatives writes OUT.velocity.csv beside OUT: give OUT a "
                    "file, not -");
  }
  absl::StatusOr<MocapClip> clip = ReadClipFromFlags(in, args);
  if (!clip.ok()) return cmd.Fail(kExitBadInput, clip.status().message());
  for (const std::string& note : clip->notes) {
    std::fprintf(stderr, "smoothctl smooth: note: %s: %s\n", InputName(in).c_str(), note.c_str());
  }

  if (std::all_of(clip->samples.begin(), clip->samples.end(),
                  [](double v) { return std::isnan(v); })) {
    return cmd.Fail(kExitBadInput, absl::StrCat(InputName(in),
                                                ": no channel has a sample: there "
                                                "is nothing to smooth"));
  }
  // A --rotation-group this clip cannot take is a usage error, found before any call.
  if (absl::Status s = RotationGroupsFor(*clip, cmd.filter).status(); !s.ok()) {
    return cmd.Fail(kExitUsage, s.message());
  }
  Progress progress("smoothing", 2 * clip->frames);
  retry->on_retry = [&](const RetryNotice& notice) {
    progress.Clear();
    std::fprintf(stderr, "smoothctl smooth: %s: %s\n", InputName(in).c_str(),
                 RetryLine(notice).c_str());
  };
  absl::StatusOr<ClipFileResult> file = SmoothClipFile(
      cmd.connection, *clip, cmd.filter, cmd.timeout, [&](int64_t done) { progress.Update(done); },
      *retry);
  progress.Done();
  if (!file.ok()) return cmd.ServerError(file.status());
  for (const std::string& note : file->notes) {
    std::fprintf(stderr, "smoothctl smooth: note: %s: %s\n", InputName(in).c_str(), note.c_str());
  }
  if (!file->unsmoothed.empty()) {
    std::fprintf(stderr,
                 "smoothctl smooth: note: %s: %zu channel(s) have no sample at all, so are not "
                 "smoothed and stay missing: %s\n",
                 InputName(in).c_str(), file->unsmoothed.size(),
                 absl::StrJoin(file->unsmoothed, ", ").c_str());
  }
  const ClipResult* result = &file->result;
  MocapClip smoothed = *clip;
  smoothed.samples = result->samples;
  if (args.Has("keep-gaps")) KeepGaps(*clip, smoothed.samples);
  if (absl::Status s = WriteClip(smoothed, out, *format); !s.ok()) return cmd.WriteError(s);
  if (args.Has("report")) {
    const std::filesystem::path path =
        std::filesystem::path(args.Get("report")) /
        std::filesystem::path(DefaultReportPath(to_stdout ? "smoothd" : out)).filename();
    std::error_code error;
    std::filesystem::create_directories(args.Get("report"), error);
    ReportInput report;
    report.original = &*clip;
    report.smoothed = &smoothed.samples;
    report.velocity = &result->velocity;
    report.acceleration = &result->acceleration;
    report.summary = &result->summary;
    report.original_name = InputName(in);
    report.smoothed_name = OutputName(out);
    report.made_by = absl::StrCat("smoothed by smoothd at ", file->result.peer, " with ",
                                  cmd.filter.filter.ShortDebugString());
    absl::StatusOr<std::string> page = ReportHtml(report);
    if (!page.ok()) return cmd.Fail(kExitBadInput, page.status().message());
    if (absl::Status s = WriteFileBytes(path.string(), *page); !s.ok()) return cmd.WriteError(s);
    std::fprintf(stderr, "smoothctl smooth: report: %s\n", path.string().c_str());
  }
  for (auto [values, suffix] : {std::pair{&result->velocity, ".velocity.csv"},
                                std::pair{&result->acceleration, ".acceleration.csv"}}) {
    if (values->empty()) continue;
    if (absl::Status s = WriteDerivativeCsv(*clip, *values, out + suffix); !s.ok()) {
      return cmd.WriteError(s);
    }
  }
  // With OUT -, stdout carries the clip: the report goes to stderr.
  FILE* report = to_stdout ? stderr : stdout;
  const v1::ClipSummary& summary = result->summary;
  const int64_t rotations_needing_review = RotationsNeedingReview(summary.rotations());
  if (args.Has("json")) {
    std::fprintf(report, "%s", ToJson(summary).c_str());
  } else {
    std::fprintf(report, "%s: %lld frames x %lld channels at %g Hz -> %s\n%s%s",
                 InputName(in).c_str(), static_cast<long long>(clip->frames),
                 static_cast<long long>(clip->channels.size()), clip->frame_rate,
                 OutputName(out).c_str(), ResultsTable(summary.results()).c_str(),
                 RotationsTable(summary.rotations()).c_str());
    if (summary.channels_needing_review() > 0 || rotations_needing_review > 0) {
      std::fprintf(
          report,
          "%s may be over-smoothed (%%SM1 above the review threshold): check them, or "
          "smooth less (more control points, a smaller window).\n",
          ReviewCount(summary.channels_needing_review(), rotations_needing_review).c_str());
    }
  }
  if (args.Has("strict") &&
      (summary.channels_needing_review() > 0 || rotations_needing_review > 0)) {
    return kExitNeedsReview;
  }
  return kExitOk;
}

}  // namespace

Subcommand SmoothSubcommand() {
  Subcommand s;
  s.name = "smooth";
  s.summary = "Smooth a mocap file (C3D, TRC, MOT, BVH, ASF/AMC, CSV) with SmoothClip.";
  s.usage =
      "Usage: smoothctl smooth IN OUT [flags]\n\n"
      "Smooths the mocap file IN (C3D, TRC, MOT, BVH, ASF/AMC or CSV) with smoothd's\n"
      "SmoothClip and writes OUT in IN's format (or the one OUT's extension or --format\n"
      "names), keeping all that is not smoothed: a C3D is written back over its own\n"
      "bytes (parameters, events, analog data kept); markers convert to TRC or CSV.\n"
      "IN and OUT may be - (stdin, stdout; --format names the format). OUT is written\n"
      "whole or not at all. Prints the per-channel metrics (SM1, SM2, their % change,\n"
      "deviation, review flag) and what the server chose or did per channel\n"
      "(control points, lambda and effective dof, the automatic choice, robust\n"
      "outliers, gaps and how they were filled). --derivatives 1|2 with a B-spline or\n"
      "P-spline also writes OUT.velocity.csv (and OUT.acceleration.csv), per second.\n"
      "The joints a BVH or ASF/AMC file defines (three rotation channels) are smoothed\n"
      "as rotations, not angle by angle (--rotations channels: each channel alone), and\n"
      "their geodesic metrics printed under the table; --rotation-group forms a joint\n"
      "of any clip's channels.\n"
      "--report DIR also writes DIR/OUT.report.html (as smoothctl report, with what the\n"
      "server chose per channel): the motion played back, each channel's plots, the table.\n"
      "A call the server refuses for load (RESOURCE_EXHAUSTED with a retry hint) is\n"
      "sent again after the hinted delay, --retries times at most and within --timeout,\n"
      "each retry said in one line on stderr.\n\n"
      "Examples: smoothctl smooth walk.c3d smooth.c3d --filter butterworth --cutoff 6\n"
      "          smoothctl smooth walk.c3d walk.trc --control-points-per-second 10\n"
      "          smoothctl smooth - - --format csv --filter ma --window 5 < in.csv > out.csv\n"
      "          smoothctl smooth 11_01.amc smooth.amc --filter bspline --control-points 100\n"
      "          smoothctl smooth 11_01.amc smooth.amc --control-points auto:sm1\n"
      "          smoothctl smooth clip.csv out.csv --filter butterworth --cutoff 6\n"
      "          smoothctl smooth 01_01.bvh smooth.bvh --control-points-per-second 10\n"
      "          smoothctl smooth imu.csv out.csv --filter kalman\n"
      "              --rotation-group head=quat-wxyz:head.w,head.x,head.y,head.z\n";
  s.min_positionals = s.max_positionals = 2;
  s.filters = FilterCall::kClip;
  s.flags = ClipInputFlags();
  for (FlagSpec& f : ClipOutputFlags(/*gaps=*/true)) s.flags.push_back(std::move(f));
  s.flags.push_back({"json", "", "Print the summary as JSON instead of the table.", ""});
  s.flags.push_back({"report", "DIR",
                     "Also write DIR/OUT.report.html: playback, plots and the summary (as "
                     "smoothctl report, with what the server chose).",
                     "", false});
  s.flags.push_back({"strict", "", "Exit 1 when a channel or rotation group needs review.", ""});
  s.flags.push_back(RetriesFlag(/*unavailable=*/false));
  s.run = Smooth;
  return s;
}

}  // namespace smoothd::client
