// The filters smoothctl is built with, and their parameters: its build's GetCapabilities
// without the limits (every filter, each parameter's type, default, range, constraints and
// doc), embedded at build time by server/filter_catalog_main.cc. The one source of smoothctl's
// filter flags, their builders, their help and the per-filter usage lists (filter_flags.h):
// a filter added to the server is in smoothctl's flags without an edit here.
#ifndef SMOOTHD_CLIENT_FILTER_CATALOG_H_
#define SMOOTHD_CLIENT_FILTER_CATALOG_H_

#include "absl/strings/string_view.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

const v1::Capabilities& FilterCatalog();

// The catalog's filter named `name` (the FilterSpec field); nullptr when there is none.
const v1::FilterInfo* FindCatalogFilter(absl::string_view name);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FILTER_CATALOG_H_
