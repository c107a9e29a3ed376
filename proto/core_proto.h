// The contract's messages to and from core's types, for the server and smoothctl (whose report
// measures two files as the server would).
#ifndef SMOOTHD_PROTO_CORE_PROTO_H_
#define SMOOTHD_PROTO_CORE_PROTO_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/signal/metrics.h"
#include "core/signal/rotation.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd {

void ToProto(const ChannelMetrics& m, v1::ChannelMetrics& out);

// A RotationGroup's form, order and unit; errors name `at` ("rotation_groups[0]") and the field.
absl::StatusOr<RotationSpec> RotationSpecOf(const v1::RotationGroup& group, const std::string& at);

}  // namespace smoothd

#endif  // SMOOTHD_PROTO_CORE_PROTO_H_
