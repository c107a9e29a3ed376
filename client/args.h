// Command-line arguments of one smoothctl subcommand: positionals and --name[=value] flags,
// with help text. (absl flags are global and cannot spell --control-points.)
#ifndef SMOOTHD_CLIENT_ARGS_H_
#define SMOOTHD_CLIENT_ARGS_H_

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace smoothd::client {

struct FlagSpec {
  std::string name;        // Without the dashes: "control-points".
  std::string value_name;  // Empty: a boolean switch. Else shown in help: "N".
  std::string help;
  std::string default_value;     // Shown in help; Get() returns it when the flag is absent...
  bool default_is_value = true;  // ...unless it only describes the default ("beside IN").
};

class Args {
 public:
  // Parses args (the words after the subcommand). Unknown flags and missing values are errors.
  static absl::StatusOr<Args> Parse(const std::vector<std::string>& args,
                                    const std::vector<FlagSpec>& specs);

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  // Every value a repeated flag was given, in order.
  std::vector<std::string> GetAll(const std::string& name) const;
  // The flag's value, or its default ("" when it has none).
  std::string Get(const std::string& name) const;
  absl::StatusOr<double> GetDouble(const std::string& name) const;
  absl::StatusOr<long long> GetInt(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

  // "  --name N   help (default: x)" lines.
  static std::string Help(const std::vector<FlagSpec>& specs);

 private:
  std::map<std::string, std::string> values_;  // The last value of each flag.
  std::map<std::string, std::vector<std::string>> all_values_;
  std::map<std::string, std::string> defaults_;
  std::vector<std::string> positionals_;
};

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_ARGS_H_
