// Helpers for the file-format tests: a scratch folder per test (never the repository) and a
// comparison of two texts that lets a number be spelled differently but not change value.
#ifndef SMOOTHD_TESTS_CLIENT_FORMAT_TEST_UTIL_H_
#define SMOOTHD_TESTS_CLIENT_FORMAT_TEST_UTIL_H_

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "client/formats/text_file.h"
#include "gtest/gtest.h"

namespace smoothd::testing {

// A fresh folder under the system's temp dir, removed with its contents when the test ends.
class ScratchDir {
 public:
  ScratchDir() {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (std::string("smoothd_formats_") + info->test_suite_name() + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  // Writes `text` to NAME in the folder; returns its path.
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name, std::ios::binary) << text;
    return File(name);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// gtest without gmock: EXPECT_TRUE(Contains(text, part)) prints both on failure.
inline ::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (text.find(part) != absl::string_view::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

inline std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Line by line, word by word (a CSV's commas are words too): equal words, or two numbers of
// the same double value ("0.0000" and "0", "-8.04084e-014" and "-8.04084e-14"). Line endings
// must match too.
inline void ExpectSameTextUpToNumberSpelling(const std::string& original_path,
                                             const std::string& written_path) {
  const std::string a = ReadBytes(original_path);
  const std::string b = ReadBytes(written_path);
  EXPECT_EQ(a.find("\r\n") != std::string::npos, b.find("\r\n") != std::string::npos)
      << "line endings differ";
  const std::vector<std::string> la = absl::StrSplit(absl::StrReplaceAll(a, {{",", " , "}}), '\n');
  const std::vector<std::string> lb = absl::StrSplit(absl::StrReplaceAll(b, {{",", " , "}}), '\n');
  ASSERT_EQ(la.size(), lb.size()) << original_path << " vs " << written_path;
  int reported = 0;
  for (size_t i = 0; i < la.size() && reported < 5; ++i) {
    const std::vector<absl::string_view> wa = client::SplitWords(la[i]);
    const std::vector<absl::string_view> wb = client::SplitWords(lb[i]);
    bool same = wa.size() == wb.size();
    for (size_t w = 0; same && w < wa.size(); ++w) {
      if (wa[w] == wb[w]) continue;
      const std::optional<double> x = client::ParseNumber(wa[w]);
      const std::optional<double> y = client::ParseNumber(wb[w]);
      same = x && y && *x == *y;
    }
    if (!same) {
      ADD_FAILURE() << "line " << i + 1 << " differs:\n  read:    " << la[i]
                    << "\n  written: " << lb[i];
      ++reported;
    }
  }
}

}  // namespace smoothd::testing

#endif  // SMOOTHD_TESTS_CLIENT_FORMAT_TEST_UTIL_H_
