// What the fuzz targets share: a failed invariant, length-delimited requests, a per-process
// temporary file for the file readers (which take paths only).
#ifndef SMOOTHD_TESTS_FUZZ_FUZZ_UTIL_H_
#define SMOOTHD_TESTS_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace smoothd::fuzz {

// SMOOTHD_FUZZ_STRICT=1 also checks the invariants that known findings break (docs/fuzzing.md,
// "Known findings"); without it those are tolerated, so a short CI run stays green on them.
inline bool Strict() {
  static const bool strict = [] {
    const char* v = std::getenv("SMOOTHD_FUZZ_STRICT");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  return strict;
}

// A broken invariant is a crash, so libFuzzer saves the input that broke it.
[[noreturn]] inline void Fail(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "%s:%d: invariant failed: %s\n", file, line, what.c_str());
  std::abort();
}
#define SMOOTHD_FUZZ_CHECK(cond, what)                                              \
  do {                                                                              \
    if (!(cond)) ::smoothd::fuzz::Fail(__FILE__, __LINE__, std::string(#cond ": ") + (what)); \
  } while (0)

// Splits `data` into records, each a base-128 varint length then that many bytes (protobuf's
// length-delimited framing, what writeDelimitedTo / make_seeds.py write). A length that runs
// past the end takes what is left. At most `max_records`.
inline std::vector<absl::string_view> DelimitedRecords(const uint8_t* data, size_t size,
                                                       size_t max_records) {
  std::vector<absl::string_view> records;
  size_t at = 0;
  while (at < size && records.size() < max_records) {
    uint64_t length = 0;
    int shift = 0;
    while (at < size && shift < 35) {
      const uint8_t byte = data[at++];
      length |= static_cast<uint64_t>(byte & 0x7f) << shift;
      shift += 7;
      if ((byte & 0x80) == 0) break;
    }
    const size_t take = static_cast<size_t>(std::min<uint64_t>(length, size - at));
    records.emplace_back(reinterpret_cast<const char*>(data + at), take);
    at += take;
  }
  return records;
}

// A file of this process's own under $TMPDIR (parallel fuzzing jobs do not share one).
inline std::string TempPath(absl::string_view name) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = (dir != nullptr && *dir != '\0') ? dir : "/tmp";
  path += "/smoothd-fuzz-" + std::to_string(static_cast<long>(getpid())) + "-";
  path.append(name.data(), name.size());
  return path;
}

inline void WriteFile(const std::string& path, const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) Fail(__FILE__, __LINE__, "cannot write " + path);
  if (size > 0 && std::fwrite(data, 1, size, f) != size) Fail(__FILE__, __LINE__, "short write");
  std::fclose(f);
}

inline void WriteFile(const std::string& path, absl::string_view text) {
  WriteFile(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

// Equal as samples: the same double, or both NaN (a missing sample).
inline bool SameSample(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

}  // namespace smoothd::fuzz

#endif  // SMOOTHD_TESTS_FUZZ_FUZZ_UTIL_H_
