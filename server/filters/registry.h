// Every filter's descriptor, in FilterSpec's field order (the alternatives of ResolvedFilter,
// server/filters/filter.h), and the resolution of a request's FilterSpec through them.
#ifndef SMOOTHD_SERVER_FILTERS_REGISTRY_H_
#define SMOOTHD_SERVER_FILTERS_REGISTRY_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/filters/filter.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

// Every filter, in FilterSpec's field order.
const std::vector<const Filter*>& Filters();

// The descriptor of a resolved filter.
const Filter& FilterOf(const ResolvedFilter& filter);

// The descriptor of FilterSpec's field `field_number`; nullptr when none has it.
const Filter* FindFilter(int field_number);

// Converts and validates `spec`; `field` is its path in the request ("header.filter"), the
// prefix of every error message. A stream (kStreaming) refuses a filter that is not causal.
absl::StatusOr<ResolvedFilter> ResolveFilter(const v1::FilterSpec& spec, FilterUse use,
                                             absl::string_view field);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_FILTERS_REGISTRY_H_
