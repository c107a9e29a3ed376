#include "client/report/clip_compare.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/signal/clip.h"
#include "core/signal/metrics.h"
#include "core/signal/rotation.h"
#include "proto/core_proto.h"

namespace smoothd::client {

absl::StatusOr<v1::ClipSummary> CompareClips(const MocapClip& original, const MocapClip& smoothed,
                                             const std::vector<v1::RotationGroup>& groups,
                                             double review_threshold) {
  if (smoothed.frames != original.frames) {
    return absl::InvalidArgumentError(absl::StrCat("the smoothed file has ", smoothed.frames,
                                                   " frames, the original ", original.frames,
                                                   ": they are not the same clip"));
  }
  if (smoothed.channels.size() != original.channels.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the smoothed file has ", smoothed.channels.size(), " channels, the original ",
                     original.channels.size(), ": they are not the same clip"));
  }
  for (size_t c = 0; c < original.channels.size(); ++c) {
    if (smoothed.channels[c].name != original.channels[c].name) {
      return absl::InvalidArgumentError(absl::StrCat(
          "channel ", c + 1, " is '", smoothed.channels[c].name, "' in the smoothed file and '",
          original.channels[c].name, "' in the original: they are not the same clip"));
    }
  }
  const ReviewThresholds thresholds{.max_pct_sm1 = review_threshold};
  const size_t width = original.channels.size();
  const ClipView before{original.samples, original.frames, static_cast<int64_t>(width),
                        original.frame_rate};
  const ClipView after{smoothed.samples, smoothed.frames, static_cast<int64_t>(width),
                       original.frame_rate};
  absl::StatusOr<std::vector<ChannelMetrics>> metrics = ComputeMetrics(before, after, thresholds);
  if (!metrics.ok()) return metrics.status();

  v1::ClipSummary summary;
  for (size_t c = 0; c < width; ++c) {
    v1::ChannelResult& r = *summary.add_results();
    r.set_name(original.channels[c].name);
    ToProto((*metrics)[c], *r.mutable_metrics());
    if ((*metrics)[c].needs_review)
      summary.set_channels_needing_review(summary.channels_needing_review() + 1);
    // The runs of missing input, filled where the smoothed file has every frame of the run.
    for (int64_t f = 0; f < original.frames;) {
      if (!std::isnan(original.samples[f * width + c])) {
        ++f;
        continue;
      }
      const int64_t first = f;
      bool filled = true;
      for (; f < original.frames && std::isnan(original.samples[f * width + c]); ++f) {
        filled = filled && std::isfinite(smoothed.samples[f * width + c]);
      }
      v1::Gap& gap = *r.add_gaps();
      gap.set_first_frame(first);
      gap.set_frame_count(f - first);
      gap.set_filled(filled);
    }
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const v1::RotationGroup& group = groups[g];
    absl::StatusOr<RotationSpec> spec =
        RotationSpecOf(group, absl::StrCat("rotation_groups[", g, "]"));
    if (!spec.ok()) return spec.status();
    std::vector<size_t> columns;
    for (const std::string& name : group.channels()) {
      for (size_t c = 0; c < width; ++c) {
        if (original.channels[c].name == name) {
          columns.push_back(c);
          summary.mutable_results(c)->set_rotation_group(group.name());
        }
      }
    }
    if (columns.size() != static_cast<size_t>(spec->width())) {
      return absl::InvalidArgumentError(
          absl::StrCat("rotation group '", group.name(), "': ", columns.size(),
                       " of its channels in the clip, not ", spec->width()));
    }
    RotationMetricsAccumulator accumulator(*spec);
    std::vector<double> in(columns.size()), out(columns.size());
    for (int64_t f = 0; f < original.frames; ++f) {
      for (size_t k = 0; k < columns.size(); ++k) {
        in[k] = original.samples[f * width + columns[k]];
        out[k] = smoothed.samples[f * width + columns[k]];
      }
      accumulator.Add(in.data(), out.data());
    }
    v1::RotationResult& result = *summary.add_rotations();
    result.set_name(group.name());
    *result.mutable_channels() = group.channels();
    ToProto(accumulator.Finish(thresholds), *result.mutable_metrics());
  }
  return summary;
}

}  // namespace smoothd::client
