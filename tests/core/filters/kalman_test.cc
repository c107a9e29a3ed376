#include "core/filters/kalman.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"

namespace smoothd {
namespace {

ScalarKalman Make(const KalmanParams& params) {
  absl::StatusOr<ScalarKalman> k = ScalarKalman::Create(params);
  EXPECT_TRUE(k.ok()) << k.status();
  return *k;
}

TEST(KalmanTest, FirstEstimateIsTheFirstMeasurement) {
  ScalarKalman k = Make({});
  EXPECT_EQ(k.Filter(42.5), 42.5);
}

TEST(KalmanTest, ConstantInputIsUnchangedInBothConventions) {
  // Identity: EST + KG (c - EST) = c when EST = c.
  for (auto convention : {KalmanConvention::kTextbook, KalmanConvention::kPaper}) {
    KalmanParams params;
    params.convention = convention;
    ScalarKalman k = Make(params);
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(k.Filter(-7.25), -7.25);
  }
}

TEST(KalmanTest, PureEquationsSixToEightFreezeTheGain) {
  // With q = 0, Eq. 8 gives 1/Eest_t = 1/Eest_{t-1} + 1/Emea, so after t updates
  // Eest = 1 / (1/E0 + t/Emea) and the gain tends to zero: the output freezes.
  KalmanParams params;
  params.measurement_error = 0.01;
  params.initial_estimate_error = 0.02;
  params.process_noise = 0.0;
  ScalarKalman k = Make(params);
  for (int t = 1; t <= 1000; ++t) {
    k.Filter(std::sin(0.1 * t));
    ASSERT_NEAR(k.estimate_error(), 1.0 / (1.0 / 0.02 + t / 0.01), 1e-15) << t;
  }
  EXPECT_LT(k.gain(), 1e-3);
}

TEST(KalmanTest, ProcessNoiseSettlesTheGainAtTheRiccatiRoot) {
  // Steady state of Eest = (1 - K) Eest + q: Eest^2 - q Eest - q Emea = 0, so
  // Eest = (q + sqrt(q^2 + 4 q Emea)) / 2 and K = Eest / (Eest + Emea). With the defaults
  // (Emea = 0.01, q = 1e-4): Eest = 1.05125e-3, K = 0.09512, close to the paper's constant E.
  KalmanParams params;
  ScalarKalman k = Make(params);
  for (int t = 0; t < 2000; ++t) k.Filter(std::cos(0.05 * t));
  const double q = 1e-4, r = 0.01;
  const double p = (q + std::sqrt(q * q + 4 * q * r)) / 2;
  EXPECT_NEAR(k.estimate_error(), p, 1e-12);
  EXPECT_NEAR(k.gain(), p / (p + r), 1e-10);
  EXPECT_NEAR(k.gain(), 0.09512, 1e-5);
}

TEST(KalmanTest, PaperConventionIsAConstantGainFilter) {
  // Eest held at E = 0.00105: KG = E / (E + Emea) at every step, so each output is
  // EST + KG (m - EST), computed here by hand.
  KalmanParams params;
  params.measurement_error = 0.005;
  params.convention = KalmanConvention::kPaper;
  ScalarKalman k = Make(params);
  const double gain = 0.00105 / (0.00105 + 0.005);
  double est = 1.0;
  EXPECT_EQ(k.Filter(1.0), 1.0);
  for (double m : {2.0, -3.0, 5.0, 0.5}) {
    est = est + gain * (m - est);
    EXPECT_DOUBLE_EQ(k.Filter(m), est);
    EXPECT_DOUBLE_EQ(k.gain(), gain);
    EXPECT_EQ(k.estimate_error(), 0.00105);
  }
}

TEST(KalmanTest, AdaptiveProcessNoiseAddsTheEstimateStep) {
  // One step by hand: E0 = 0.01, Emea = 0.01 -> KG = 0.5; EST goes 0 -> 1 (measurement 2);
  // Eest = (1 - 0.5) 0.01 + 0 + 0.3 |1 - 0| = 0.305.
  KalmanParams params;
  params.initial_estimate = 0.0;
  params.process_noise = 0.0;
  params.adaptive_process_noise = 0.3;
  ScalarKalman k = Make(params);
  EXPECT_DOUBLE_EQ(k.Filter(2.0), 1.0);
  EXPECT_DOUBLE_EQ(k.estimate_error(), 0.305);
}

TEST(KalmanTest, MissingMeasurementHoldsTheEstimate) {
  ScalarKalman k = Make({});
  EXPECT_TRUE(std::isnan(k.Filter(NAN)));  // Nothing known yet.
  k.Filter(1.0);
  const double est = k.Filter(3.0);
  const double error = k.estimate_error();
  EXPECT_EQ(k.Filter(NAN), est);
  EXPECT_DOUBLE_EQ(k.estimate_error(), error + 1e-4);  // Only q is added.
}

TEST(KalmanTest, ResetRestartsFromTheInitialState) {
  ScalarKalman k = Make({});
  k.Filter(10);
  k.Filter(20);
  k.Reset();
  EXPECT_EQ(k.Filter(5), 5);
  EXPECT_EQ(k.estimate_error(), 0.5 * 0.01 + 1e-4);  // E0 = Emea, KG = 0.5.
}

TEST(KalmanTest, ClipFilterRunsEachChannelIndependently) {
  FrameMatrix clip(3, 2);
  clip << 1, 10, 2, 10, 3, 10;
  absl::StatusOr<FrameMatrix> out = FilterKalman(ClipView::Of(clip, 120.0), {});
  ASSERT_TRUE(out.ok());
  ScalarKalman k = Make({});
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ((*out)(f, 0), k.Filter(clip(f, 0)));
    EXPECT_EQ((*out)(f, 1), 10);
  }
}

TEST(KalmanTest, ClipFilterEqualsScalarFiltersBitForBitWithGaps) {
  // FilterKalman runs all channels of a frame at once; with missing samples scattered
  // (leading NaNs too, so channels start at different frames) it must still give exactly what
  // one ScalarKalman per channel gives.
  const int64_t frames = 300, channels = 9;
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) = std::sin(0.05 * f + c) * (10 + c) + ((f * 7 + c * 3) % 11) * 0.01;
      if ((f + 3 * c) % 37 == 0 || f < c) clip(f, c) = NAN;
    }
  }
  for (auto convention : {KalmanConvention::kTextbook, KalmanConvention::kPaper}) {
    KalmanParams params;
    params.convention = convention;
    params.adaptive_process_noise = 0.01;
    absl::StatusOr<FrameMatrix> out = FilterKalman(ClipView::Of(clip, 120.0), params);
    ASSERT_TRUE(out.ok());
    for (int64_t c = 0; c < channels; ++c) {
      ScalarKalman k = Make(params);
      for (int64_t f = 0; f < frames; ++f) {
        const double expected = k.Filter(clip(f, c));
        const double got = (*out)(f, c);
        ASSERT_TRUE(got == expected || (std::isnan(got) && std::isnan(expected)))
            << "channel " << c << " frame " << f << ": " << got << " vs " << expected;
      }
    }
  }
}

TEST(KalmanTest, InvalidParametersNameTheField) {
  KalmanParams p;
  p.measurement_error = 0;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.measurement_error = 0: must be > 0 and <= 1e100");
  p = {};
  p.measurement_error = NAN;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.measurement_error = nan: must be > 0 and <= 1e100");
  p = {};
  p.initial_estimate_error = -1;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.initial_estimate_error = -1: must be > 0 and <= 1e100");
  p = {};
  p.process_noise = -1e-3;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.process_noise = -0.001: must be >= 0 and <= 1e100");
  p = {};
  p.adaptive_process_noise = INFINITY;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.adaptive_process_noise = inf: must be >= 0 and <= 1e100");
  p = {};
  p.initial_estimate = NAN;
  EXPECT_EQ(ScalarKalman::Create(p).status().message(),
            "kalman.initial_estimate = nan: must be finite");
}

}  // namespace
}  // namespace smoothd
