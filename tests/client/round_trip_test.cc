// Reading a shared clip and writing it back unsmoothed gives the same file: the same text
// (numbers may be spelled differently, e.g. "0.0000" as "0") and, read again, every sample
// bit for bit, since the writers print the shortest text that reads back as the same double.
#include <string>

#include "client/formats/mocap_clip.h"
#include "gtest/gtest.h"
#include "tests/client/format_test_util.h"
#include "tests/support/shared_data.h"

namespace smoothd::client {
namespace {

using ::smoothd::testing::ScratchDir;

void ExpectSameClip(const MocapClip& a, const MocapClip& b) {
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.frame_rate, b.frame_rate);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (size_t c = 0; c < a.channels.size(); ++c) {
    EXPECT_EQ(a.channels[c].name, b.channels[c].name);
    EXPECT_EQ(a.channels[c].kind, b.channels[c].kind) << a.channels[c].name;
  }
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (size_t i = 0; i < a.samples.size(); ++i) {
    ASSERT_EQ(a.samples[i], b.samples[i]) << "frame " << i / a.channels.size() + 1 << ", channel "
                                          << a.channels[i % a.channels.size()].name;
  }
}

// `relative` under shared/, with the ASF (for AMC) read from the same folder.
void ExpectRoundTrip(const std::filesystem::path& original, const std::string& asf = "") {
  ScratchDir dir;
  const ReadOptions options{.asf_path = asf};
  const absl::StatusOr<MocapClip> clip = ReadClip(original.string(), options);
  ASSERT_TRUE(clip.ok()) << clip.status();
  const std::string written = dir.File(original.filename().string());
  ASSERT_TRUE(WriteClip(*clip, written).ok());
  smoothd::testing::ExpectSameTextUpToNumberSpelling(original.string(), written);
  const absl::StatusOr<MocapClip> again = ReadClip(written, options);
  ASSERT_TRUE(again.ok()) << again.status();
  ExpectSameClip(*clip, *again);
}

TEST(RoundTripTest, Cmu0101Bvh) {
  SMOOTHD_REQUIRE_SHARED(path, "data/cmu/01_01.bvh");
  ExpectRoundTrip(path);
}

TEST(RoundTripTest, SyntheticSinusoidalBvh) {
  SMOOTHD_REQUIRE_SHARED(path, "data/synthetic/sinusoidal.bvh");
  ExpectRoundTrip(path);  // Its tab-indented motion lines come back indented.
}

TEST(RoundTripTest, PaperClip1101Amc) {
  SMOOTHD_REQUIRE_SHARED(path, "data/cmu/11_01.amc");
  ExpectRoundTrip(path, (path.parent_path() / "11.asf").string());  // CRLF lines stay CRLF.
}

TEST(RoundTripTest, Cmu0101Amc) {
  SMOOTHD_REQUIRE_SHARED(path, "data/cmu/01_01.amc");
  ExpectRoundTrip(path, (path.parent_path() / "01.asf").string());
}

TEST(RoundTripTest, OneEuroGroundTruthCsv) {
  SMOOTHD_REQUIRE_SHARED(path, "reference/one_euro/groundTruth.csv");
  ExpectRoundTrip(path);  // The timestamps are kept as read, not recomputed from the rate.
}

// AMC -> CSV -> clip: the same channels (the names give back the kinds), samples and rate.
TEST(RoundTripTest, AmcThroughCsvKeepsChannelsKindsAndSamples) {
  SMOOTHD_REQUIRE_SHARED(path, "data/cmu/11_01.amc");
  ScratchDir dir;
  const absl::StatusOr<MocapClip> amc = ReadClip(path.string());
  ASSERT_TRUE(amc.ok()) << amc.status();
  ASSERT_TRUE(WriteClip(*amc, dir.File("11_01.csv"), ClipFormat::kCsv).ok());
  absl::StatusOr<MocapClip> csv = ReadClip(dir.File("11_01.csv"));
  ASSERT_TRUE(csv.ok()) << csv.status();
  // The time column i / 120 printed shortest: the mean step is 1/120 to within rounding.
  EXPECT_NEAR(csv->frame_rate, 120.0, 1e-9);
  csv->frame_rate = amc->frame_rate;
  csv->format = amc->format;
  ExpectSameClip(*amc, *csv);
}

}  // namespace
}  // namespace smoothd::client
