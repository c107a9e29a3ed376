#include "server/capabilities.h"

#include <string>
#include <variant>

#include "absl/strings/str_cat.h"
#include "core/params/param_table.h"
#include "proto/wire_samples.h"
#include "server/filters/proto_params.h"
#include "server/filters/registry.h"
#include "smoothd_version.h"

namespace smoothd::server {
namespace {

// The default as GetCapabilities states it: the table's words, or the value (an enum's by the
// proto's name of its choice).
std::string DefaultText(const ParamInfo& info, const google::protobuf::FieldDescriptor* field) {
  if (!info.spec.default_text.empty()) return info.spec.default_text;
  if (!info.default_value.has_value()) return "";
  const ParamValue& v = *info.default_value;
  if (std::holds_alternative<double>(v)) return absl::StrCat(std::get<double>(v));
  const int64_t n = std::get<int64_t>(v);
  switch (info.type) {
    case ParamType::kBool:
      return n != 0 ? "true" : "false";
    case ParamType::kEnum:
      if (field != nullptr && field->enum_type() != nullptr && n >= 0 &&
          n < static_cast<int64_t>(info.spec.choices.size())) {
        const google::protobuf::EnumValueDescriptor* value =
            EnumValueOf(*field->enum_type(), info.spec.choices[static_cast<size_t>(n)]);
        if (value != nullptr) return value->name();
      }
      return info.spec.choices[static_cast<size_t>(n)];
    default:
      return absl::StrCat(n);
  }
}

void AddParameter(const ParamInfo& info, const google::protobuf::Descriptor& message,
                  v1::FilterInfo& out) {
  const google::protobuf::FieldDescriptor* field = FieldAtPath(message, info.name);
  v1::ParameterInfo* p = out.add_parameters();
  p->set_name(info.name);
  p->set_type(std::string(ParamTypeName(info.type)));
  p->set_default_value(DefaultText(info, field));
  const ParamRange& range = info.spec.range;
  if (range.min.has_value()) p->set_min(*range.min);
  if (range.max.has_value()) p->set_max(*range.max);
  p->set_min_exclusive(range.min_exclusive);
  p->set_max_exclusive(range.max_exclusive);
  // An enum's choices as the proto spells them, in its values' order.
  if (info.type == ParamType::kEnum && field != nullptr && field->enum_type() != nullptr) {
    const google::protobuf::EnumDescriptor& type = *field->enum_type();
    for (int i = 0; i < type.value_count(); ++i) {
      if (type.value(i)->number() != 0) p->add_choices(type.value(i)->name());
    }
  }
  p->set_description(info.spec.doc);
  p->set_constraints(info.spec.limits);
}

}  // namespace

v1::Capabilities MakeFilterCatalog() {
  v1::Capabilities caps;
  caps.set_version(SMOOTHD_VERSION);
  for (const Filter* filter : Filters()) {
    v1::FilterInfo* f = caps.add_filters();
    f->set_name(std::string(filter->name()));
    f->set_description(std::string(filter->description()));
    f->set_offline(true);
    f->set_streaming(filter->streams());
    for (const ParamInfo& info : filter->parameters()) {
      AddParameter(info, *filter->field().message_type(), *f);
    }
  }
  return caps;
}

v1::Capabilities MakeCapabilities(const ServerLimits& limits) {
  v1::Capabilities caps = MakeFilterCatalog();
  v1::Limits* l = caps.mutable_limits();
  l->set_max_clip_samples(limits.max_clip_samples);
  l->set_max_channels(limits.max_channels);
  l->set_max_message_bytes(limits.max_message_bytes);
  l->set_max_concurrent_streams(limits.max_concurrent_streams);
  l->set_idle_timeout_seconds(limits.idle_timeout == absl::InfiniteDuration()
                                  ? 0.0
                                  : absl::ToDoubleSeconds(limits.idle_timeout));
  l->set_memory_budget_bytes(limits.memory_budget);
  l->set_memory_budget_source(limits.memory_budget_source);
  l->set_memory_wait_seconds(absl::ToDoubleSeconds(limits.memory_wait));
  for (v1::SampleEncoding encoding : wire::SupportedEncodings())
    caps.add_sample_encodings(encoding);
  return caps;
}

}  // namespace smoothd::server
