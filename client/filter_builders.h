// The filters the command line can build, and how: each filter's name, its other spellings and
// the parameter flags it reads, and the builder that turns those parameters, as typed, into its
// v1::FilterSpec. Shared by the flags and by --per-channel specs (client/filter_flags.h).
#ifndef SMOOTHD_CLIENT_FILTER_BUILDERS_H_
#define SMOOTHD_CLIENT_FILTER_BUILDERS_H_

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::client {

// A filter's parameters by flag name, as typed: from the flags or from a --per-channel spec.
using FilterParams = std::map<std::string, std::string>;

// A filter the flags can build: its FilterSpec field, its other spellings, the parameter flags
// it reads (every other one is refused), whether StreamFilter runs it, and how it is built.
struct FilterDef {
  const char* name;
  std::vector<const char*> aliases;
  std::vector<const char*> keys;
  bool streams;
  absl::Status (*build)(const FilterParams&, v1::FilterSpec&);
};

// Every filter, in the order the help lists them.
const std::vector<FilterDef>& Filters();

// "none, moving_average (ma), ...": the filters' names, each with its shortest spelling;
// `streaming_only` keeps those StreamFilter runs.
std::string FilterNames(bool streaming_only);

// The spec of filter `name` (or one of its spellings) from `params`. An unknown filter, or a
// parameter it does not read, is refused ("cutoff: not a parameter of bspline (butterworth
// reads it)"); an absent parameter leaves its field unset, for the server's default.
absl::StatusOr<v1::FilterSpec> BuildFilterSpec(const std::string& name, const FilterParams& params);

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_FILTER_BUILDERS_H_
