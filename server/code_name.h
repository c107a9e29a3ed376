// A gRPC status code's name ("OK", "RESOURCE_EXHAUSTED"), as the RPC log and the metrics write
// it. Header-only: the metrics library stands below the server's.
#ifndef SMOOTHD_SERVER_CODE_NAME_H_
#define SMOOTHD_SERVER_CODE_NAME_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/support/status.h"

namespace smoothd::server {

// gRPC's codes are the canonical ones absl::StatusCode also numbers (OK = 0 ... UNAUTHENTICATED
// = 16), so absl names them; a number outside that range is written as the number.
inline std::string CodeName(grpc::StatusCode code) {
  std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
  return name.empty() ? absl::StrCat(static_cast<int>(code)) : name;
}

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_CODE_NAME_H_
