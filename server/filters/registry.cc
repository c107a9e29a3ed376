#include "server/filters/registry.h"

#include <string>
#include <variant>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "server/status.h"

namespace smoothd::server {
namespace {

// One descriptor a ResolvedFilter alternative, in the variant's order.
template <typename... Params>
std::vector<const Filter*> DescriptorsOf(const std::variant<Params...>* /*registry*/) {
  return {&DescriptorOf<Params>()...};
}

std::string Names(bool causal_only) {
  std::vector<std::string> names;
  for (const Filter* f : Filters()) {
    if (!causal_only || f->streams()) names.emplace_back(f->name());
  }
  return absl::StrJoin(names, ", ");
}

}  // namespace

const std::vector<const Filter*>& Filters() {
  static const std::vector<const Filter*>* const filters =
      new std::vector<const Filter*>(DescriptorsOf(static_cast<const ResolvedFilter*>(nullptr)));
  return *filters;
}

const Filter& FilterOf(const ResolvedFilter& filter) { return *Filters()[filter.index()]; }

const Filter* FindFilter(int field_number) {
  for (const Filter* f : Filters()) {
    if (f->field().number() == field_number) return f;
  }
  return nullptr;
}

absl::StatusOr<ResolvedFilter> ResolveFilter(const v1::FilterSpec& spec, FilterUse use,
                                             absl::string_view field) {
  const google::protobuf::OneofDescriptor* oneof = v1::FilterSpec::descriptor()->oneof_decl(0);
  const google::protobuf::FieldDescriptor* chosen =
      spec.GetReflection()->GetOneofFieldDescriptor(spec, oneof);
  if (chosen == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": required (one of ", Names(false), ")"));
  }
  const Filter* filter = FindFilter(chosen->number());
  if (filter == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".", chosen->name(), ": unknown filter"));
  }
  if (use == FilterUse::kStreaming && !filter->streams()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".", filter->name(), ": ", filter->offline_reason(),
                     "; use SmoothClip, or a causal filter (", Names(true), ") here"));
  }
  absl::StatusOr<ResolvedFilter> resolved =
      filter->Resolve(spec.GetReflection()->GetMessage(spec, chosen), use);
  if (!resolved.ok()) return Prefixed(absl::StrCat(field, "."), resolved.status());
  return resolved;
}

}  // namespace smoothd::server
