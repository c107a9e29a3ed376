// smoothctl smooth IN OUT: a mocap file through SmoothClip, written back in its format.
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/clip_request.h"
#include "client/commands.h"
#include "client/exit_codes.h"
#include "client/formats/mocap_clip.h"
#include "client/progress.h"
#include "client/results_table.h"

namespace smoothd::client {
namespace {

int Smooth(const Command& cmd) {
  const Args& args = cmd.args;
  const std::string in = cmd.positional(0), out = cmd.positional(1);
  std::optional<ClipFormat> format;
  if (args.Has("format")) {
    format = FormatFromPath(absl::StrCat("x.", args.Get("format")));
    if (!format) {
      return cmd.Fail(kExitUsage, absl::StrCat("--format \"", args.Get("format"),
                                               "\": expected bvh, amc or csv"));
    }
  }
  absl::StatusOr<MocapClip> clip = ReadClipFromFlags(in, args);
  if (!clip.ok()) return cmd.Fail(kExitBadInput, clip.status().message());
  if (!format) format = FormatFromPath(out);

  Progress progress("smoothing", 2 * clip->frames);
  absl::StatusOr<ClipResult> result =
      SmoothClip(cmd.connection, MakeClipHeader(*clip, cmd.filter), clip->samples, cmd.timeout, {},
                 [&](int64_t done) { progress.Update(done); });
  progress.Done();
  if (!result.ok()) return cmd.ServerError(result.status());
  MocapClip smoothed = *clip;
  smoothed.samples = result->samples;
  if (absl::Status s = WriteClip(smoothed, out, format); !s.ok()) {
    return cmd.Fail(kExitBadInput, s.message());
  }
  for (auto [values, suffix] : {std::pair{&result->velocity, ".velocity.csv"},
                                std::pair{&result->acceleration, ".acceleration.csv"}}) {
    if (values->empty()) continue;
    if (absl::Status s = WriteDerivativeCsv(*clip, *values, out + suffix); !s.ok()) {
      return cmd.Fail(kExitBadInput, s.message());
    }
  }
  if (args.Has("json")) {
    std::printf("%s", ToJson(result->summary).c_str());
  } else {
    std::printf("%s: %lld frames x %lld channels at %g Hz -> %s\n%s", in.c_str(),
                static_cast<long long>(clip->frames), static_cast<long long>(clip->channels.size()),
                clip->frame_rate, out.c_str(), ResultsTable(result->summary.results()).c_str());
    if (result->summary.channels_needing_review() > 0) {
      std::printf(
          "%lld channel(s) may be over-smoothed (%%SM1 above the review threshold): "
          "check them, or smooth less (more control points, a smaller window).\n",
          static_cast<long long>(result->summary.channels_needing_review()));
    }
  }
  if (args.Has("strict") && result->summary.channels_needing_review() > 0) return kExitNeedsReview;
  return kExitOk;
}

}  // namespace

Subcommand SmoothSubcommand() {
  Subcommand s;
  s.name = "smooth";
  s.summary = "Smooth a mocap file (BVH, ASF/AMC, CSV) with SmoothClip.";
  s.usage =
      "Usage: smoothctl smooth IN OUT [flags]\n\n"
      "Smooths the mocap file IN (BVH, ASF/AMC or CSV) with smoothd's SmoothClip and\n"
      "writes OUT in IN's format (or the one OUT's extension names), keeping all that\n"
      "is not smoothed. Prints the per-channel metrics (SM1, SM2, their % change,\n"
      "deviation, review flag) and what the server chose or did per channel\n"
      "(control points, lambda and effective dof, the automatic choice, robust\n"
      "outliers, gaps and how they were filled). --derivatives 1|2 with a B-spline or\n"
      "P-spline also writes OUT.velocity.csv (and OUT.acceleration.csv), per second.\n\n"
      "Examples: smoothctl smooth 11_01.amc smooth.amc --filter bspline --control-points 100\n"
      "          smoothctl smooth 11_01.amc smooth.amc --control-points auto:sm1\n"
      "          smoothctl smooth clip.csv out.csv --filter butterworth --cutoff 6\n";
  s.min_positionals = s.max_positionals = 2;
  s.filters = FilterCall::kClip;
  s.flags = ClipInputFlags();
  s.flags.push_back(
      {"format", "bvh|amc|csv", "Format of OUT.", "OUT's extension, else IN's format", false});
  s.flags.push_back({"json", "", "Print the summary as JSON instead of the table.", ""});
  s.flags.push_back({"strict", "", "Exit 1 when a channel needs review.", ""});
  s.run = Smooth;
  return s;
}

}  // namespace smoothd::client
