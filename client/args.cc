#include "client/args.h"

#include <algorithm>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace smoothd::client {

absl::StatusOr<Args> Args::Parse(const std::vector<std::string>& args,
                                 const std::vector<FlagSpec>& specs) {
  Args out;
  for (const FlagSpec& spec : specs) {
    if (spec.default_is_value) out.defaults_[spec.name] = spec.default_value;
  }
  bool only_positionals = false;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& word = args[i];
    if (only_positionals || word.size() < 3 || word.rfind("--", 0) != 0) {
      if (word == "--") {
        only_positionals = true;
        continue;
      }
      out.positionals_.push_back(word);
      continue;
    }
    std::string name = word.substr(2);
    std::optional<std::string> value;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const auto spec =
        std::find_if(specs.begin(), specs.end(), [&](const FlagSpec& s) { return s.name == name; });
    if (spec == specs.end()) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name));
    }
    if (spec->value_name.empty()) {
      if (value.has_value() && *value != "true" && *value != "false") {
        return absl::InvalidArgumentError(absl::StrCat("--", name, " takes no value"));
      }
      if (!value.has_value() || *value == "true") out.values_[name] = "true";
      continue;
    }
    if (!value.has_value()) {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(
            absl::StrCat("--", name, " needs a value (", spec->value_name, ")"));
      }
      value = args[++i];
    }
    out.values_[name] = *value;
    out.all_values_[name].push_back(*value);
  }
  return out;
}

std::vector<std::string> Args::GetAll(const std::string& name) const {
  auto it = all_values_.find(name);
  return it == all_values_.end() ? std::vector<std::string>{} : it->second;
}

std::string Args::Get(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second;
  if (auto it = defaults_.find(name); it != defaults_.end()) return it->second;
  return "";
}

absl::StatusOr<double> Args::GetDouble(const std::string& name) const {
  double v = 0;
  const std::string text = Get(name);
  if (!absl::SimpleAtod(text, &v)) {
    return absl::InvalidArgumentError(absl::StrCat("--", name, " = \"", text, "\": not a number"));
  }
  return v;
}

absl::StatusOr<long long> Args::GetInt(const std::string& name) const {
  long long v = 0;
  const std::string text = Get(name);
  if (!absl::SimpleAtoi(text, &v)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--", name, " = \"", text, "\": not a whole number"));
  }
  return v;
}

std::string Args::Help(const std::vector<FlagSpec>& specs) {
  std::string out;
  for (const FlagSpec& spec : specs) {
    std::string left = absl::StrCat("  --", spec.name);
    if (!spec.value_name.empty()) absl::StrAppend(&left, " ", spec.value_name);
    absl::StrAppend(&out, absl::StrFormat("%-30s %s", left, spec.help));
    if (!spec.default_value.empty()) absl::StrAppend(&out, " (default: ", spec.default_value, ")");
    absl::StrAppend(&out, "\n");
  }
  return out;
}

}  // namespace smoothd::client
