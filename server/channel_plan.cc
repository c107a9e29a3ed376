#include "server/channel_plan.h"

#include <algorithm>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace smoothd::server {

absl::StatusOr<ChannelPlan> PlanChannels(
    const google::protobuf::RepeatedPtrField<v1::Channel>& channels, const v1::FilterSpec& filter,
    const google::protobuf::RepeatedPtrField<v1::ChannelOverride>& overrides, FilterUse use,
    int64_t max_channels, absl::string_view field) {
  const int64_t count = channels.size();
  if (count == 0) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".channels: at least one is required"));
  }
  if (count > max_channels) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%s.channels: %d channels exceed the server's limit of %d", field, count, max_channels));
  }
  absl::flat_hash_map<std::string, int64_t> index;
  for (int64_t c = 0; c < count; ++c) {
    const v1::Channel& channel = channels[static_cast<int>(c)];
    if (channel.name().empty()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s.channels[%d].name: must not be empty", field, c));
    }
    if (!v1::ChannelKind_IsValid(channel.kind())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.channels[%d].kind = %d: not a ChannelKind", field, c, channel.kind()));
    }
    if (auto [it, inserted] = index.emplace(channel.name(), c); !inserted) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s.channels[%d].name = \"%s\": duplicate of channels[%d]", field, c,
                          channel.name(), it->second));
    }
  }

  // Per channel, the spec that applies: -1 the default, else the override's index. Kinds
  // first, then names, each in order, so that names win and later overrides win.
  std::vector<int> chosen(static_cast<size_t>(count), -1);
  for (int o = 0; o < overrides.size(); ++o) {
    const v1::ChannelOverride& override_spec = overrides[o];
    if (!v1::ChannelKind_IsValid(override_spec.kind())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.overrides[%d].kind = %d: not a ChannelKind", field, o, override_spec.kind()));
    }
    if (override_spec.channels().empty() && override_spec.kind() == v1::CHANNEL_KIND_UNSPECIFIED) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.overrides[%d]: names no channels and no kind, so applies to nothing", field, o));
    }
    if (override_spec.kind() == v1::CHANNEL_KIND_UNSPECIFIED) continue;
    for (int64_t c = 0; c < count; ++c) {
      v1::ChannelKind kind = channels[static_cast<int>(c)].kind();
      if (kind == v1::CHANNEL_KIND_UNSPECIFIED)
        kind = v1::CHANNEL_KIND_OTHER;  // As the proto says.
      if (kind == override_spec.kind()) chosen[static_cast<size_t>(c)] = o;
    }
  }
  for (int o = 0; o < overrides.size(); ++o) {
    const auto& names = overrides[o].channels();
    for (int n = 0; n < names.size(); ++n) {
      auto it = index.find(names[n]);
      if (it == index.end()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s.overrides[%d].channels[%d] = \"%s\": no channel of that name",
                            field, o, n, names[n]));
      }
      chosen[static_cast<size_t>(it->second)] = o;
    }
  }

  // Resolve each spec once (validating every override, used or not) and group by spec.
  std::vector<ResolvedFilter> resolved;
  std::vector<std::string> fields = {absl::StrCat(field, ".filter")};
  for (int o = 0; o < overrides.size(); ++o) {
    fields.push_back(absl::StrFormat("%s.overrides[%d].filter", field, o));
  }
  for (size_t spec = 0; spec < fields.size(); ++spec) {
    const v1::FilterSpec& given =
        spec == 0 ? filter : overrides[static_cast<int>(spec - 1)].filter();
    absl::StatusOr<ResolvedFilter> f = ResolveFilter(given, use, fields[spec]);
    if (!f.ok()) return f.status();
    resolved.push_back(*f);
  }
  ChannelPlan plan;
  plan.group_of.resize(static_cast<size_t>(count));
  std::vector<int64_t> group_of_spec(resolved.size(), -1);
  for (int64_t c = 0; c < count; ++c) {
    const size_t spec = static_cast<size_t>(chosen[static_cast<size_t>(c)] + 1);
    if (group_of_spec[spec] < 0) {
      group_of_spec[spec] = static_cast<int64_t>(plan.groups.size());
      plan.groups.push_back(ChannelGroup{resolved[spec], fields[spec], {}});
    }
    plan.groups[static_cast<size_t>(group_of_spec[spec])].channels.push_back(c);
    plan.group_of[static_cast<size_t>(c)] = group_of_spec[spec];
  }
  return plan;
}

void CountChannels(ChannelsByFilter& counts, absl::string_view filter, int64_t channels) {
  auto it = std::find_if(counts.begin(), counts.end(),
                         [&](const auto& entry) { return entry.first == filter; });
  if (it == counts.end()) {
    counts.emplace_back(std::string(filter), channels);
  } else {
    it->second += channels;
  }
}

}  // namespace smoothd::server
