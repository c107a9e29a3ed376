// What GetCapabilities reports: every filter of the registry with its parameters, as core's
// parameter tables state them (the ranges are the ones validation enforces; the names, enum
// choices and filter names come from the proto's descriptors), the limits, the version.
#ifndef SMOOTHD_SERVER_CAPABILITIES_H_
#define SMOOTHD_SERVER_CAPABILITIES_H_

#include "server/limits.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

// The version and the filters, without limits: what smoothctl is built with (its flags and
// help, client/filter_catalog.h).
v1::Capabilities MakeFilterCatalog();

// The catalog and the limits in force.
v1::Capabilities MakeCapabilities(const ServerLimits& limits);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_CAPABILITIES_H_
