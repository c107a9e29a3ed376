// Where the project's shared data lies: $SMOOTHD_SHARED, else ../shared beside the source tree.
// Tests read it in place; it is never copied into the repository.
#ifndef SMOOTHD_TESTS_SUPPORT_SHARED_DATA_H_
#define SMOOTHD_TESTS_SUPPORT_SHARED_DATA_H_

#include <cstdlib>
#include <filesystem>
#include <string>

#include "gtest/gtest.h"

namespace smoothd::testing {

inline std::filesystem::path SharedDir() {
  if (const char* env = std::getenv("SMOOTHD_SHARED"); env != nullptr && *env != '\0') return env;
  return std::filesystem::path(SMOOTHD_SOURCE_DIR) / ".." / "shared";
}

inline std::filesystem::path SourceDir() { return SMOOTHD_SOURCE_DIR; }

inline bool UnderCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace smoothd::testing

// Resolves `relative` under the shared folder into `var`; when it is missing the test is
// skipped, except under CI (CI=true), where missing shared data is a failure.
#define SMOOTHD_REQUIRE_SHARED(var, relative)                                     \
  const std::filesystem::path var = ::smoothd::testing::SharedDir() / (relative); \
  if (!std::filesystem::exists(var)) {                                            \
    if (::smoothd::testing::UnderCi()) FAIL() << "missing shared data: " << var;  \
    GTEST_SKIP() << "shared data not found: " << var << " (set SMOOTHD_SHARED)";  \
  }

#endif  // SMOOTHD_TESTS_SUPPORT_SHARED_DATA_H_
