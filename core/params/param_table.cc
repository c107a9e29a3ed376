#include "core/params/param_table.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace smoothd {
namespace {

std::string Comparison(bool exclusive, bool lower, double bound) {
  const char* op = lower ? (exclusive ? "> " : ">= ") : (exclusive ? "< " : "<= ");
  return absl::StrCat(op, FormatNumber(bound));
}

std::string FormatValue(ParamType type, const ParamValue& value) {
  if (std::holds_alternative<double>(value)) return absl::StrFormat("%g", std::get<double>(value));
  if (type == ParamType::kBool) return std::get<int64_t>(value) != 0 ? "true" : "false";
  return absl::StrCat(std::get<int64_t>(value));
}

}  // namespace

ParamRange AtLeast(double lo) {
  ParamRange r;
  r.min = lo;
  return r;
}

ParamRange Above(double lo) {
  ParamRange r = AtLeast(lo);
  r.min_exclusive = true;
  return r;
}

ParamRange Between(double lo, double hi) {
  ParamRange r = AtLeast(lo);
  r.max = hi;
  return r;
}

ParamRange AboveAtMost(double lo, double hi) {
  ParamRange r = Between(lo, hi);
  r.min_exclusive = true;
  return r;
}

ParamRange AtLeastBelow(double lo, double hi) {
  ParamRange r = Between(lo, hi);
  r.max_exclusive = true;
  return r;
}

absl::string_view ParamTypeName(ParamType type) {
  switch (type) {
    case ParamType::kInt:
      return "int";
    case ParamType::kDouble:
      return "double";
    case ParamType::kEnum:
      return "enum";
    case ParamType::kBool:
      return "bool";
  }
  return "double";
}

bool ParamRange::Contains(double value) const {
  if (std::isnan(value)) return false;
  if (min.has_value() && (min_exclusive ? !(value > *min) : !(value >= *min))) return false;
  if (max.has_value() && (max_exclusive ? !(value < *max) : !(value <= *max))) return false;
  return true;
}

std::string ParamRange::Describe(ParamType type) const {
  const bool whole = type == ParamType::kInt;
  if (min.has_value() && max.has_value()) {
    if (whole && !min_exclusive && !max_exclusive) {
      return absl::StrCat("between ", FormatNumber(*min), " and ", FormatNumber(*max));
    }
    return absl::StrCat(Comparison(min_exclusive, true, *min), " and ",
                        Comparison(max_exclusive, false, *max));
  }
  const std::string number = whole ? "" : "a finite number ";
  if (min.has_value()) return absl::StrCat(number, Comparison(min_exclusive, true, *min));
  if (max.has_value()) return absl::StrCat(number, Comparison(max_exclusive, false, *max));
  return whole ? "" : "finite";
}

std::string FormatNumber(double value) {
  std::string text = absl::StrFormat("%g", value);
  // %g's exponent as written by hand: 1e+08 -> 1e8, 1e-07 -> 1e-7.
  const size_t e = text.find('e');
  if (e == std::string::npos) return text;
  std::string mantissa = text.substr(0, e), exponent = text.substr(e + 1);
  std::string sign;
  if (!exponent.empty() && (exponent[0] == '+' || exponent[0] == '-')) {
    if (exponent[0] == '-') sign = "-";
    exponent = exponent.substr(1);
  }
  const size_t digits = exponent.find_first_not_of('0');
  exponent = digits == std::string::npos ? "0" : exponent.substr(digits);
  return absl::StrCat(mantissa, "e", sign, exponent);
}

std::string ParamValueProblem(const ParamInfo& info, const ParamValue& value) {
  switch (info.type) {
    case ParamType::kBool:
      return "";
    case ParamType::kEnum: {
      const int64_t v = std::get<int64_t>(value);
      if (v >= 0 && v < static_cast<int64_t>(info.spec.choices.size())) return "";
      return absl::StrCat("not one of ", absl::StrJoin(info.spec.choices, ", "));
    }
    case ParamType::kInt: {
      const double v = static_cast<double>(std::get<int64_t>(value));
      return info.spec.range.Contains(v) ? "" : "must be " + info.spec.range.Describe(info.type);
    }
    case ParamType::kDouble: {
      const double v = std::get<double>(value);
      if (std::isfinite(v) && info.spec.range.Contains(v)) return "";
      return "must be " + info.spec.range.Describe(info.type);
    }
  }
  return "";
}

absl::Status Prefixed(absl::string_view prefix, const absl::Status& status) {
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

absl::Status ParamOutOfRange(absl::string_view table, const ParamInfo& info,
                             const ParamValue& value, absl::string_view problem) {
  return absl::InvalidArgumentError(
      absl::StrCat(table, ".", info.name, " = ", FormatValue(info.type, value), ": ", problem));
}

}  // namespace smoothd
