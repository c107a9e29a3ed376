// The running median against scipy.ndimage.median_filter(mode="nearest") bit for bit, and,
// with missing samples, numpy.nanmedian over the same windows; both read from
// tests/reference/median_scipy_reference.txt, which tests/reference/gen_median_reference.py
// writes. Then the properties a spike remover must have, each checked against its identity.
#include "core/filters/running_median.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/signal/clip.h"
#include "gtest/gtest.h"
#include "tests/support/reference_file.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

using ::smoothd::testing::ReferenceSignal;

struct Case {
  std::string name, filter, group, signal, source;
  int window = 0;
  std::vector<double> output;
};

using Reference = testing::FilterReference<Case>;

Case ParseCase(const testing::ReferenceBlock& block) {
  Case c;
  c.name = block.name;
  testing::ForEachBlockLine(block, [&](const std::string& key, std::istringstream& words) {
    if (testing::ParseCaseCommonKey(key, words, c)) {
      // filter, group, signal.
    } else if (key == "window") {
      words >> c.window;
    } else if (key == "source") {
      words >> c.source;
    } else if (key == "output") {
      c.output = testing::ParseDoubles(words);
    } else {
      throw std::runtime_error("unknown running_median case key " + key);
    }
  });
  return c;
}

const Reference& LoadReference() {
  static const Reference* ref = new Reference(testing::ReadFilterReference<Case>(
      testing::SourceDir() / "tests/reference/median_scipy_reference.txt", "running_median",
      ParseCase));
  return *ref;
}

// Bitwise, so that NaN equals NaN and -0 differs from +0.
bool BitwiseEqual(const double* got, const std::vector<double>& want) {
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::bit_cast<uint64_t>(got[i]) != std::bit_cast<uint64_t>(want[i])) {
      ADD_FAILURE() << "first difference at index " << i << ": " << got[i] << " vs " << want[i];
      return false;
    }
  }
  return true;
}

FrameMatrix Median(const FrameMatrix& x, int window, double rate = 120.0) {
  absl::StatusOr<FrameMatrix> y = FilterRunningMedian(ClipView::Of(x, rate), {window});
  EXPECT_TRUE(y.ok()) << y.status();
  return y.ok() ? *y : FrameMatrix();
}

// Bit for bit: a median of an odd count is one of the samples, and the even counts' mean is
// numpy's (a + b) / 2.
void ExpectCaseMatches(const Case& ref, const ReferenceSignal& signal,
                       const std::vector<double>& input) {
  SCOPED_TRACE(ref.name);
  const FrameMatrix x = Eigen::Map<const FrameMatrix>(input.data(), signal.frames, signal.channels);
  const FrameMatrix y = Median(x, ref.window, signal.frame_rate);
  ASSERT_EQ(static_cast<size_t>(y.size()), ref.output.size());
  EXPECT_TRUE(BitwiseEqual(y.data(), ref.output));
}

TEST(RunningMedianScipyTest, ReferenceFileHoldsTheGroupsTested) {
  // A case the generator writes but no test reads would be a check that never runs.
  const std::map<std::string, size_t> expected = {
      {"windows", 9}, {"ties", 2}, {"gaps", 2}, {"real_clip", 2}};
  EXPECT_EQ(testing::CasesPerGroup(LoadReference().cases), expected);
}

TEST(RunningMedianScipyTest, WindowsFromOneToBeyondTheClipEqualMedianFilter) {
  // 1 (the identity) to 641 of 320 frames (every window reaches past both ends, where
  // mode="nearest" repeats the end sample).
  testing::ExpectEachCaseOfGroup(LoadReference(), "windows", 9, ExpectCaseMatches);
}

TEST(RunningMedianScipyTest, RepeatedValuesEqualMedianFilter) {
  testing::ExpectEachCaseOfGroup(LoadReference(), "ties", 2, ExpectCaseMatches);
}

TEST(RunningMedianScipyTest, GapsTakeTheMedianOfTheWindowsValidSamples) {
  // numpy.nanmedian of the clamped window: NaN only where the window holds no sample (the
  // middle of the 20-frame gap), the two middle samples' mean for an even count.
  const ReferenceSignal& signal = LoadReference().signals.at("gaps_120hz");
  ASSERT_TRUE(std::isnan(signal.input[0]));
  testing::ExpectEachCaseOfGroup(LoadReference(), "gaps", 2, ExpectCaseMatches);
  const Case& c = LoadReference().cases.at("median_gaps_w5");
  int64_t unfilled = 0;
  for (int64_t f = 0; f < signal.frames; ++f) unfilled += std::isnan(c.output[f * 2]) ? 1 : 0;
  // Unfilled where the window of 5 holds no sample: the middle 16 of the 20-frame gap, the
  // first frame (its window 0 0 0 1 2 lies in the 3-frame gap at the start) and the last 3 (the
  // 5-frame gap at the end, which the window repeats past the end).
  EXPECT_EQ(unfilled, 16 + 1 + 3);
}

TEST(RunningMedianScipyTest, PaperClipEqualsMedianFilter) {
  SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
  testing::ExpectEachCaseOfGroup(LoadReference(), "real_clip", 2, ExpectCaseMatches, amc);
}

// Properties.

TEST(RunningMedianTest, KeepsMonotoneStretchesAndStepsExactly) {
  // The median of a monotone window is its middle sample, and at the ends the window repeats
  // the end sample (0 0 0 1 2 -> 0, 0 0 1 2 3 -> 1): a ramp and a step come back unchanged,
  // where a linear smoother rounds the step's corners.
  FrameMatrix x(40, 1);
  for (int64_t f = 0; f < 40; ++f) x(f, 0) = f < 30 ? 0.5 * static_cast<double>(f) : 100.0;
  const FrameMatrix y = Median(x, 5);
  for (int64_t f = 0; f < 40; ++f) EXPECT_EQ(y(f, 0), x(f, 0)) << "frame " << f;
}

TEST(RunningMedianTest, RunsOfUpToHOutliersLeaveTheMedianAmongTheGoodSamples) {
  // A window of 2h + 1 holds at least h + 1 good samples when a run is at most h long: on a
  // constant the output is that constant exactly, whichever side the outliers fall on; on a
  // ramp it stays within the window's good samples. A run of h + 1 gets through.
  FrameMatrix constant = FrameMatrix::Constant(40, 1, 3.0);
  constant(10, 0) = 1e6;
  constant(11, 0) = -1e6;
  constant(25, 0) = 1e9;
  const FrameMatrix y = Median(constant, 5);
  EXPECT_TRUE((y.array() == 3.0).all());
  FrameMatrix ramp(40, 1);
  for (int64_t f = 0; f < 40; ++f) ramp(f, 0) = static_cast<double>(f);
  FrameMatrix spiked = ramp;
  spiked(12, 0) = spiked(13, 0) = 1e6;
  const FrameMatrix z = Median(spiked, 5);
  for (int64_t f = 2; f < 38; ++f) {
    EXPECT_GE(z(f, 0), ramp(f - 2, 0)) << "frame " << f;
    EXPECT_LE(z(f, 0), ramp(f + 2, 0)) << "frame " << f;
  }
  FrameMatrix three = FrameMatrix::Constant(20, 1, 3.0);
  three(8, 0) = three(9, 0) = three(10, 0) = 50.0;
  EXPECT_EQ(Median(three, 5)(9, 0), 50.0);
}

TEST(RunningMedianTest, WindowOneIsTheIdentityAndAConstantStaysConstant) {
  FrameMatrix x(50, 3);
  for (int64_t i = 0; i < x.size(); ++i) x.data()[i] = std::sin(0.37 * static_cast<double>(i));
  const FrameMatrix same = Median(x, 1);
  EXPECT_TRUE(BitwiseEqual(same.data(), std::vector<double>(x.data(), x.data() + x.size())));
  const FrameMatrix c = FrameMatrix::Constant(30, 2, -2.5);
  EXPECT_TRUE((Median(c, 7).array() == -2.5).all());
}

TEST(RunningMedianTest, InvalidWindowsNameTheFieldAndTheReason) {
  const FrameMatrix x = FrameMatrix::Constant(20, 1, 1.0);
  auto message = [&](int window) {
    return std::string(FilterRunningMedian(ClipView::Of(x, 120.0), {window}).status().message());
  };
  EXPECT_EQ(message(4),
            "running_median.window = 4: must be odd (2h + 1 samples centered on the output "
            "sample)");
  EXPECT_EQ(message(0), "running_median.window = 0: must be between 1 and 1001");
  EXPECT_EQ(message(1003), "running_median.window = 1003: must be between 1 and 1001");
  EXPECT_TRUE(FilterRunningMedian(ClipView::Of(x, 120.0), {1001}).ok());  // kMaxWindow.
}

}  // namespace
}  // namespace smoothd
