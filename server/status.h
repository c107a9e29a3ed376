// The one place where core's absl::Status becomes a gRPC status.
#ifndef SMOOTHD_SERVER_STATUS_H_
#define SMOOTHD_SERVER_STATUS_H_

#include "absl/strings/string_view.h"

#include "absl/status/status.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

grpc::Status ToGrpcStatus(const absl::Status& status);

// The same status with `prefix` before its message ("header.filter." + "bspline.degree = 9...").
absl::Status Prefixed(absl::string_view prefix, const absl::Status& status);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_STATUS_H_
