// ReadAsf on arbitrary bytes as the skeleton; when it reads, a fixed small AMC motion (root
// and one 3-dof bone, which most seeds declare) is read with it and round-tripped.
#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/formats/amc_format.h"
#include "client/formats/asf_skeleton.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/reader_checks.h"

namespace {

constexpr char kAmc[] =
    ":FULLY-SPECIFIED\n"
    ":DEGREES\n"
    "1\n"
    "root 1 2 3 4 5 6\n"
    "lfemur 10 20 30\n"
    "2\n"
    "root 1.5 2.5 3.5 4.5 5.5 6.5\n"
    "lfemur 11 21 31\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace smoothd;
  static const std::string amc = [] {
    std::string path = fuzz::TempPath("motion.amc");
    fuzz::WriteFile(path, kAmc);
    return path;
  }();
  static const std::string in = fuzz::TempPath("in.asf");
  static const std::string out = fuzz::TempPath("out.amc");
  fuzz::WriteFile(in, data, size);
  const absl::StatusOr<client::AsfSkeleton> skeleton = client::ReadAsf(in);
  if (!skeleton.ok()) {
    SMOOTHD_FUZZ_CHECK(skeleton.status().code() == absl::StatusCode::kInvalidArgument,
                       skeleton.status().ToString());
    return 0;
  }
  for (const client::AsfSegment& segment : skeleton->segments) {
    SMOOTHD_FUZZ_CHECK(skeleton->Find(segment.name) != nullptr, segment.name);
  }
  const absl::StatusOr<client::MocapClip> clip = client::ReadAmc(amc, in);
  if (!clip.ok()) {
    SMOOTHD_FUZZ_CHECK(clip.status().code() == absl::StatusCode::kInvalidArgument,
                       clip.status().ToString());
    return 0;
  }
  fuzz::CheckShape(*clip, /*missing_allowed=*/false);
  fuzz::CheckRoundTrip(*clip, out, [&] { return client::ReadAmc(out, in); });
  return 0;
}
