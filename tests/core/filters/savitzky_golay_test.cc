// Savitzky-Golay against scipy, exact rational arithmetic, Savitzky & Golay's tables and the
// identities of a least-squares polynomial. The reference numbers are scipy 1.10.1's
// scipy.signal.savgol_filter(mode='interp', delta=1/frame_rate), or, where scipy has lost digits
// (scipy/scipy#20825), the same filter in exact rational arithmetic; both are read from
// tests/reference/filters_scipy_reference.txt, which tests/reference/gen_filter_reference.py
// writes (its docstring gives the format and which source each case uses).
#include "core/filters/savitzky_golay.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/signal/clip.h"
#include "gtest/gtest.h"
#include "tests/support/reference_file.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

// Relative to max|expected| of the channel. The expected values are exact to 1e-11 (scipy
// where it is that close to exact rational arithmetic, else the exact ones); smoothd's
// weights are within ~1e-14 of exact, so 1e-9 is rounding's worst with a wide margin.
constexpr double kTolerance = 1e-9;

using ::smoothd::testing::ReferenceSignal;

struct Case {
  std::string name, filter, group, signal, source;
  int window = 0, polyorder = 0, derivative = 0;
  std::vector<double> output;
};

using Reference = testing::FilterReference<Case>;  // Savitzky-Golay cases only.

Case ParseCase(const testing::ReferenceBlock& block) {
  Case c;
  c.name = block.name;
  testing::ForEachBlockLine(block, [&](const std::string& key, std::istringstream& words) {
    if (testing::ParseCaseCommonKey(key, words, c)) {
      // filter, group, signal.
    } else if (key == "window") {
      words >> c.window;
    } else if (key == "polyorder") {
      words >> c.polyorder;
    } else if (key == "derivative") {
      words >> c.derivative;
    } else if (key == "source") {
      words >> c.source;
    } else if (key == "output") {
      c.output = testing::ParseDoubles(words);
    } else {
      throw std::runtime_error("unknown savitzky_golay case key " + key);
    }
  });
  return c;
}

const Reference& LoadReference() {
  static const Reference* ref = new Reference(testing::ReadFilterReference<Case>(
      testing::SourceDir() / "tests/reference/filters_scipy_reference.txt", "savitzky_golay",
      ParseCase));
  return *ref;
}

void ExpectCaseMatches(const Case& ref, const ReferenceSignal& signal,
                       const std::vector<double>& input) {
  SCOPED_TRACE(ref.name);
  const FrameMatrix x = Eigen::Map<const FrameMatrix>(input.data(), signal.frames, signal.channels);
  const absl::StatusOr<FrameMatrix> y = FilterSavitzkyGolay(
      ClipView::Of(x, signal.frame_rate), {ref.window, ref.polyorder}, ref.derivative);
  ASSERT_TRUE(y.ok()) << y.status();
  ASSERT_EQ(static_cast<size_t>(y->size()), ref.output.size());
  const double worst = testing::ExpectClose(
      std::vector<double>(y->data(), y->data() + y->size()), ref.output,
      testing::MaxAbsPerChannel(ref.output, signal.channels), kTolerance, "output", ref.source);
  std::cout << "[ " << (ref.source == "scipy" ? "  scipy  " : "  exact  ") << "] " << ref.name
            << ": " << worst << " of max|output|" << std::endl;
}

void ExpectGroupMatches(const std::string& group, size_t cases) {
  testing::ExpectEachCaseOfGroup(LoadReference(), group, cases, ExpectCaseMatches);
}

TEST(SavitzkyGolayScipyTest, ReferenceFileHoldsTheGroupsTested) {
  // A case the generator writes but no test reads would be a check that never runs.
  const std::map<std::string, size_t> expected = {
      {"windows", 20}, {"real_clip", 2}, {"frame_rate_1000", 1}, {"gaps", 1}};
  EXPECT_EQ(testing::CasesPerGroup(LoadReference().cases), expected);
  // Where scipy 1.10.1 is exact to 1e-11 it is the reference: the small windows.
  for (const char* name : {"sg_w5_p2_d2", "sg_w11_p3_d3", "sg_w21_p4_d2", "sg_w31_p5_d0"}) {
    EXPECT_EQ(LoadReference().cases.at(name).source, "scipy") << name;
  }
  for (const char* name : {"sg_w31_p5_d1", "sg_w51_p6_d0", "sg_w101_p10_d0"}) {
    EXPECT_EQ(LoadReference().cases.at(name).source, "exact") << name;
  }
}

TEST(SavitzkyGolayScipyTest, WindowsPolyordersAndDerivativesMatchSavgolFilter) {
  // Windows 1-101 (101: the whole clip, the ends' polynomial everywhere but the middle frame),
  // polyorders 0-10, derivatives 0-3 per second^d at 120 frames per second.
  ExpectGroupMatches("windows", 20);
}

TEST(SavitzkyGolayScipyTest, AThousandFramesPerSecondAndTwoChannelsMatchSavgolFilter) {
  ExpectGroupMatches("frame_rate_1000", 1);
}

TEST(SavitzkyGolayScipyTest, GapsAreFilledLinearlyThenSmoothedLikeSavgolFilter) {
  // scipy smoothed np.interp's fill (linear inside, constant at the ends: FillGapsLinear).
  const ReferenceSignal& signal = LoadReference().signals.at("gaps_120hz");
  ASSERT_TRUE(std::isnan(signal.input[0]));
  ExpectGroupMatches("gaps", 1);
}

TEST(SavitzkyGolayScipyTest, PaperClipMatchesSavgolFilter) {
  SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
  testing::ExpectEachCaseOfGroup(LoadReference(), "real_clip", 2, ExpectCaseMatches, amc);
}

// Identities and tables.

std::vector<double> Weights(int window, int polyorder, int derivative, double rate, int position) {
  const absl::StatusOr<std::vector<double>> w =
      SavitzkyGolayCoefficients({window, polyorder}, derivative, rate, position);
  EXPECT_TRUE(w.ok()) << w.status();
  return w.ok() ? *w : std::vector<double>();
}

void ExpectWeights(const std::vector<double>& actual, const std::vector<double>& numerators,
                   double denominator) {
  ASSERT_EQ(actual.size(), numerators.size());
  for (size_t j = 0; j < actual.size(); ++j) {
    const double expected = numerators[j] / denominator;
    EXPECT_NEAR(actual[j], expected, 1e-14 * std::max(1.0, std::abs(expected))) << j;
  }
}

TEST(SavitzkyGolayTest, ConvolutionCoefficientsAreSavitzkyAndGolaysTables) {
  // Savitzky & Golay's (1964) tables of convolution integers and normalizers (smoothing,
  // quadratic/cubic and quartic; 1st and 2nd derivative, quadratic), at one sample per second so
  // the derivatives are per sample.
  ExpectWeights(Weights(5, 2, 0, 1.0, 2), {-3, 12, 17, 12, -3}, 35);
  ExpectWeights(Weights(7, 2, 0, 1.0, 3), {-2, 3, 6, 7, 6, 3, -2}, 21);
  ExpectWeights(Weights(7, 3, 0, 1.0, 3), {-2, 3, 6, 7, 6, 3, -2}, 21);  // Cubic = quadratic.
  ExpectWeights(Weights(5, 2, 1, 1.0, 2), {-2, -1, 0, 1, 2}, 10);
  ExpectWeights(Weights(5, 2, 2, 1.0, 2), {2, -1, -2, -1, 2}, 7);
  ExpectWeights(Weights(7, 4, 0, 1.0, 3), {5, -30, 75, 131, 75, -30, 5}, 231);
  // Per second: the per-sample weights times frame_rate^derivative.
  ExpectWeights(Weights(5, 2, 1, 120.0, 2), {-240, -120, 0, 120, 240}, 10);
}

TEST(SavitzkyGolayTest, EndWeightsAreTheLeastSquaresLineAtTheFirstSample) {
  // By hand: the least-squares line through samples 0, 1, 2 evaluated at 0 is
  // (5 x0 + 2 x1 - x2) / 6, its slope (x2 - x0) / 2.
  ExpectWeights(Weights(3, 1, 0, 1.0, 0), {5, 2, -1}, 6);
  ExpectWeights(Weights(3, 1, 1, 1.0, 0), {-1, 0, 1}, 2);
}

// A polynomial in t = frame / rate of degree 3, and its derivatives per second.
double Cubic(double t, int derivative) {
  switch (derivative) {
    case 0:
      return 12.0 - 30.0 * t + 45.0 * t * t - 9.0 * t * t * t;
    case 1:
      return -30.0 + 90.0 * t - 27.0 * t * t;
    case 2:
      return 90.0 - 54.0 * t;
    case 3:
      return -54.0;
  }
  return 0.0;
}

TEST(SavitzkyGolayTest, PolynomialOfDegreeUpToPolyorderIsReproducedWithItsDerivatives) {
  // A least-squares polynomial of degree >= 3 through samples of a cubic is the cubic: every
  // output, ends included, is the cubic's value or derivative. 1e-10 of the largest value of
  // each derivative over the clip is rounding with the derivatives' 120^d weights.
  constexpr double kRate = 120.0;
  constexpr int kFrames = 80;
  FrameMatrix x(kFrames, 1);
  for (int f = 0; f < kFrames; ++f) x(f, 0) = Cubic(f / kRate, 0);
  for (const auto& [window, polyorder] : {std::pair{11, 3}, {7, 4}, {21, 5}, {79, 10}}) {
    for (int d = 0; d <= 3; ++d) {
      const absl::StatusOr<FrameMatrix> y =
          FilterSavitzkyGolay(ClipView::Of(x, kRate), {window, polyorder}, d);
      ASSERT_TRUE(y.ok()) << y.status();
      double scale = 0.0;
      for (int f = 0; f < kFrames; ++f) scale = std::max(scale, std::abs(Cubic(f / kRate, d)));
      for (int f = 0; f < kFrames; ++f) {
        EXPECT_NEAR((*y)(f, 0), Cubic(f / kRate, d), 1e-10 * scale)
            << "window " << window << ", polyorder " << polyorder << ", d " << d << ", frame " << f;
      }
    }
  }
  // Below its degree the fit is not the polynomial: at the first frame a quadratic fitted to the
  // first 21 samples misses the cubic (in the middle it does not: centered, the odd cubic term
  // has no effect, so quadratic and cubic smoothing weights are the same).
  const absl::StatusOr<FrameMatrix> quadratic =
      FilterSavitzkyGolay(ClipView::Of(x, kRate), {21, 2});
  ASSERT_TRUE(quadratic.ok());
  EXPECT_GT(std::abs((*quadratic)(0, 0) - x(0, 0)), 1e-3);
  EXPECT_NEAR((*quadratic)(40, 0), x(40, 0), 1e-12 * 12.0);
}

TEST(SavitzkyGolayTest, ConstantPassesUnchangedAndItsDerivativesAreZero) {
  const FrameMatrix x = FrameMatrix::Constant(30, 2, 1500.25);
  for (int d = 0; d <= 3; ++d) {
    const absl::StatusOr<FrameMatrix> y = FilterSavitzkyGolay(ClipView::Of(x, 120.0), {9, 3}, d);
    ASSERT_TRUE(y.ok()) << y.status();
    // Rounding: 1e-12 of the value, times 120^d for the derivative weights.
    const double tolerance = 1e-12 * 1500.25 * std::pow(120.0, d);
    for (int64_t i = 0; i < y->size(); ++i) {
      EXPECT_NEAR(y->data()[i], d == 0 ? 1500.25 : 0.0, tolerance) << "d " << d;
    }
  }
}

TEST(SavitzkyGolayTest, WindowOfOneIsTheIdentity) {
  FrameMatrix x(4, 1);
  x << 1.5, -2.25, 1e3, 7.0;
  const absl::StatusOr<FrameMatrix> y = FilterSavitzkyGolay(ClipView::Of(x, 120.0), {1, 0});
  ASSERT_TRUE(y.ok()) << y.status();
  EXPECT_EQ(*y, x);
}

TEST(SavitzkyGolayTest, GapsInAStraightLineGiveTheStraightLine) {
  // FillGapsLinear puts interior gaps on the line, and a fit of degree >= 1 keeps a line
  // everywhere, ends included.
  FrameMatrix x(60, 1);
  for (int f = 0; f < 60; ++f) x(f, 0) = 2.0 - 0.75 * f;
  FrameMatrix with_gaps = x;
  for (int f : {1, 2, 3, 20, 21, 22, 23, 24, 25, 26, 40, 57, 58}) with_gaps(f, 0) = NAN;
  const absl::StatusOr<FrameMatrix> y =
      FilterSavitzkyGolay(ClipView::Of(with_gaps, 120.0), {11, 3});
  ASSERT_TRUE(y.ok()) << y.status();
  for (int f = 0; f < 60; ++f) {
    ASSERT_FALSE(std::isnan((*y)(f, 0)));
    EXPECT_NEAR((*y)(f, 0), x(f, 0), 1e-12 * 43.0) << f;
  }
  const absl::StatusOr<FrameMatrix> slope =
      FilterSavitzkyGolay(ClipView::Of(with_gaps, 120.0), {11, 3}, 1);
  ASSERT_TRUE(slope.ok());
  for (int f = 0; f < 60; ++f) EXPECT_NEAR((*slope)(f, 0), -0.75 * 120.0, 1e-9) << f;
}

TEST(SavitzkyGolayTest, GapsAtTheEndsLeaveNoNaN) {
  FrameMatrix x(30, 2);
  for (int f = 0; f < 30; ++f) x.row(f) << std::sin(0.2 * f), std::cos(0.3 * f);
  x(0, 0) = x(1, 0) = x(29, 1) = NAN;
  const absl::StatusOr<FrameMatrix> y = FilterSavitzkyGolay(ClipView::Of(x, 120.0), {7, 2}, 2);
  ASSERT_TRUE(y.ok()) << y.status();
  for (int64_t i = 0; i < y->size(); ++i) EXPECT_FALSE(std::isnan(y->data()[i]));
}

TEST(SavitzkyGolayTest, ChannelsSmoothedTogetherEqualEachSmoothedAlone) {
  // The middle frames run the same sums per channel; the ends go through a matrix product whose
  // blocking may depend on the channel count, hence equality to rounding (1e-15 of the values).
  const ReferenceSignal& signal = LoadReference().signals.at("gaps_120hz");
  const FrameMatrix clip =
      Eigen::Map<const FrameMatrix>(signal.input.data(), signal.frames, signal.channels);
  const absl::StatusOr<FrameMatrix> together =
      FilterSavitzkyGolay(ClipView::Of(clip, 120.0), {15, 4}, 1);
  ASSERT_TRUE(together.ok()) << together.status();
  for (int64_t c = 0; c < signal.channels; ++c) {
    const FrameMatrix column = clip.col(c);
    const absl::StatusOr<FrameMatrix> alone =
        FilterSavitzkyGolay(ClipView::Of(column, 120.0), {15, 4}, 1);
    ASSERT_TRUE(alone.ok()) << alone.status();
    const double scale = alone->cwiseAbs().maxCoeff();
    EXPECT_LE((together->col(c) - alone->col(0)).cwiseAbs().maxCoeff(), 1e-15 * scale);
  }
}

// Errors.

TEST(SavitzkyGolayTest, InvalidParametersNameTheFieldAndTheReason) {
  auto message = [](SavitzkyGolayParams params, int64_t frames) {
    return std::string(ValidateSavitzkyGolayParams(params, frames).message());
  };
  // At least 1: the parameter table's range (savitzky_golay.cc); odd: the window's own check.
  EXPECT_EQ(message({10, 3}, 100),
            "savitzky_golay.window = 10: must be odd (2h + 1 samples centered on the output "
            "sample)");
  EXPECT_EQ(message({0, 0}, 100), "savitzky_golay.window = 0: must be >= 1");
  EXPECT_EQ(message({-3, 0}, 100), "savitzky_golay.window = -3: must be >= 1");
  EXPECT_EQ(message({11, -1}, 100), "savitzky_golay.polyorder = -1: must be between 0 and 10");
  EXPECT_EQ(message({31, 11}, 100), "savitzky_golay.polyorder = 11: must be between 0 and 10");
  EXPECT_EQ(message({5, 5}, 100),
            "savitzky_golay.polyorder = 5: must be below window = 5 (more coefficients than "
            "samples leave the fit undetermined)");
  EXPECT_EQ(message({11, 3}, 7), "savitzky_golay.window = 11: exceeds the clip's 7 frames");
  EXPECT_TRUE(ValidateSavitzkyGolayParams({11, 3}, 11).ok());
  EXPECT_TRUE(ValidateSavitzkyGolayParams({11, 10}, 11).ok());
  EXPECT_TRUE(
      ValidateSavitzkyGolayParams(SavitzkyGolayParams(), std::numeric_limits<int64_t>::max()).ok());

  const FrameMatrix x = FrameMatrix::Constant(7, 1, 1.0);
  EXPECT_EQ(FilterSavitzkyGolay(ClipView::Of(x, 120.0), {11, 3}).status().message(),
            "savitzky_golay.window = 11: exceeds the clip's 7 frames");
  for (int d : {-1, 4}) {
    EXPECT_EQ(FilterSavitzkyGolay(ClipView::Of(x, 120.0), {5, 3}, d).status().message(),
              "savitzky_golay.derivative = " + std::to_string(d) +
                  ": must be between 0 and polyorder = 3 (a polynomial's higher derivatives "
                  "are 0)");
  }
  EXPECT_EQ(SavitzkyGolayCoefficients({5, 2}, 0, 120.0, 5).status().message(),
            "savitzky_golay position = 5: must be a sample of the window, 0 to 4");
  EXPECT_EQ(SavitzkyGolayCoefficients({5, 2}, 0, -1.0, 2).status().message(),
            "clip.frame_rate = -1: must be between 0.001 and 1e+07 frames per second");
  FrameMatrix bad = FrameMatrix::Constant(7, 1, 1.0);
  bad(2, 0) = -INFINITY;
  EXPECT_EQ(FilterSavitzkyGolay(ClipView::Of(bad, 120.0), {5, 2}).status().message(),
            "clip sample at frame 2, channel 0 is -Inf: samples must be finite (NaN marks a "
            "missing sample)");
}

}  // namespace
}  // namespace smoothd
