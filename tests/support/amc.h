// A minimal reader of CMU AMC motion files for the tests (the real file readers live in
// client/): each frame is a number line followed by "segment v1 v2 ..." lines.
#ifndef SMOOTHD_TESTS_SUPPORT_AMC_H_
#define SMOOTHD_TESTS_SUPPORT_AMC_H_

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace smoothd::testing {

// Value `index` (0-based) of segment `segment` in every frame, in frame order.
inline std::vector<double> ReadAmcChannel(const std::filesystem::path& path,
                                          const std::string& segment, int index) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<double> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string name;
    if (!(words >> name) || name != segment) continue;
    double v = 0.0;
    for (int i = 0; i <= index; ++i) {
      if (!(words >> v)) throw std::runtime_error(path.string() + ": short line for " + segment);
    }
    out.push_back(v);
  }
  return out;
}

// The paper's "channel 3": the root's sixth value (RZ, degrees) of CMU 11_01, 597 frames.
inline std::vector<double> ReadPaperChannel3(const std::filesystem::path& amc) {
  return ReadAmcChannel(amc, "root", 5);
}

}  // namespace smoothd::testing

#endif  // SMOOTHD_TESTS_SUPPORT_AMC_H_
