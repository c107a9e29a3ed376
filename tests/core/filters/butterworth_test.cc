// The zero-phase Butterworth against scipy, and against the identities a low-pass obeys. The
// reference numbers are scipy 1.10.1's scipy.signal.butter and filtfilt, read from
// tests/reference/filters_scipy_reference.txt; tests/reference/gen_filter_reference.py writes it
// and its docstring gives the format and conventions (odd padding of 3 (order + 1) samples, or
// frames - 1 on a shorter clip; gaps filled with np.interp, smoothd's linear fill).
#include "core/filters/butterworth.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <numbers>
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

// Outputs relative to max|x| of the channel. The accepted designs keep the (b, a) form's
// rounding, scipy's and smoothd's, below ~1e-10 max|x| of the exact filtfilt
// (core/filters/butterworth.h; the reference file's comments give scipy's distance to a 50-digit
// filtfilt, case by case): 1e-9 leaves a factor 10 over the worst that rounding can do, and nothing
// for a wrong formula.
constexpr double kOutputTolerance = 1e-9;
// Coefficients relative to max|coefficient|: both compute the same formulas in double, and
// differ by a few roundings (~1e-16); 1e-13 still catches a wrong pole, gain or prewarping.
constexpr double kCoefficientTolerance = 1e-13;

using ::smoothd::testing::ReferenceSignal;

struct Case {
  std::string name, filter, group, signal;
  int order = 0;
  double cutoff_hz = 0.0;
  int64_t padlen = 0;
  std::vector<double> b, a, output;
};

using Reference = testing::FilterReference<Case>;  // Butterworth cases only.

Case ParseCase(const testing::ReferenceBlock& block) {
  Case c;
  c.name = block.name;
  testing::ForEachBlockLine(block, [&](const std::string& key, std::istringstream& words) {
    if (testing::ParseCaseCommonKey(key, words, c)) {
      // filter, group, signal.
    } else if (key == "order") {
      words >> c.order;
    } else if (key == "cutoff_hz") {
      c.cutoff_hz = testing::ParseDoubles(words).at(0);
    } else if (key == "padlen") {
      words >> c.padlen;
    } else if (key == "b") {
      c.b = testing::ParseDoubles(words);
    } else if (key == "a") {
      c.a = testing::ParseDoubles(words);
    } else if (key == "output") {
      c.output = testing::ParseDoubles(words);
    } else {
      throw std::runtime_error("unknown butterworth case key " + key);
    }
  });
  return c;
}

const Reference& LoadReference() {
  static const Reference* ref = new Reference(testing::ReadFilterReference<Case>(
      testing::SourceDir() / "tests/reference/filters_scipy_reference.txt", "butterworth",
      ParseCase));
  return *ref;
}

// Compares one case's coefficients and filtfilt output with scipy's, on `input` (the signal's
// samples, frame-major, NaN for a gap).
void ExpectCaseMatchesScipy(const Case& ref, const ReferenceSignal& signal,
                            const std::vector<double>& input) {
  SCOPED_TRACE(ref.name);
  const absl::StatusOr<TransferFunction> tf =
      ButterworthLowPass(ref.order, ref.cutoff_hz, signal.frame_rate);
  ASSERT_TRUE(tf.ok()) << tf.status();
  const double b_error =
      testing::ExpectClose(tf->b, ref.b, {testing::MaxAbs(ref.b)}, kCoefficientTolerance, "b");
  const double a_error =
      testing::ExpectClose(tf->a, ref.a, {testing::MaxAbs(ref.a)}, kCoefficientTolerance, "a");
  EXPECT_EQ(ButterworthPadLength(ref.order, signal.frames), ref.padlen);

  const FrameMatrix x = Eigen::Map<const FrameMatrix>(input.data(), signal.frames, signal.channels);
  const absl::StatusOr<FrameMatrix> y =
      FilterButterworth(ClipView::Of(x, signal.frame_rate), {ref.order, ref.cutoff_hz});
  ASSERT_TRUE(y.ok()) << y.status();
  const std::vector<double> out(y->data(), y->data() + y->size());
  const double error =
      testing::ExpectClose(out, ref.output, testing::MaxAbsPerChannel(input, signal.channels),
                           kOutputTolerance, "filtfilt output");
  std::cout << "[  scipy   ] " << ref.name << ": b " << b_error << ", a " << a_error << ", output "
            << error << " (of max|x|)" << std::endl;
}

void ExpectGroupMatchesScipy(const std::string& group, size_t cases) {
  testing::ExpectEachCaseOfGroup(LoadReference(), group, cases, ExpectCaseMatchesScipy);
}

TEST(ButterworthScipyTest, ReferenceFileHoldsTheGroupsTested) {
  // A case the generator writes but no test reads would be a check that never runs.
  const std::map<std::string, size_t> expected = {
      {"orders_cutoffs", 15}, {"range_ends", 6}, {"frame_rate_1000", 5},
      {"real_clip", 3},       {"gaps", 1},       {"short_clips", 6}};
  EXPECT_EQ(testing::CasesPerGroup(LoadReference().cases), expected);
}

TEST(ButterworthScipyTest, OrdersOneToFourAtOneToFiftyHzMatchFiltfilt) {
  // Orders 1-4 at 1, 6, 20, 50 Hz and 120 frames per second, on a random walk, a sine with
  // noise and a marker 1.5 m from the origin; order 4 at 1 Hz is refused (below).
  ExpectGroupMatchesScipy("orders_cutoffs", 15);
}

TEST(ButterworthScipyTest, EndsOfTheAcceptedCutoffRangeMatchFiltfilt) {
  // Just inside ButterworthCutoffRange for orders 2-4, where (b, a) is at its least precise:
  // the match holds over the whole accepted range, not only at comfortable cutoffs.
  ExpectGroupMatchesScipy("range_ends", 6);
}

TEST(ButterworthScipyTest, AThousandFramesPerSecondMatchesFiltfilt) {
  ExpectGroupMatchesScipy("frame_rate_1000", 5);
}

TEST(ButterworthScipyTest, ShortClipsPadWithFramesMinusOneLikeFiltfilt) {
  // 2, 5 and 9 frames at order 2 (padlen 9) and 15 at order 4 (padlen 15): padlen = frames - 1;
  // 10 frames at order 1 and 16 at order 4 just exceed the default and keep it.
  ExpectGroupMatchesScipy("short_clips", 6);
  EXPECT_EQ(ButterworthPadLength(2, 9), 8);
  EXPECT_EQ(ButterworthPadLength(2, 10), 9);
  EXPECT_EQ(ButterworthPadLength(4, 1), 0);
}

TEST(ButterworthScipyTest, GapsAreFilledLinearlyThenFilteredLikeFiltfilt) {
  // scipy filtered np.interp's fill (linear inside, constant at the ends: smoothd's
  // FillGapsLinear) of gaps that include the first two and the last four frames.
  const std::vector<const Case*> refs = LoadReference().Group("gaps");
  ASSERT_EQ(refs.size(), 1u);
  const ReferenceSignal& signal = LoadReference().signals.at(refs[0]->signal);
  ASSERT_TRUE(std::isnan(signal.input[0]));
  ExpectCaseMatchesScipy(*refs[0], signal, signal.input);
  for (double v : refs[0]->output) ASSERT_FALSE(std::isnan(v));
}

TEST(ButterworthScipyTest, PaperClipMatchesFiltfilt) {
  SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
  testing::ExpectEachCaseOfGroup(LoadReference(), "real_clip", 3, ExpectCaseMatchesScipy, amc);
}

// Identities.

std::vector<double> Filter(const std::vector<double>& x, ButterworthParams params,
                           double frame_rate = 120.0) {
  const FrameMatrix m = FrameMatrix::Map(x.data(), static_cast<Eigen::Index>(x.size()), 1);
  const absl::StatusOr<FrameMatrix> y = FilterButterworth(ClipView::Of(m, frame_rate), params);
  EXPECT_TRUE(y.ok()) << y.status();
  if (!y.ok()) return {};
  return std::vector<double>(y->data(), y->data() + y->size());
}

TEST(ButterworthTest, DcGainIsOne) {
  // A Butterworth low-pass has H(1) = sum(b) / sum(a) = 1 (the analog prototype's H(0) = 1,
  // kept by the bilinear transform). The rounding of sum(a), a sum of coefficients of size ~1 to
  // a small number ~ t^order, is what the accepted range bounds: 1e-10 covers its ends.
  for (int order = 1; order <= ButterworthParams::kMaxOrder; ++order) {
    const CutoffRange range = ButterworthCutoffRange(order, 120.0);
    for (double cutoff : {range.lowest_hz * 1.001, 1.5, 6.0, 20.0, 50.0}) {
      const absl::StatusOr<TransferFunction> tf = ButterworthLowPass(order, cutoff, 120.0);
      ASSERT_TRUE(tf.ok()) << tf.status();
      double sum_b = 0.0, sum_a = 0.0;
      for (double v : tf->b) sum_b += v;
      for (double v : tf->a) sum_a += v;
      EXPECT_NEAR(sum_b / sum_a, 1.0, 1e-10) << "order " << order << ", " << cutoff << " Hz";
      EXPECT_EQ(tf->a[0], 1.0);
      ASSERT_EQ(tf->b.size(), static_cast<size_t>(order) + 1);
    }
  }
}

TEST(ButterworthTest, ConstantSignalPassesUnchanged) {
  // DC gain 1 and a start from the steady state: no transient, at either end. Rounding only:
  // 1e-12 of the value at 6 Hz, far inside the accepted range.
  for (int order = 1; order <= ButterworthParams::kMaxOrder; ++order) {
    for (int frames : {2, 7, 300}) {
      const std::vector<double> y = Filter(std::vector<double>(frames, 1234.5), {order, 6.0});
      ASSERT_EQ(y.size(), static_cast<size_t>(frames));
      for (double v : y) EXPECT_NEAR(v, 1234.5, 1e-12 * 1234.5) << "order " << order;
    }
  }
}

TEST(ButterworthTest, SinesPassWithTheSquaredButterworthGainAndNoLag) {
  // The bilinear-transform Butterworth has |H(f)|^2 = 1 / (1 + (tan(pi f / fs) /
  // tan(pi fc / fs))^(2 order)) exactly; forward-backward applies it twice with zero phase, so
  // away from the ends (where the transients have died out) the output is gain * input, sample
  // for sample. A lag of 0.01 frame would already be an error of 0.026 % of the amplitude at
  // 0.5 Hz; 1e-6 of the amplitude bounds what is left of the transients.
  constexpr double kRate = 120.0, kAmplitude = 10.0;
  for (int order = 1; order <= ButterworthParams::kMaxOrder; ++order) {
    for (double f : {0.5, 3.0, 6.0, 20.0}) {
      std::vector<double> x(1200);
      for (size_t i = 0; i < x.size(); ++i) {
        x[i] =
            kAmplitude * std::sin(2 * std::numbers::pi * f * static_cast<double>(i) / kRate + 0.3);
      }
      const std::vector<double> y = Filter(x, {order, 6.0});
      ASSERT_EQ(y.size(), x.size());
      const double ratio =
          std::tan(std::numbers::pi * f / kRate) / std::tan(std::numbers::pi * 6.0 / kRate);
      const double gain = 1.0 / (1.0 + std::pow(ratio, 2 * order));
      double worst = 0.0;
      for (size_t i = 300; i < 900; ++i) worst = std::max(worst, std::abs(y[i] - gain * x[i]));
      EXPECT_LE(worst, 1e-6 * kAmplitude) << "order " << order << ", " << f << " Hz";
      if (f == 6.0) {
        EXPECT_DOUBLE_EQ(gain, 0.5);  // -6 dB at the cutoff after two passes.
      }
    }
  }
}

TEST(ButterworthTest, PeakOfASlowSineStaysOnItsFrame) {
  // Zero phase seen on one peak: a 1 Hz cosine's peak (frame 150 at 120 Hz) is the output's
  // peak too, of height |H(1 Hz)|^2 = 1 / (1 + (tan(pi / 120) / tan(pi 6 / 120))^4) = 0.99925.
  std::vector<double> x(600);
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = std::cos(2 * std::numbers::pi * 1.0 * (static_cast<double>(i) - 150.0) / 120.0);
  }
  const std::vector<double> y = Filter(x, ButterworthParams());
  const auto peak = std::max_element(y.begin() + 100, y.begin() + 200);
  EXPECT_EQ(peak - y.begin(), 150);
  const double ratio =
      std::tan(std::numbers::pi / 120.0) / std::tan(std::numbers::pi * 6.0 / 120.0);
  EXPECT_NEAR(*peak, 1.0 / (1.0 + std::pow(ratio, 4)), 1e-9);
  EXPECT_NEAR(*peak, 0.99925, 1e-5);
}

TEST(ButterworthTest, GapInAStraightLineIsFilledWithTheLine) {
  // FillGapsLinear puts the gap on the line; a zero-phase filter of DC gain 1 keeps a line
  // (its symmetric impulse response sums to 1 and has no first moment). Near the ends the
  // start from a constant's steady state leaves a transient, so the check is the middle, where
  // it has decayed below 1e-9 of the values.
  std::vector<double> x(400);
  for (size_t i = 0; i < x.size(); ++i) x[i] = 3.0 + 0.5 * static_cast<double>(i);
  std::vector<double> with_gap = x;
  for (size_t i = 190; i < 215; ++i) with_gap[i] = NAN;
  const std::vector<double> y = Filter(with_gap, ButterworthParams());
  ASSERT_EQ(y.size(), x.size());
  for (double v : y) ASSERT_FALSE(std::isnan(v));
  for (size_t i = 120; i < 280; ++i) EXPECT_NEAR(y[i], x[i], 1e-9 * 203.0) << i;
}

TEST(ButterworthTest, GapsAtTheEndsLeaveNoNaN) {
  std::vector<double> x(50, 1.0);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.1 * static_cast<double>(i));
  for (size_t i : {0, 1, 2, 47, 48, 49}) x[i] = NAN;
  for (double v : Filter(x, {4, 20.0})) EXPECT_FALSE(std::isnan(v));
}

TEST(ButterworthTest, OneFrameClipIsReturnedUnchanged) {
  EXPECT_EQ(Filter({42.25}, ButterworthParams()), std::vector<double>{42.25});
}

TEST(ButterworthTest, ChannelsFilteredTogetherEqualEachFilteredAlone) {
  // The frame-major pass runs the same operations per channel: bit for bit equal.
  const ReferenceSignal& signal = LoadReference().signals.at("gaps_120hz");
  const FrameMatrix clip =
      Eigen::Map<const FrameMatrix>(signal.input.data(), signal.frames, signal.channels);
  const absl::StatusOr<FrameMatrix> together =
      FilterButterworth(ClipView::Of(clip, 120.0), {3, 8.0});
  ASSERT_TRUE(together.ok()) << together.status();
  for (int64_t c = 0; c < signal.channels; ++c) {
    const FrameMatrix column = clip.col(c);
    const absl::StatusOr<FrameMatrix> alone =
        FilterButterworth(ClipView::Of(column, 120.0), {3, 8.0});
    ASSERT_TRUE(alone.ok()) << alone.status();
    EXPECT_EQ(FrameMatrix(together->col(c)), *alone) << "channel " << c;
  }
}

// Limits and errors.

TEST(ButterworthTest, CutoffRangeIsWhereTheDesignIsAccepted) {
  // The header's numbers: lowest cutoffs at 120 frames per second (frame_rate / pi *
  // atan(10^(-6 / order))), and the highest frame rate for 6 Hz at order 4.
  EXPECT_NEAR(ButterworthCutoffRange(2, 120.0).lowest_hz, 0.0382, 1e-4);
  EXPECT_NEAR(ButterworthCutoffRange(3, 120.0).lowest_hz, 0.382, 1e-3);
  EXPECT_NEAR(ButterworthCutoffRange(4, 120.0).lowest_hz, 1.2075, 1e-4);
  EXPECT_NEAR(ButterworthCutoffRange(4, 120.0).highest_hz, 60.0 - 1.2075, 1e-4);
  EXPECT_NEAR(6.0 * 120.0 / ButterworthCutoffRange(4, 120.0).lowest_hz, 596.2, 0.1);
  for (int order = 1; order <= ButterworthParams::kMaxOrder; ++order) {
    for (double rate : {60.0, 120.0, 1000.0}) {
      const CutoffRange range = ButterworthCutoffRange(order, rate);
      EXPECT_TRUE(ButterworthLowPass(order, range.lowest_hz * (1 + 1e-9), rate).ok());
      EXPECT_TRUE(ButterworthLowPass(order, range.highest_hz * (1 - 1e-9), rate).ok());
      EXPECT_FALSE(ButterworthLowPass(order, range.lowest_hz * (1 - 1e-6), rate).ok());
      EXPECT_FALSE(ButterworthLowPass(order, range.highest_hz * (1 + 1e-6), rate).ok());
    }
  }
}

TEST(ButterworthTest, CutoffOutsideTheAcceptedRangeIsRefusedWithTheRange) {
  const absl::StatusOr<TransferFunction> tf = ButterworthLowPass(4, 1.0, 120.0);
  ASSERT_FALSE(tf.ok());
  EXPECT_EQ(tf.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(tf.status().message(),
            "butterworth.cutoff_hz = 1: order 4 at 120 frames per second needs 1.207 Hz <= "
            "cutoff_hz <= 58.79 Hz (beyond, its transfer function (b, a) loses more than 6 of "
            "double's 16 digits); use a lower order");
  // The filter reports it too; the parameter check alone does not know the range.
  const FrameMatrix clip = FrameMatrix::Constant(20, 1, 1.0);
  EXPECT_EQ(FilterButterworth(ClipView::Of(clip, 120.0), {4, 1.0}).status(), tf.status());
  EXPECT_TRUE(ValidateButterworthParams({4, 1.0}, 120.0).ok());
  EXPECT_FALSE(ButterworthLowPass(4, 59.0, 120.0).ok());
}

TEST(ButterworthTest, ParametersAreCheckedBeforeTheFrameRateIsKnown) {
  // The server checks a request against the highest frame rate, then the clip's.
  EXPECT_TRUE(ValidateButterworthParams(ButterworthParams(), kMaxFrameRate).ok());
  EXPECT_TRUE(ValidateButterworthParams({4, 0.01}, kMaxFrameRate).ok());
}

TEST(ButterworthTest, InvalidParametersNameTheFieldAndTheReason) {
  auto message = [](ButterworthParams params, double rate) {
    return std::string(ValidateButterworthParams(params, rate).message());
  };
  EXPECT_EQ(message({0, 6.0}, 120.0), "butterworth.order = 0: must be between 1 and 4");
  EXPECT_EQ(message({5, 6.0}, 120.0), "butterworth.order = 5: must be between 1 and 4");
  EXPECT_EQ(message({2, 0.0}, 120.0), "butterworth.cutoff_hz = 0: must be a finite number > 0");
  EXPECT_EQ(message({2, -3.0}, 120.0), "butterworth.cutoff_hz = -3: must be a finite number > 0");
  EXPECT_EQ(message({2, NAN}, 120.0), "butterworth.cutoff_hz = nan: must be a finite number > 0");
  EXPECT_EQ(message({2, INFINITY}, 120.0),
            "butterworth.cutoff_hz = inf: must be a finite number > 0");
  EXPECT_EQ(message({2, 70.0}, 120.0),
            "butterworth.cutoff_hz = 70: must be below the Nyquist frequency, 60 Hz at 120 "
            "frames per second");
  EXPECT_EQ(message({2, 60.0}, 120.0),
            "butterworth.cutoff_hz = 60: must be below the Nyquist frequency, 60 Hz at 120 "
            "frames per second");
  EXPECT_EQ(message({2, 6.0}, 0.0),
            "clip.frame_rate = 0: must be between 0.001 and 1e+07 frames per second");
  EXPECT_EQ(ButterworthLowPass(9, 6.0, 120.0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ButterworthTest, InvalidClipIsRefused) {
  FrameMatrix clip = FrameMatrix::Constant(10, 2, 1.0);
  clip(3, 1) = INFINITY;
  const absl::StatusOr<FrameMatrix> y = FilterButterworth(ClipView::Of(clip, 120.0), {});
  ASSERT_FALSE(y.ok());
  EXPECT_EQ(y.status().message(),
            "clip sample at frame 3, channel 1 is +Inf: samples must be finite (NaN marks a "
            "missing sample)");
  const FrameMatrix nyquist = FrameMatrix::Constant(10, 1, 1.0);
  EXPECT_EQ(FilterButterworth(ClipView::Of(nyquist, 10.0), {2, 6.0}).status().message(),
            "butterworth.cutoff_hz = 6: must be below the Nyquist frequency, 5 Hz at 10 frames "
            "per second");
}

}  // namespace
}  // namespace smoothd
