// A filter's parameters read from its proto message by core's parameter table: each row's name
// is its field's path in the message ("window", "robust.tuning"). Also the one mapping between
// core's enum choices ("centered") and the proto's enum values ("WINDOW_TYPE_CENTERED"), which
// GetCapabilities uses too.
#ifndef SMOOTHD_SERVER_FILTERS_PROTO_PARAMS_H_
#define SMOOTHD_SERVER_FILTERS_PROTO_PARAMS_H_

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/params/param_table.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/message.h"

namespace smoothd::server {

// The field at `path` ("robust.tuning") in messages of `type`; nullptr when there is none.
const google::protobuf::FieldDescriptor* FieldAtPath(const google::protobuf::Descriptor& type,
                                                     absl::string_view path);

// Whether `message` holds the message at `path` (every message on the way is present).
bool HasMessageAtPath(const google::protobuf::Message& message, absl::string_view path);

// The value `message` gives the parameter `info` (a field with presence when it is present,
// one without when it is not zero), in core's terms; nullopt when it gives none. An enum number
// the proto does not define is refused, naming the table's field: "moving_average.type = 7: not
// a WindowType".
absl::StatusOr<std::optional<ParamValue>> ReadParam(const google::protobuf::Message& message,
                                                    const ParamInfo& info,
                                                    absl::string_view table_name);

// A proto enum value's choice in core's terms: its name without the enum's prefix (that of
// its PREFIX_UNSPECIFIED value), in lower case: WINDOW_TYPE_CENTERED -> "centered".
std::string ChoiceOf(const google::protobuf::EnumValueDescriptor& value);
// The value of `type` whose choice is `choice`; nullptr when there is none.
const google::protobuf::EnumValueDescriptor* EnumValueOf(
    const google::protobuf::EnumDescriptor& type, absl::string_view choice);

// Every parameter of `table` that `message` sets, into `params` (ReadParam); a nested struct
// behind a std::optional (ParamTable::Group) is made present when its message is, even empty.
template <typename P>
absl::Status ReadParams(const ParamTable<P>& table, const google::protobuf::Message& message,
                        P& params) {
  for (const typename ParamTable<P>::Group& group : table.groups()) {
    if (HasMessageAtPath(message, group.path)) group.engage(params);
  }
  for (const Param<P>& param : table.params()) {
    absl::StatusOr<std::optional<ParamValue>> value =
        ReadParam(message, param.info(), table.name());
    if (!value.ok()) return value.status();
    if (value->has_value()) param.Set(params, **value);
  }
  return absl::OkStatus();
}

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_FILTERS_PROTO_PARAMS_H_
