#include "server/filters/proto_params.h"

#include <cstdint>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace smoothd::server {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::EnumDescriptor;
using google::protobuf::EnumValueDescriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

constexpr absl::string_view kUnspecified = "UNSPECIFIED";

// The enum's prefix: its zero value is PREFIX_UNSPECIFIED (the proto style guide's rule, which
// every enum of smoothd.v1 follows); "" when it is not.
std::string EnumPrefix(const EnumDescriptor& type) {
  const EnumValueDescriptor* zero = type.FindValueByNumber(0);
  if (zero == nullptr || !absl::EndsWith(zero->name(), kUnspecified)) return "";
  return zero->name().substr(0, zero->name().size() - kUnspecified.size());
}

// The message holding the last field of `path` in `message`, and that field; the message is
// nullptr when one on the way is absent.
struct Located {
  const Message* holder = nullptr;
  const FieldDescriptor* field = nullptr;
};

Located Locate(const Message& message, absl::string_view path) {
  Located at{&message, nullptr};
  const std::vector<absl::string_view> parts = absl::StrSplit(path, '.');
  for (size_t i = 0; i < parts.size(); ++i) {
    at.field = at.holder->GetDescriptor()->FindFieldByName(std::string(parts[i]));
    if (at.field == nullptr) return {nullptr, nullptr};
    if (i + 1 == parts.size()) break;
    if (at.field->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE || at.field->is_repeated() ||
        !at.holder->GetReflection()->HasField(*at.holder, at.field)) {
      return {nullptr, at.field};
    }
    at.holder = &at.holder->GetReflection()->GetMessage(*at.holder, at.field);
  }
  return at;
}

}  // namespace

const FieldDescriptor* FieldAtPath(const Descriptor& type, absl::string_view path) {
  const Descriptor* in = &type;
  const FieldDescriptor* field = nullptr;
  for (absl::string_view part : absl::StrSplit(path, '.')) {
    if (in == nullptr) return nullptr;
    field = in->FindFieldByName(std::string(part));
    if (field == nullptr) return nullptr;
    in = field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE ? field->message_type() : nullptr;
  }
  return field;
}

bool HasMessageAtPath(const Message& message, absl::string_view path) {
  const Located at = Locate(message, path);
  return at.holder != nullptr && at.field != nullptr &&
         at.field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE && !at.field->is_repeated() &&
         at.holder->GetReflection()->HasField(*at.holder, at.field);
}

absl::StatusOr<std::optional<ParamValue>> ReadParam(const Message& message, const ParamInfo& info,
                                                    absl::string_view table_name) {
  const Located at = Locate(message, info.name);
  if (at.holder == nullptr || at.field == nullptr) return std::nullopt;
  const Message& holder = *at.holder;
  const FieldDescriptor& field = *at.field;
  const Reflection& r = *holder.GetReflection();
  const bool present = field.has_presence() ? r.HasField(holder, &field) : true;
  if (!present) return std::nullopt;
  std::optional<ParamValue> value;
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      value = ParamValue(static_cast<int64_t>(r.GetInt32(holder, &field)));
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      value = ParamValue(static_cast<int64_t>(r.GetInt64(holder, &field)));
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
      value = ParamValue(r.GetDouble(holder, &field));
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      value = ParamValue(static_cast<int64_t>(r.GetBool(holder, &field) ? 1 : 0));
      break;
    case FieldDescriptor::CPPTYPE_ENUM: {
      const int number = r.GetEnumValue(holder, &field);
      if (number == 0) return std::nullopt;  // PREFIX_UNSPECIFIED: the default.
      const EnumValueDescriptor* v = field.enum_type()->FindValueByNumber(number);
      if (v == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat(table_name, ".", info.name, " = ", number,
                                                       ": not a ", field.enum_type()->name()));
      }
      const std::string choice = ChoiceOf(*v);
      for (size_t i = 0; i < info.spec.choices.size(); ++i) {
        if (info.spec.choices[i] == choice) return ParamValue(static_cast<int64_t>(i));
      }
      return absl::InternalError(absl::StrCat(table_name, ".", info.name, " = ", v->name(),
                                              ": not a choice of core's parameter table"));
    }
    default:
      return absl::InternalError(
          absl::StrCat(table_name, ".", info.name, ": not a number, bool or enum field"));
  }
  // Without presence, zero is the field left unset: the default applies.
  if (!field.has_presence()) {
    const bool zero = std::holds_alternative<double>(*value) ? std::get<double>(*value) == 0.0
                                                             : std::get<int64_t>(*value) == 0;
    if (zero) return std::nullopt;
  }
  return value;
}

std::string ChoiceOf(const EnumValueDescriptor& value) {
  const std::string prefix = EnumPrefix(*value.type());
  std::string name = value.name();
  if (absl::StartsWith(name, prefix)) name = name.substr(prefix.size());
  return absl::AsciiStrToLower(name);
}

const EnumValueDescriptor* EnumValueOf(const EnumDescriptor& type, absl::string_view choice) {
  for (int i = 0; i < type.value_count(); ++i) {
    if (type.value(i)->number() != 0 && ChoiceOf(*type.value(i)) == choice) return type.value(i);
  }
  return nullptr;
}

}  // namespace smoothd::server
