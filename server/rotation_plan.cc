#include "server/rotation_plan.h"

#include <algorithm>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "proto/core_proto.h"

namespace smoothd::server {
namespace {}  // namespace

absl::StatusOr<std::vector<RotationPlan>> PlanRotations(
    const google::protobuf::RepeatedPtrField<v1::RotationGroup>& groups,
    const google::protobuf::RepeatedPtrField<v1::Channel>& channels, ChannelPlan& plan,
    absl::string_view field) {
  std::vector<RotationPlan> out;
  if (groups.empty()) return out;
  absl::flat_hash_map<std::string, int64_t> index;
  for (int c = 0; c < channels.size(); ++c) index.emplace(channels[c].name(), c);
  absl::flat_hash_set<std::string> names;
  std::vector<int> group_of_channel(static_cast<size_t>(channels.size()), -1);
  for (int g = 0; g < groups.size(); ++g) {
    const v1::RotationGroup& group = groups[g];
    const std::string at = absl::StrFormat("%s.rotation_groups[%d]", field, g);
    if (group.name().empty()) {
      return absl::InvalidArgumentError(absl::StrCat(at, ".name: empty; name the joint"));
    }
    if (!names.insert(group.name()).second) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.name = \"%s\": another rotation group has that name", at, group.name()));
    }
    absl::StatusOr<RotationSpec> spec = RotationSpecOf(group, at);
    if (!spec.ok()) return spec.status();
    RotationPlan planned{group.name(), *spec, {}};
    if (group.channels_size() != spec->width()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.channels: %d given; %s rotation has %d (%s)", at, group.channels_size(),
          spec->width() == 3 ? "an Euler" : "a quaternion", spec->width(),
          spec->width() == 3 ? "one angle an axis of the order" : "its four components"));
    }
    for (int n = 0; n < group.channels_size(); ++n) {
      const std::string& name = group.channels(n);
      auto it = index.find(name);
      if (it == index.end()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s.channels[%d] = \"%s\": no channel of that name", at, n, name));
      }
      int& owner = group_of_channel[static_cast<size_t>(it->second)];
      if (owner >= 0) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s.channels[%d] = \"%s\": already in %s.rotation_groups[%d] (\"%s\")",
                            at, n, name, field, owner, groups[owner].name()));
      }
      owner = g;
      planned.channels.push_back(it->second);
      // Unwrapped at 360 before the group sees them: angles in degrees only.
      const bool degrees_channel =
          channels[static_cast<int>(it->second)].kind() == v1::CHANNEL_KIND_ROTATION_DEGREES;
      if (degrees_channel && !(spec->euler() && spec->degrees)) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s.channels[%d] = \"%s\": a CHANNEL_KIND_ROTATION_DEGREES channel in a group of %s; "
            "give its channels another kind",
            at, n, name, spec->euler() ? "radians" : "quaternion components"));
      }
    }
    const int64_t first_group = plan.group_of[static_cast<size_t>(planned.channels[0])];
    for (size_t n = 1; n < planned.channels.size(); ++n) {
      const int64_t other = plan.group_of[static_cast<size_t>(planned.channels[n])];
      if (other != first_group) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: its channels get different filters (\"%s\" from %s, \"%s\" from %s); a "
            "rotation is smoothed by one filter",
            at, group.channels(0), plan.groups[static_cast<size_t>(first_group)].field,
            group.channels(static_cast<int>(n)), plan.groups[static_cast<size_t>(other)].field));
      }
    }
    out.push_back(std::move(planned));
  }
  // Each group's channels become a channel group of their own, after the others.
  for (size_t g = 0; g < out.size(); ++g) {
    const int64_t from = plan.group_of[static_cast<size_t>(out[g].channels[0])];
    ChannelGroup own{plan.groups[static_cast<size_t>(from)].filter,
                     plan.groups[static_cast<size_t>(from)].field, out[g].channels};
    own.rotation = static_cast<int64_t>(g);
    std::vector<int64_t>& left = plan.groups[static_cast<size_t>(from)].channels;
    for (int64_t c : out[g].channels) left.erase(std::find(left.begin(), left.end(), c));
    plan.groups.push_back(std::move(own));
  }
  std::vector<ChannelGroup> kept;
  for (ChannelGroup& group : plan.groups) {
    if (!group.channels.empty()) kept.push_back(std::move(group));
  }
  plan.groups = std::move(kept);
  for (size_t g = 0; g < plan.groups.size(); ++g) {
    for (int64_t c : plan.groups[g].channels) {
      plan.group_of[static_cast<size_t>(c)] = static_cast<int64_t>(g);
    }
  }
  return out;
}

}  // namespace smoothd::server
