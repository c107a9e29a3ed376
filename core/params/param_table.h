// A filter's parameters as one table: each one's name, type, default, static range (with which
// ends are strict), the limits that depend on the clip or on other parameters (in words), and a
// line of documentation. Validation enforces the ranges from it and GetCapabilities reports them
// from it, so that what a client is told is what is enforced; smoothctl's flags and help come
// from GetCapabilities in turn.
//
// A table is written beside its parameter struct, one row a field, the field reached by a lambda:
//   const ParamTable<MovingAverageParams>& MovingAverageParamTable() {
//     static const auto* const table = [] {
//       auto* t = new ParamTable<MovingAverageParams>("moving_average", "Moving average ...");
//       t->Add("window", [](auto& p) -> auto& { return p.window; },
//              ParamSpec().Range(AtLeast(1)).Doc("Samples in the window.").Limits("odd ..."));
//       return t;
//     }();
//     return *table;
//   }
// A row's name is the field's path in the filter's proto message ("window", "robust.tuning"):
// the server finds the field by it, and tests/server checks that every row has one.
#ifndef SMOOTHD_CORE_PARAMS_PARAM_TABLE_H_
#define SMOOTHD_CORE_PARAMS_PARAM_TABLE_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace smoothd {

enum class ParamType { kInt, kDouble, kEnum, kBool };

// "int", "double", "enum", "bool": GetCapabilities' ParameterInfo.type.
absl::string_view ParamTypeName(ParamType type);

// The static range of a number: [min, max], either end strict or absent. A double must also be
// finite. Checked wherever the parameter is given, before the clip is known.
struct ParamRange {
  std::optional<double> min, max;
  bool min_exclusive = false, max_exclusive = false;

  bool Contains(double value) const;  // False for NaN.
  // What a value must be, for messages: "between 1 and 7" (whole numbers, ends included),
  // "a finite number > 0", "> 0 and <= 1e100", "finite" (a double without bounds).
  std::string Describe(ParamType type) const;
};

// [lo, inf), (lo, inf), [lo, hi], (lo, hi], [lo, hi).
ParamRange AtLeast(double lo);
ParamRange Above(double lo);
ParamRange Between(double lo, double hi);
ParamRange AboveAtMost(double lo, double hi);
ParamRange AtLeastBelow(double lo, double hi);

// A bound or a default as messages and GetCapabilities print it: %g with a bare exponent
// (1e8, 1e-12, 1e100, 0.5, 7).
std::string FormatNumber(double value);

// A parameter's value: whole numbers (ints; an enum's value; a bool as 0 or 1) or a double.
using ParamValue = std::variant<int64_t, double>;

// A row's description, besides its name and type, built by its setters:
//   ParamSpec().Range(AtLeast(1)).Doc("Samples in the window.").Limits("odd when centered")
struct ParamSpec {
  ParamRange range;
  // kEnum: the values' names, choices[i] for the enum value i ("centered", "trailing"). The server
  // matches them to the proto enum's values ("WINDOW_TYPE_CENTERED").
  std::vector<std::string> choices;
  std::string doc;  // One line: what the parameter is.
  // The checks beyond `range`, in words: those that need the clip (its frames, frame rate, valid
  // samples) or other parameters ("odd when centered; at most the clip's frames").
  std::string limits;
  // Set when the default is not a value the struct holds ("chosen per channel by criterion");
  // otherwise it is the default-constructed struct's value.
  std::string default_text;

  ParamSpec& Range(ParamRange r) {
    range = r;
    return *this;
  }
  ParamSpec& Choices(std::vector<std::string> c) {
    choices = std::move(c);
    return *this;
  }
  ParamSpec& Doc(std::string d) {
    doc = std::move(d);
    return *this;
  }
  ParamSpec& Limits(std::string l) {
    limits = std::move(l);
    return *this;
  }
  ParamSpec& Default(std::string d) {
    default_text = std::move(d);
    return *this;
  }
};

// A row without its struct: what GetCapabilities reports.
struct ParamInfo {
  std::string name;  // The field's path in the filter's message: "window", "robust.tuning".
  ParamType type = ParamType::kDouble;
  ParamSpec spec;
  std::optional<ParamValue> default_value;  // Of the default-constructed struct, when it has one.
};

// The field a row reads and writes, by its C++ type: int, int64_t, double, bool or an enum, or a
// std::optional of one (unset: absent, the default applies).
namespace param_internal {

template <typename T>
struct Unwrapped {
  using type = T;
  static constexpr bool kOptional = false;
};
template <typename T>
struct Unwrapped<std::optional<T>> {
  using type = T;
  static constexpr bool kOptional = true;
};

template <typename T>
constexpr ParamType TypeOf() {
  if constexpr (std::is_same_v<T, bool>) {
    return ParamType::kBool;
  } else if constexpr (std::is_enum_v<T>) {
    return ParamType::kEnum;
  } else if constexpr (std::is_integral_v<T>) {
    return ParamType::kInt;
  } else {
    static_assert(std::is_same_v<T, double>,
                  "a parameter is a whole number, a double, a bool "
                  "or an enum");
    return ParamType::kDouble;
  }
}

template <typename T>
ParamValue ToValue(T v) {
  if constexpr (std::is_same_v<T, double>) {
    return v;
  } else {
    return static_cast<int64_t>(v);
  }
}

template <typename T>
T FromValue(const ParamValue& v) {
  if constexpr (std::is_same_v<T, double>) {
    return std::holds_alternative<double>(v) ? std::get<double>(v)
                                             : static_cast<double>(std::get<int64_t>(v));
  } else {
    return static_cast<T>(std::holds_alternative<int64_t>(v)
                              ? std::get<int64_t>(v)
                              : static_cast<int64_t>(std::get<double>(v)));
  }
}

}  // namespace param_internal

// One row, with access to its field in P.
template <typename P>
class Param {
 public:
  using Getter = std::function<std::optional<ParamValue>(const P&)>;
  using Setter = std::function<void(P&, const ParamValue&)>;

  Param(ParamInfo info, Getter get, Setter set)
      : info_(std::move(info)), get_(std::move(get)), set_(std::move(set)) {}

  const ParamInfo& info() const { return info_; }
  const std::string& name() const { return info_.name; }
  // The field's value; nullopt when it is an optional left unset.
  std::optional<ParamValue> Get(const P& params) const { return get_(params); }
  void Set(P& params, const ParamValue& value) const { set_(params, value); }

 private:
  ParamInfo info_;
  Getter get_;
  Setter set_;
};

// Every parameter of one filter, in the order GetCapabilities lists them.
template <typename P>
class ParamTable {
 public:
  // A struct nested in P behind a std::optional (the B-spline's robust settings): its rows'
  // path prefix, and how to make it present (a message given with no field set still asks for it).
  struct Group {
    std::string path;
    std::function<void(P&)> engage;
  };

  // `name` is the filter's (FilterSpec's field: "moving_average"), the first part of every
  // message; `description` one or two sentences for GetCapabilities.
  ParamTable(std::string name, std::string description)
      : name_(std::move(name)), description_(std::move(description)) {}

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const std::vector<Param<P>>& params() const { return params_; }
  const std::vector<Group>& groups() const { return groups_; }
  const Param<P>* Find(absl::string_view path) const {
    for (const Param<P>& p : params_) {
      if (p.name() == path) return &p;
    }
    return nullptr;
  }

  // A row for the field `access` returns (a generic lambda, [](auto& p) -> auto& { return
  // p.window; }, so that it serves both reading and writing).
  template <typename Access>
  ParamTable& Add(std::string path, Access access, ParamSpec spec) {
    using Field = std::remove_cvref_t<decltype(access(std::declval<P&>()))>;
    using Traits = param_internal::Unwrapped<Field>;
    using T = typename Traits::type;
    ParamInfo info{std::move(path), param_internal::TypeOf<T>(), std::move(spec), std::nullopt};
    auto get = [access](const P& p) -> std::optional<ParamValue> {
      const Field& field = access(p);
      if constexpr (Traits::kOptional) {
        if (!field.has_value()) return std::nullopt;
        return param_internal::ToValue<T>(*field);
      } else {
        return param_internal::ToValue<T>(field);
      }
    };
    auto set = [access](P& p, const ParamValue& v) { access(p) = param_internal::FromValue<T>(v); };
    info.default_value = get(P{});
    params_.emplace_back(std::move(info), std::move(get), std::move(set));
    return *this;
  }

  // Every row of `inner`, a table of the struct behind `access` (a std::optional<Inner>, or an
  // Inner member), its names prefixed with `path` + "." (none when `path` is empty: the rows
  // stand at this table's level). Reading a row of an absent optional gives nullopt; writing
  // one makes it present.
  template <typename Inner, typename Access>
  ParamTable& AddNested(const std::string& path, Access access, const ParamTable<Inner>& inner) {
    using Field = std::remove_cvref_t<decltype(access(std::declval<P&>()))>;
    constexpr bool kOptional = param_internal::Unwrapped<Field>::kOptional;
    if constexpr (kOptional) {
      groups_.push_back({path, [access](P& p) {
                           if (!access(p).has_value()) access(p).emplace();
                         }});
    }
    for (const Param<Inner>& row : inner.params()) {
      ParamInfo info = row.info();
      if (!path.empty()) info.name = path + "." + info.name;
      auto get = [access, row](const P& p) -> std::optional<ParamValue> {
        if constexpr (kOptional) {
          if (!access(p).has_value()) return std::nullopt;
          return row.Get(*access(p));
        } else {
          return row.Get(access(p));
        }
      };
      auto set = [access, row](P& p, const ParamValue& v) {
        if constexpr (kOptional) {
          if (!access(p).has_value()) access(p).emplace();
          row.Set(*access(p), v);
        } else {
          row.Set(access(p), v);
        }
      };
      params_.emplace_back(std::move(info), std::move(get), std::move(set));
    }
    return *this;
  }

  // Every static range (and enum value) of the parameters that are set: the first one outside
  // its range, as "moving_average.window = 0: must be >= 1". The checks that need the clip or
  // other parameters are the filter's own Validate*.
  absl::Status Check(const P& params) const;

  // The rows without their struct.
  std::vector<ParamInfo> Infos() const {
    std::vector<ParamInfo> out;
    out.reserve(params_.size());
    for (const Param<P>& p : params_) out.push_back(p.info());
    return out;
  }

 private:
  std::string name_, description_;
  std::vector<Param<P>> params_;
  std::vector<Group> groups_;
};

// The check of one value against its row; "" when it passes, else the reason ("must be >= 1").
std::string ParamValueProblem(const ParamInfo& info, const ParamValue& value);

// The same status with `prefix` before its message ("bspline." + "robust.tuning = ..."): where a
// nested struct's or a request's field sits. OK stays OK.
absl::Status Prefixed(absl::string_view prefix, const absl::Status& status);

// "moving_average.window = 0: must be >= 1".
absl::Status ParamOutOfRange(absl::string_view table, const ParamInfo& info,
                             const ParamValue& value, absl::string_view problem);

template <typename P>
absl::Status ParamTable<P>::Check(const P& params) const {
  for (const Param<P>& p : params_) {
    const std::optional<ParamValue> value = p.Get(params);
    if (!value.has_value()) continue;
    const std::string problem = ParamValueProblem(p.info(), *value);
    if (!problem.empty()) return ParamOutOfRange(name_, p.info(), *value, problem);
  }
  return absl::OkStatus();
}

}  // namespace smoothd

#endif  // SMOOTHD_CORE_PARAMS_PARAM_TABLE_H_
