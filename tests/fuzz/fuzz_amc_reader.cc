// ReadAmc on arbitrary bytes as the motion, with a fixed small skeleton (root, a bone without
// dof, a 3-dof and a 1-dof bone), then, when it reads, the round trip through WriteAmc.
#include <cstddef>
#include <cstdint>
#include <string>

#include "client/formats/amc_format.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/reader_checks.h"

namespace {

constexpr char kAsf[] =
    ":version 1.10\n"
    ":units\n"
    "  angle deg\n"
    ":root\n"
    "   order TX TY TZ RX RY RZ\n"
    "   axis XYZ\n"
    ":bonedata\n"
    "  begin\n"
    "     name lhipjoint\n"
    "     direction 0 -1 0\n"
    "  end\n"
    "  begin\n"
    "     name lfemur\n"
    "    dof rx ry rz\n"
    "    limits (-160.0 20.0)\n"
    "           (-70.0 70.0)\n"
    "           (-60.0 70.0)\n"
    "  end\n"
    "  begin\n"
    "     name ltibia\n"
    "    dof rx\n"
    "  end\n"
    ":hierarchy\n"
    "  begin\n"
    "    root lhipjoint\n"
    "  end\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace smoothd;
  static const std::string asf = [] {
    std::string path = fuzz::TempPath("skeleton.asf");
    fuzz::WriteFile(path, kAsf);
    return path;
  }();
  static const std::string in = fuzz::TempPath("in.amc");
  static const std::string out = fuzz::TempPath("out.amc");
  fuzz::WriteFile(in, data, size);
  const absl::StatusOr<client::MocapClip> clip = client::ReadAmc(in, asf);
  if (!clip.ok()) {
    SMOOTHD_FUZZ_CHECK(clip.status().code() == absl::StatusCode::kInvalidArgument,
                       clip.status().ToString());
    return 0;
  }
  fuzz::CheckShape(*clip, /*missing_allowed=*/false);
  fuzz::CheckRoundTrip(*clip, out, [] { return client::ReadAmc(out, asf); });
  return 0;
}
