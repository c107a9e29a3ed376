#include "core/signal/angles.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <vector>

#include "absl/strings/str_format.h"

namespace smoothd {
namespace {

constexpr double kPeriod = 360.0;
constexpr double kHalf = 180.0;

// The turns (multiples of 360) numpy.unwrap adds at a step d between valid samples:
// ddmod = mod(d + 180, 360) - 180 (floor mod, numpy's np.mod), +180 kept for d > 0, and the
// correction ddmod - d where |d| >= 180 (discont = period / 2), here as a whole number.
double StepTurns(double d) {
  if (!(std::abs(d) >= kHalf)) return 0.0;
  double mod = std::fmod(d + kHalf, kPeriod);
  if (mod < 0.0) mod += kPeriod;
  double ddmod = mod - kHalf;
  if (ddmod == -kHalf && d > 0.0) ddmod = kHalf;
  return std::round((ddmod - d) / kPeriod);
}

double Shifted(double x, double turns) { return turns == 0.0 ? x : x + kPeriod * turns; }

enum class Convention { kSigned, kUnsigned, kNone };

Convention ConventionOf(double minimum, double maximum) {
  if (minimum >= -kHalf && maximum <= kHalf) return Convention::kSigned;
  if (minimum >= 0.0 && maximum <= kPeriod) return Convention::kUnsigned;
  return Convention::kNone;
}

// The value congruent to y (mod 360) nearest to the raw reference, in the convention.
double Rewrapped(double y, double reference, Convention convention) {
  if (std::isnan(y)) return y;
  // Within half a turn of the reference, round() gives 0 (|d| < 180 makes |d / 360| < 0.5
  // after rounding too): the common case, without the division and the call.
  const double d = y - reference;
  double v = std::abs(d) < kHalf ? y : Shifted(y, -std::round(d / kPeriod));
  switch (convention) {
    case Convention::kSigned:
      if (v < -kHalf || v > kHalf) v -= kPeriod * std::ceil((v - kHalf) / kPeriod);
      break;
    case Convention::kUnsigned:
      if (v < 0.0 || v > kPeriod) v -= kPeriod * std::floor(v / kPeriod);
      break;
    case Convention::kNone:
      break;
  }
  return v;
}

}  // namespace

void UnwrapDegrees(double* samples, int64_t frames, int64_t stride) {
  const int64_t column = 0;
  UnwrapDegreesColumns(samples, frames, stride, absl::MakeConstSpan(&column, 1));
}

void RewrapDegrees(const double* raw_input, double* smoothed, int64_t frames, int64_t stride) {
  const int64_t column = 0;
  RewrapDegreesColumns(raw_input, smoothed, frames, stride, absl::MakeConstSpan(&column, 1));
}

void UnwrapDegreesColumns(double* samples, int64_t frames, int64_t stride,
                          absl::Span<const int64_t> columns) {
  struct Column {
    bool started = false;
    double previous = 0.0, turns = 0.0;
  };
  std::vector<Column> state(columns.size());
  for (int64_t f = 0; f < frames; ++f) {
    double* frame = samples + f * stride;
    for (size_t k = 0; k < columns.size(); ++k) {
      double& x = frame[columns[k]];
      if (std::isnan(x)) continue;
      Column& c = state[k];
      if (c.started) c.turns += StepTurns(x - c.previous);
      c.started = true;
      c.previous = x;
      x = Shifted(x, c.turns);
    }
  }
}

void RewrapDegreesColumns(const double* raw_input, double* smoothed, int64_t frames, int64_t stride,
                          absl::Span<const int64_t> columns) {
  ColumnRewrap(raw_input, frames, stride, columns).Rewrap(0, frames, smoothed);
}

ColumnRewrap::ColumnRewrap(const double* raw_input, int64_t frames, int64_t stride,
                           absl::Span<const int64_t> columns)
    : raw_(raw_input),
      stride_(stride),
      columns_(columns.begin(), columns.end()),
      state_(columns.size()) {
  // The range of each channel's valid raw inputs, and its first one.
  for (int64_t f = 0; f < frames; ++f) {
    const double* frame = raw_input + f * stride;
    for (size_t k = 0; k < columns_.size(); ++k) {
      const double x = frame[columns_[k]];
      if (std::isnan(x)) continue;
      Column& c = state_[k];
      if (std::isnan(c.reference)) c.reference = x;
      c.minimum = std::min(c.minimum, x);
      c.maximum = std::max(c.maximum, x);
    }
  }
}

void ColumnRewrap::Rewrap(int64_t first, int64_t count, double* smoothed) {
  std::vector<Convention> conventions(state_.size());
  for (size_t k = 0; k < state_.size(); ++k) {
    conventions[k] = ConventionOf(state_[k].minimum, state_[k].maximum);
  }
  for (int64_t f = 0; f < count; ++f) {
    const double* raw = raw_ + (first + f) * stride_;
    double* out = smoothed + f * stride_;
    for (size_t k = 0; k < columns_.size(); ++k) {
      Column& c = state_[k];
      if (std::isnan(c.reference)) continue;  // No valid raw input: nothing to refer to.
      const double x = raw[columns_[k]];
      if (!std::isnan(x)) c.reference = x;
      double& y = out[columns_[k]];
      y = Rewrapped(y, c.reference, conventions[k]);
    }
  }
}

double AngleUnwrapper::Unwrap(double x) {
  if (std::isnan(x)) return x;
  if (state_.started) {
    state_.turns += StepTurns(x - state_.previous);
    state_.minimum = std::min(state_.minimum, x);
    state_.maximum = std::max(state_.maximum, x);
  } else {
    state_ = State{true, x, 0.0, x, x};
  }
  state_.previous = x;
  return Shifted(x, state_.turns);
}

double AngleUnwrapper::Rewrap(double y) const {
  if (!state_.started) return y;
  return Rewrapped(y, state_.previous, ConventionOf(state_.minimum, state_.maximum));
}

absl::Status AngleUnwrapper::Restore(const State& state) {
  if (!state.started) {
    state_ = State{};
    return absl::OkStatus();
  }
  if (!std::isfinite(state.previous) || !std::isfinite(state.minimum) ||
      !std::isfinite(state.maximum)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "angle_unwrapper.state: previous = %g, minimum = %g, maximum = %g must be finite",
        state.previous, state.minimum, state.maximum));
  }
  if (!(std::abs(state.turns) <= 0x1p52 && state.turns == std::round(state.turns))) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "angle_unwrapper.state.turns = %g: must be a whole number of turns", state.turns));
  }
  if (!(state.minimum <= state.previous && state.previous <= state.maximum)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "angle_unwrapper.state: previous = %g must lie within [minimum, maximum] = [%g, %g]",
        state.previous, state.minimum, state.maximum));
  }
  state_ = state;
  return absl::OkStatus();
}

double TurnLog::Unwrap(int64_t frame, double x) {
  const double out = unwrapper_.Unwrap(x);
  const double turns = unwrapper_.state().turns;
  if (changes_.empty() ? turns != 0.0 : changes_.back().second != turns) {
    changes_.emplace_back(frame, turns);
  }
  return out;
}

double TurnLog::Rewrap(int64_t frame, double y) const {
  const AngleUnwrapper::State& s = unwrapper_.state();
  if (!s.started || std::isnan(y)) return y;
  auto after = std::upper_bound(changes_.begin(), changes_.end(), frame,
                                [](int64_t f, const auto& change) { return f < change.first; });
  const double turns = after == changes_.begin() ? 0.0 : std::prev(after)->second;
  // The reference y - 360 k_f makes Rewrapped's nearest value exactly y - 360 k_f.
  return Rewrapped(y, Shifted(y, -turns), ConventionOf(s.minimum, s.maximum));
}

void TurnLog::RewrapFrames(int64_t first, int64_t count, double* values, int64_t stride) const {
  const AngleUnwrapper::State& s = unwrapper_.state();
  if (!s.started) return;
  const Convention convention = ConventionOf(s.minimum, s.maximum);
  // The change in force at `first`, found once; the frames after walk forward from it.
  auto next = std::upper_bound(changes_.begin(), changes_.end(), first,
                               [](int64_t f, const auto& change) { return f < change.first; });
  double turns = next == changes_.begin() ? 0.0 : std::prev(next)->second;
  for (int64_t f = 0; f < count; ++f) {
    while (next != changes_.end() && next->first <= first + f) turns = (next++)->second;
    double& y = values[f * stride];
    if (!std::isnan(y)) y = Rewrapped(y, Shifted(y, -turns), convention);
  }
}

int64_t TurnLog::SettledFrames(int64_t first, int64_t count, const double* values,
                               int64_t stride) const {
  const AngleUnwrapper::State& s = unwrapper_.state();
  // Whether the channel may still end signed or unsigned; it may always end in neither, which
  // leaves the value y - 360 k_f as it is. No input yet: both are open.
  const double minimum = s.started ? s.minimum : 0.0, maximum = s.started ? s.maximum : 0.0;
  const bool may_be_signed = minimum >= -kHalf && maximum <= kHalf;
  const bool may_be_unsigned = minimum >= 0.0 && maximum <= kPeriod;
  auto next = std::upper_bound(changes_.begin(), changes_.end(), first,
                               [](int64_t f, const auto& change) { return f < change.first; });
  double turns = next == changes_.begin() ? 0.0 : std::prev(next)->second;
  for (int64_t f = 0; f < count; ++f) {
    while (next != changes_.end() && next->first <= first + f) turns = (next++)->second;
    const double y = values[f * stride];
    if (std::isnan(y)) continue;
    const double v = Shifted(y, -turns);
    if ((may_be_signed && (v < -kHalf || v > kHalf)) ||
        (may_be_unsigned && (v < 0.0 || v > kPeriod))) {
      return f;
    }
  }
  return count;
}

}  // namespace smoothd
