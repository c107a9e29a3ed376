// What GetCapabilities reports: the filters and their parameters (defaults from core's
// parameter structs, so they cannot drift), the limits, the version.
#ifndef SMOOTHD_SERVER_CAPABILITIES_H_
#define SMOOTHD_SERVER_CAPABILITIES_H_

#include "server/limits.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

v1::Capabilities MakeCapabilities(const ServerLimits& limits);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_CAPABILITIES_H_
