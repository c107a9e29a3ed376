// The one place where core's absl::Status becomes a gRPC status.
#ifndef SMOOTHD_SERVER_STATUS_H_
#define SMOOTHD_SERVER_STATUS_H_

#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "core/params/param_table.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

grpc::Status ToGrpcStatus(const absl::Status& status);

// Prefixed(prefix, status), core/params/param_table.h, puts where a field was given before a
// message: "header.filter." + "bspline.degree = 9...".
using ::smoothd::Prefixed;

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_STATUS_H_
