// The 1€ filter against its authors' conformance vectors and its analytic special cases.
#include "core/filters/one_euro.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/signal/metrics.h"
#include "gtest/gtest.h"
#include "tests/support/amc.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

constexpr double kPi = 3.14159265358979323846;

OneEuroFilter Make(const OneEuroParams& params, double frequency) {
  absl::StatusOr<OneEuroFilter> f = OneEuroFilter::Create(params, frequency);
  EXPECT_TRUE(f.ok()) << f.status();
  return *f;
}

bool SameBits(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

void ExpectSameState(const OneEuroFilter::State& a, const OneEuroFilter::State& b) {
  EXPECT_TRUE(SameBits(a.value, b.value));
  EXPECT_TRUE(SameBits(a.derivative, b.derivative));
  EXPECT_TRUE(SameBits(a.frequency, b.frequency));
  EXPECT_TRUE(SameBits(a.last_time, b.last_time));
  EXPECT_EQ(a.started, b.started);
  EXPECT_EQ(a.has_time, b.has_time);
}

struct GroundTruthRow {
  double timestamp, signal, noisy, filtered;
};

std::vector<GroundTruthRow> ReadGroundTruth(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<GroundTruthRow> rows;
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "timestamp,signal,noisy,filtered");
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    GroundTruthRow row;
    char comma;
    fields >> row.timestamp >> comma >> row.signal >> comma >> row.noisy >> comma >> row.filtered;
    EXPECT_TRUE(fields) << line;
    rows.push_back(row);
  }
  return rows;
}

TEST(OneEuroTest, MatchesTheAuthorsGroundTruth) {
  // casiez/OneEuroFilter's groundTruth.csv, made by the authors' C++ code with frequency 120 Hz,
  // mincutoff 1 Hz, beta 0.1, dcutoff 1 Hz; their checker (test.py) accepts |filtered - ours| <=
  // 0.001 on every row. Measured: max error 2.45e-5 (row 821), which is the file's 6-digit
  // timestamps (the frequency from 1 / dt jitters by ~1e-5) and values; the older raw-sample
  // speed misses by 0.076.
  SMOOTHD_REQUIRE_SHARED(csv, "reference/one_euro/groundTruth.csv");
  const std::vector<GroundTruthRow> rows = ReadGroundTruth(csv);
  ASSERT_EQ(rows.size(), 1200u);
  OneEuroFilter filter = Make({.min_cutoff = 1.0, .beta = 0.1, .d_cutoff = 1.0}, 120.0);
  double worst = 0.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const double got = filter.Filter(rows[i].noisy, rows[i].timestamp);
    const double error = std::abs(got - rows[i].filtered);
    ASSERT_LE(error, 0.001) << "row " << i << ": ours " << got << ", theirs " << rows[i].filtered;
    worst = std::max(worst, error);
  }
  // Tighter than the authors' criterion, so that a drift inside it is seen.
  EXPECT_LT(worst, 5e-5);
}

TEST(OneEuroTest, ConstantSignalStaysConstant) {
  // Exactly: the step is s + a (x - s) with x - s = 0, and the speed (x - s) f is 0.
  for (double c : {-7.25, 0.1, 1234.5678}) {
    OneEuroFilter filter = Make({}, 120.0);
    for (int i = 0; i < 5000; ++i) ASSERT_EQ(filter.Filter(c, i / 120.0), c) << i;
    EXPECT_EQ(filter.state().derivative, 0.0);
  }
}

TEST(OneEuroTest, ZeroBetaIsTheFirstOrderLowPassOfTheClosedFormAlpha) {
  // beta = 0: the cutoff is min_cutoff at every step, so the filter is the exponential smoother
  // y_k = a x_k + (1 - a) y_{k-1}, a = 1 / (1 + tau / te), tau = 1 / (2 pi fc), te = 1 / rate.
  // On the ramp x_k = k its lag obeys e_k = (1 - a)(e_{k-1} + 1), e_0 = 0, so
  // y_k = k - (1 - a) / a (1 - (1 - a)^k). Times k / 128 are exact, so the rate is 128 exactly.
  const double rate = 128.0, fc = 2.5;
  const double a = 1.0 / (1.0 + (1.0 / (2 * kPi * fc)) / (1.0 / rate));
  OneEuroFilter filter = Make({.min_cutoff = fc, .beta = 0.0, .d_cutoff = 1.0}, rate);
  for (int k = 0; k < 400; ++k) {
    const double expected = k - (1 - a) / a * (1 - std::pow(1 - a, k));
    ASSERT_NEAR(filter.Filter(k, k / rate), expected, 1e-11 * (1 + k)) << k;
  }
  EXPECT_EQ(filter.frequency(), rate);
  // With beta > 0 the ramp's speed (128 units/s) raises the cutoff: far less lag.
  OneEuroFilter adaptive = Make({.min_cutoff = fc, .beta = 0.1, .d_cutoff = 1.0}, rate);
  double y = 0.0;
  for (int k = 0; k < 400; ++k) y = adaptive.Filter(k, k / rate);
  EXPECT_LT(399 - y, 0.2 * (1 - a) / a);
}

TEST(OneEuroTest, StateRestoreContinuesBitForBit) {
  OneEuroFilter a = Make({}, 120.0);
  for (int i = 0; i < 300; ++i) a.Filter(std::sin(0.05 * i) * 20 + (i % 7) * 0.03, i / 120.0);
  // A filter made for another rate: the state carries the frequency.
  OneEuroFilter b = Make({}, 30.0);
  ASSERT_TRUE(b.Restore(a.state()).ok());
  ExpectSameState(a.state(), b.state());
  for (int i = 300; i < 600; ++i) {
    const double x = (i % 50 == 0) ? NAN : std::sin(0.05 * i) * 20 + (i % 7) * 0.03;
    ASSERT_EQ(a.Filter(x, i / 120.0), b.Filter(x, i / 120.0)) << i;
  }
}

TEST(OneEuroTest, RestoreRejectsWhatIsNotAState) {
  OneEuroFilter f = Make({}, 120.0);
  f.Filter(1.0, 0.0);
  const OneEuroFilter::State before = f.state();
  OneEuroFilter::State s = before;
  s.frequency = 0.0;
  EXPECT_EQ(f.Restore(s).message(), "one_euro state: frequency = 0: must be a finite number > 0");
  s = before;
  s.derivative = INFINITY;
  EXPECT_EQ(f.Restore(s).message(),
            "one_euro state: value = 1, derivative = inf: a started filter's must be finite");
  s = before;
  s.last_time = NAN;
  EXPECT_EQ(f.Restore(s).message(), "one_euro state: last_time = nan: must be finite");
  ExpectSameState(f.state(), before);  // Nothing changed.
}

TEST(OneEuroTest, MissingSampleReturnsTheLastOutputAndChangesNothing) {
  OneEuroFilter f = Make({}, 128.0);
  EXPECT_TRUE(std::isnan(f.Filter(NAN, 0.0)));  // Nothing known yet.
  EXPECT_FALSE(f.state().started);
  EXPECT_FALSE(f.state().has_time);
  f.Filter(1.0, 0.0);
  const double last = f.Filter(2.0, 1.0 / 128);
  const OneEuroFilter::State before = f.state();
  EXPECT_EQ(f.Filter(NAN, 2.0 / 128), last);
  EXPECT_EQ(f.Filter(NAN, 3.0 / 128), last);
  ExpectSameState(f.state(), before);
  // The next dt spans the gap: 5/128 - 1/128 = 1/32 s, so 32 Hz; and the step is what a filter
  // that never saw the NaNs takes.
  OneEuroFilter g = Make({}, 128.0);
  g.Filter(1.0, 0.0);
  g.Filter(2.0, 1.0 / 128);
  EXPECT_EQ(f.Filter(3.0, 5.0 / 128), g.Filter(3.0, 5.0 / 128));
  EXPECT_EQ(f.frequency(), 32.0);
}

TEST(OneEuroTest, TimeThatDoesNotIncreaseKeepsTheFrequency) {
  OneEuroFilter f = Make({}, 100.0);
  f.Filter(0.0, 0.5);
  EXPECT_EQ(f.frequency(), 100.0);  // One timestamp: the initial frequency.
  f.Filter(0.1, 0.5 + 1.0 / 128);
  EXPECT_EQ(f.frequency(), 128.0);
  f.Filter(0.2, 0.5 + 1.0 / 128);  // Repeated: kept.
  EXPECT_EQ(f.frequency(), 128.0);
  f.Filter(0.3, 0.25);  // Backwards: kept, and 0.25 becomes the previous time (the reference).
  EXPECT_EQ(f.frequency(), 128.0);
  f.Filter(0.4, 0.25 + 1.0 / 64);
  EXPECT_EQ(f.frequency(), 64.0);
  f.Filter(0.5, NAN);  // No time: frequency and previous time kept.
  EXPECT_EQ(f.frequency(), 64.0);
  EXPECT_EQ(f.state().last_time, 0.25 + 1.0 / 64);
  OneEuroFilter g = Make({}, 100.0);
  g.Filter(0.0, 0.0);
  EXPECT_TRUE(std::isfinite(g.Filter(1.0, 1e-320)));  // 1 / dt overflows: kept.
  EXPECT_EQ(g.frequency(), 100.0);
}

TEST(OneEuroTest, HugeSamplesNeverMakeNan) {
  OneEuroFilter f = Make({.min_cutoff = 1.0, .beta = 5.0, .d_cutoff = 1.0}, 120.0);
  for (int i = 0; i < 100; ++i) {
    const double x = (i % 2 == 0 ? 1 : -1) * 1.7e308;
    ASSERT_TRUE(std::isfinite(f.Filter(x, i / 120.0))) << i;
  }
}

TEST(OneEuroTest, ClipRunsOneFilterPerChannelBitForBit) {
  const int64_t frames = 400, channels = 5;
  const double rate = 120.0;
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) = std::sin(0.03 * f * (c + 1)) * (10 + c) + ((f * 7 + c) % 5) * 0.02;
      if ((f + 3 * c) % 41 == 0 || f < 2 * c) clip(f, c) = NAN;
    }
  }
  absl::StatusOr<FrameMatrix> out = FilterOneEuro(ClipView::Of(clip, rate), {});
  ASSERT_TRUE(out.ok()) << out.status();
  for (int64_t c = 0; c < channels; ++c) {
    OneEuroFilter filter = Make({}, rate);
    for (int64_t f = 0; f < frames; ++f) {
      const double expected = filter.Filter(clip(f, c), FrameTime(f, rate));
      ASSERT_TRUE(SameBits((*out)(f, c), expected)) << "channel " << c << " frame " << f;
    }
  }
}

TEST(OneEuroTest, DefaultsPutThePaperChannelInTheAcceptableBand) {
  // The default beta's justification (core/filters/one_euro.h): on CMU 11_01 root RZ (the paper's
  // channel 3) %SM1 = 13.6676 (Eq. 10), within the paper's 10-15 %; the number is a separate
  // numpy run of the reference algorithm at a constant 120 Hz.
  SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
  std::vector<double> raw = testing::ReadPaperChannel3(amc);
  ASSERT_EQ(raw.size(), 597u);
  const FrameMatrix clip = FrameMatrix::Map(raw.data(), static_cast<Eigen::Index>(raw.size()), 1);
  absl::StatusOr<FrameMatrix> out = FilterOneEuro(ClipView::Of(clip, 120.0), {});
  ASSERT_TRUE(out.ok()) << out.status();
  const double pct = PercentChange(Sm1(raw), Sm1(absl::MakeConstSpan(out->data(), out->size())));
  EXPECT_NEAR(pct, 13.667588696082078, 1e-6);
}

TEST(OneEuroTest, InvalidParametersNameTheField) {
  OneEuroParams p;
  p.min_cutoff = -1;
  EXPECT_EQ(OneEuroFilter::Create(p, 120).status().message(),
            "one_euro.min_cutoff = -1: must be a finite number > 0");
  p = {};
  p.beta = -0.5;
  EXPECT_EQ(OneEuroFilter::Create(p, 120).status().message(),
            "one_euro.beta = -0.5: must be a finite number >= 0");
  p = {};
  p.beta = INFINITY;
  EXPECT_EQ(ValidateOneEuroParams(p).message(),
            "one_euro.beta = inf: must be a finite number >= 0");
  p = {};
  p.d_cutoff = NAN;
  EXPECT_EQ(OneEuroFilter::Create(p, 120).status().message(),
            "one_euro.d_cutoff = nan: must be a finite number > 0");
  EXPECT_EQ(OneEuroFilter::Create({}, 0).status().message(),
            "one_euro.frequency_hz = 0: must be a finite number > 0");
  p = {};
  p.beta = 0.0;  // A fixed-cutoff low-pass is allowed.
  EXPECT_TRUE(ValidateOneEuroParams(p).ok());
  FrameMatrix clip(2, 1);
  clip << 1.0, INFINITY;
  EXPECT_EQ(FilterOneEuro(ClipView::Of(clip, 120.0), {}).status().message(),
            "clip sample at frame 1, channel 0 is +Inf: samples must be finite (NaN marks a "
            "missing sample)");
}

// fuzz_core_filters' finding (seed one_euro_time_step_overflow): a step that overflows to +Inf
// made the frequency 1 / Inf = 0, a state Restore refused.
TEST(OneEuroTest, ATimeStepThatOverflowsKeepsTheFrequency) {
  OneEuroFilter f = *OneEuroFilter::Create(OneEuroParams{}, 120.0);
  f.Filter(1.0, -1e308);
  f.Filter(1.0, 1e308);
  EXPECT_EQ(f.frequency(), 120.0);  // The initial frequency, kept.
  OneEuroFilter g = *OneEuroFilter::Create(OneEuroParams{}, 120.0);
  EXPECT_TRUE(g.Restore(f.state()).ok());
}

}  // namespace
}  // namespace smoothd
