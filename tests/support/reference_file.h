// Reading the committed reference files under tests/reference/ (the generators' docstrings give
// each file's format), and comparing smoothd's numbers with theirs.
//
// Every file is text, one "key value ..." line at a time; blank lines and '#' comments are
// skipped. filters_scipy_reference.txt is made of blocks ("signal <name>" or "case <name>" ...
// "end"); bspline_scipy_reference.txt and kalman_cv_reference.txt are flat ("case <name>" ...
// "end"). A case's samples are inline ("input ...") or a channel of a clip in the shared folder
// ("input_source shared ..."), never copied into the repository.
#ifndef SMOOTHD_TESTS_SUPPORT_REFERENCE_FILE_H_
#define SMOOTHD_TESTS_SUPPORT_REFERENCE_FILE_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "tests/support/amc.h"
#include "tests/support/shared_data.h"

namespace smoothd::testing {

// The rest of a line as doubles. strtod, unlike >>, reads the generators' "nan" and "inf".
inline std::vector<double> ParseDoubles(std::istringstream& words) {
  std::vector<double> out;
  std::string word;
  while (words >> word) {
    char* end = nullptr;
    out.push_back(std::strtod(word.c_str(), &end));
    if (*end != '\0') throw std::runtime_error("not a number: " + word);
  }
  return out;
}

// Calls on_line(key, words) for every line of `path` but blank lines and comments: `key` is the
// line's first word, `words` the rest (words.str() is the whole line). Throws
// std::runtime_error when the file cannot be opened.
template <typename OnLine>
void ForEachReferenceLine(const std::filesystem::path& path, OnLine&& on_line) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    on_line(key, words);
  }
}

// One block of a block file: "<kind> <name>", its lines, "end".
struct ReferenceBlock {
  std::string kind;
  std::string name;
  std::vector<std::pair<std::string, std::string>> lines;  // Key, the rest of the line.

  // The first word after `key` on its last line; "" when there is none.
  std::string Word(const std::string& key) const {
    std::string out;
    for (const auto& [k, rest] : lines) {
      if (k == key) std::istringstream(rest) >> out;
    }
    return out;
  }
};

// The blocks of `path` in file order. Only a kind in `kinds` opens a block; a line outside a
// block, or a block not closed by "end", throws std::runtime_error.
inline std::vector<ReferenceBlock> ReadReferenceBlocks(const std::filesystem::path& path,
                                                       const std::set<std::string>& kinds) {
  std::vector<ReferenceBlock> blocks;
  bool open = false;
  ForEachReferenceLine(path, [&](const std::string& key, std::istringstream& words) {
    if (!open && kinds.contains(key)) {
      blocks.push_back(ReferenceBlock{key, "", {}});
      words >> blocks.back().name;
      open = true;
    } else if (key == "end") {
      open = false;
    } else if (open) {
      std::string rest;
      std::getline(words, rest);
      blocks.back().lines.emplace_back(key, std::move(rest));
    } else {
      throw std::runtime_error("a line outside a block: " + words.str());
    }
  });
  if (open) {
    throw std::runtime_error("block " + blocks.back().name + " has no end in " + path.string());
  }
  return blocks;
}

// Calls on_line(key, words) for each line of `block`, as ForEachReferenceLine does for a file.
template <typename OnLine>
void ForEachBlockLine(const ReferenceBlock& block, OnLine&& on_line) {
  for (const auto& [key, rest] : block.lines) {
    std::istringstream words(rest);
    on_line(key, words);
  }
}

// Samples that are not inline: "input_source shared <path> <segment> <value index>", value
// `value_index` (0-based) of segment `segment` in every frame of an AMC file under the shared
// folder, and "input_sum", the generator's sum of them: equal sums show that both read the same
// clip.
struct SharedInput {
  std::string path;  // Under the shared folder; empty for inline samples.
  std::string segment;
  int value_index = 0;
  double sum = 0.0;

  // Reads an "input_source" or "input_sum" line into this; false for any other key.
  bool Parse(const std::string& key, std::istringstream& words) {
    if (key == "input_source") {
      std::string kind;
      words >> kind >> path >> segment >> value_index;
      if (kind != "shared") throw std::runtime_error("unknown input_source " + kind);
      return true;
    }
    if (key == "input_sum") {
      words >> sum;
      return true;
    }
    return false;
  }
};

// Asserts that `samples` are the clip the generator read for `input`: `frames` samples whose sum
// is input.sum to 1e-9 of it (the rounding of two sums). Call through ASSERT_NO_FATAL_FAILURE.
inline void ExpectSharedInput(const std::vector<double>& samples, const SharedInput& input,
                              int64_t frames) {
  ASSERT_EQ(static_cast<int64_t>(samples.size()), frames);
  double sum = 0.0;
  for (double v : samples) sum += v;
  ASSERT_NEAR(sum, input.sum, 1e-9 * std::abs(input.sum));
}

// Reads `input`'s channel of `amc` into *samples and checks it (ExpectSharedInput). `amc` is
// what SMOOTHD_REQUIRE_SHARED found for input.path, in the test's body: a skip must return from
// the test. Call through ASSERT_NO_FATAL_FAILURE.
inline void ReadSharedInput(const std::filesystem::path& amc, const SharedInput& input,
                            int64_t frames, std::vector<double>* samples) {
  *samples = ReadAmcChannel(amc, input.segment, input.value_index);
  ExpectSharedInput(*samples, input, frames);
}

// A "signal" block of filters_scipy_reference.txt: the clip that cases name.
struct ReferenceSignal {
  double frame_rate = 0.0;
  int64_t frames = 0, channels = 0;
  std::vector<double> input;  // frames x channels, frame-major; empty for a shared clip.
  SharedInput shared;
};

inline ReferenceSignal ParseReferenceSignal(const ReferenceBlock& block) {
  ReferenceSignal signal;
  ForEachBlockLine(block, [&](const std::string& key, std::istringstream& words) {
    if (key == "frame_rate") {
      words >> signal.frame_rate;
    } else if (key == "frames") {
      words >> signal.frames;
    } else if (key == "channels") {
      words >> signal.channels;
    } else if (key == "input") {
      signal.input = ParseDoubles(words);
    } else if (!signal.shared.Parse(key, words)) {
      throw std::runtime_error("unknown signal key " + key);
    }
  });
  return signal;
}

// The cases of `group` (each case's `group` member), in name order.
template <typename Case>
std::vector<const Case*> CasesInGroup(const std::map<std::string, Case>& cases,
                                      const std::string& group) {
  std::vector<const Case*> out;
  for (const auto& [name, c] : cases) {
    if (c.group == group) out.push_back(&c);
  }
  return out;
}

// The keys every case block has, into a Case's members filter, group and signal; false for
// any other key (the case's own, for its parser).
template <typename Case>
bool ParseCaseCommonKey(const std::string& key, std::istringstream& words, Case& c) {
  if (key == "filter") {
    words >> c.filter;
  } else if (key == "group") {
    words >> c.group;
  } else if (key == "signal") {
    words >> c.signal;
  } else {
    return false;
  }
  return true;
}

// filters_scipy_reference.txt: its signals, and the cases of one filter (a Case has the
// members name, group and signal, the name of its signal).
template <typename Case>
struct FilterReference {
  std::map<std::string, ReferenceSignal> signals;
  std::map<std::string, Case> cases;

  std::vector<const Case*> Group(const std::string& group) const {
    return CasesInGroup(cases, group);
  }
};

// Reads the signals of `path` and, through parse_case(block), the case blocks whose "filter" is
// `filter`; the other filters' cases are left to their tests.
template <typename Case, typename ParseCase>
FilterReference<Case> ReadFilterReference(const std::filesystem::path& path,
                                          const std::string& filter, ParseCase&& parse_case) {
  FilterReference<Case> out;
  for (const ReferenceBlock& block : ReadReferenceBlocks(path, {"signal", "case"})) {
    if (block.kind == "signal") {
      out.signals[block.name] = ParseReferenceSignal(block);
    } else if (block.Word("filter") == filter) {
      out.cases[block.name] = parse_case(block);
    }
  }
  return out;
}

// Asserts that `group` holds `count` cases and calls expect_case(case, signal, samples) on each:
// on its signal's inline samples, or, given `amc` (what SMOOTHD_REQUIRE_SHARED found, in the
// test's body), on the shared clip each signal names, which must be that file.
template <typename Case, typename ExpectCase>
void ExpectEachCaseOfGroup(const FilterReference<Case>& reference, const std::string& group,
                           size_t count, ExpectCase&& expect_case,
                           const std::filesystem::path& amc = {}) {
  const std::vector<const Case*> cases = reference.Group(group);
  ASSERT_EQ(cases.size(), count) << group;
  for (const Case* c : cases) {
    const ReferenceSignal& signal = reference.signals.at(c->signal);
    if (amc.empty()) {
      ASSERT_FALSE(signal.input.empty()) << c->name << ": a shared clip";
      expect_case(*c, signal, signal.input);
      continue;
    }
    ASSERT_EQ((SharedDir() / signal.shared.path).string(), amc.string()) << c->name;
    std::vector<double> samples;
    ASSERT_NO_FATAL_FAILURE(ReadSharedInput(amc, signal.shared, signal.frames, &samples));
    expect_case(*c, signal, samples);
  }
}

// How many cases each group holds, and the cases' names: a test compares them with what it
// reads, since a case the generator writes but no test reads would be a check that never runs.
template <typename Case>
std::map<std::string, size_t> CasesPerGroup(const std::map<std::string, Case>& cases) {
  std::map<std::string, size_t> out;
  for (const auto& [name, c] : cases) ++out[c.group];
  return out;
}
template <typename Case>
std::set<std::string> CaseNames(const std::map<std::string, Case>& cases) {
  std::set<std::string> out;
  for (const auto& [name, c] : cases) out.insert(name);
  return out;
}

// 17 significant digits: enough to tell any two doubles apart.
inline std::string FormatExact(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// max |x| over the values that are not NaN; 0 when there are none.
inline double MaxAbs(const std::vector<double>& values) {
  double out = 0.0;
  for (double x : values) {
    if (!std::isnan(x)) out = std::max(out, std::abs(x));
  }
  return out;
}

// The same per channel of frame-major values (value i is of channel i % channels).
inline std::vector<double> MaxAbsPerChannel(const std::vector<double>& values, int64_t channels) {
  std::vector<double> out(static_cast<size_t>(channels), 0.0);
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isnan(values[i])) {
      out[i % out.size()] = std::max(out[i % out.size()], std::abs(values[i]));
    }
  }
  return out;
}

// The worst |actual - expected| / scale over a set of comparisons, and where it is. NaN counts
// as the worst (Inf), so a NaN where a number is expected fails any tolerance.
class WorstError {
 public:
  // `reference` names where the expected numbers come from, in the message ("scipy").
  explicit WorstError(std::string reference = "scipy") : reference_(std::move(reference)) {}

  void Add(double actual, double expected, double scale, const std::string& where) {
    const double error = std::abs(actual - expected) / scale;
    if (!(error <= worst_)) {
      worst_ = std::isnan(error) ? INFINITY : error;
      where_ = where + ": smoothd " + FormatExact(actual) + ", " + reference_ + " " +
               FormatExact(expected);
    }
  }

  // EXPECTs the worst within `tolerance`, naming `what` and where the worst is.
  void ExpectWithin(double tolerance, const std::string& what) const {
    EXPECT_LE(worst_, tolerance) << what << ", worst at " << where_;
  }

  double worst() const { return worst_; }

 private:
  std::string reference_;
  double worst_ = 0.0;
  std::string where_;
};

// Compares frame-major `actual` with `expected` value by value, each relative to its channel's
// scale (scale_per_channel[i % channels]): EXPECTs equal sizes and the worst within
// `tolerance`, and returns the worst (for a test's summary line).
inline double ExpectClose(const std::vector<double>& actual, const std::vector<double>& expected,
                          const std::vector<double>& scale_per_channel, double tolerance,
                          const std::string& what, const std::string& reference = "scipy") {
  EXPECT_EQ(actual.size(), expected.size()) << what;
  const size_t channels = scale_per_channel.size();
  WorstError error(reference);
  for (size_t i = 0; i < std::min(actual.size(), expected.size()); ++i) {
    error.Add(actual[i], expected[i], scale_per_channel[i % channels],
              "index " + std::to_string(i));
  }
  error.ExpectWithin(tolerance, what);
  return error.worst();
}

}  // namespace smoothd::testing

#endif  // SMOOTHD_TESTS_SUPPORT_REFERENCE_FILE_H_
