// The constant-velocity Kalman filter and its RTS smoother against three independent answers:
// scipy's cubic smoothing spline (the smoother's identity with a diffuse prior), a dense batch
// MAP solve of the same model, and scipy's discrete algebraic Riccati equation (the filter's
// steady state). scipy's numbers are in tests/reference/kalman_cv_reference.txt, written by
// tests/reference/gen_kalman_cv_reference.py (its docstring gives the format and conventions).
#include "core/filters/kalman_cv.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "core/signal/metrics.h"
#include "gtest/gtest.h"
#include "tests/support/reference_file.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

// ---------------------------------------------------------------------------------------------
// The reference file.

struct ReferenceCase {
  std::string name;
  double frame_rate = 0.0;
  ConstantVelocityParams params;
  double lam = 0.0;
  int64_t frames = 0;
  std::vector<double> input;  // Empty for a shared clip.
  testing::SharedInput shared;
  std::vector<double> position, velocity;
  double pct_sm1 = NAN;
  std::vector<double> predicted_covariance, gain, filtered_covariance;
};

std::map<std::string, ReferenceCase> ParseReference(const std::filesystem::path& path) {
  std::map<std::string, ReferenceCase> cases;
  ReferenceCase current;
  testing::ForEachReferenceLine(path, [&](const std::string& key, std::istringstream& words) {
    if (current.shared.Parse(key, words)) return;  // input_source, input_sum.
    if (key == "case") {
      current = ReferenceCase();
      words >> current.name;
    } else if (key == "frame_rate") {
      words >> current.frame_rate;
    } else if (key == "measurement_noise") {
      words >> current.params.measurement_noise;
    } else if (key == "process_noise") {
      words >> current.params.process_noise;
    } else if (key == "lam") {
      words >> current.lam;
    } else if (key == "frames") {
      words >> current.frames;
    } else if (key == "input") {
      current.input = testing::ParseDoubles(words);
    } else if (key == "position") {
      current.position = testing::ParseDoubles(words);
    } else if (key == "velocity") {
      current.velocity = testing::ParseDoubles(words);
    } else if (key == "pct_sm1") {
      words >> current.pct_sm1;
    } else if (key == "predicted_covariance") {
      current.predicted_covariance = testing::ParseDoubles(words);
    } else if (key == "gain") {
      current.gain = testing::ParseDoubles(words);
    } else if (key == "filtered_covariance") {
      current.filtered_covariance = testing::ParseDoubles(words);
    } else if (key == "end") {
      cases[current.name] = current;
    } else {
      throw std::runtime_error("unknown key " + key + " in " + path.string());
    }
  });
  return cases;
}

const ReferenceCase& Case(const std::string& name) {
  static const auto* cases = new std::map<std::string, ReferenceCase>(
      ParseReference(::smoothd::testing::SourceDir() / "tests/reference/kalman_cv_reference.txt"));
  auto it = cases->find(name);
  if (it == cases->end()) throw std::runtime_error("no reference case " + name);
  return it->second;
}

// ---------------------------------------------------------------------------------------------
// Helpers.

ConstantVelocityKalman Make(const ConstantVelocityParams& params, double frame_rate = 120.0) {
  absl::StatusOr<ConstantVelocityKalman> k = ConstantVelocityKalman::Create(params, frame_rate);
  EXPECT_TRUE(k.ok()) << k.status();
  return *k;
}

ConstantVelocityFit Smooth(const FrameMatrix& clip, const ConstantVelocityParams& params,
                           double frame_rate = 120.0) {
  absl::StatusOr<ConstantVelocityFit> out =
      FitConstantVelocity(ClipView::Of(clip, frame_rate), params);
  EXPECT_TRUE(out.ok()) << out.status();
  return out.ok() ? *out : ConstantVelocityFit{};
}

FrameMatrix Column(const std::vector<double>& v) {
  return FrameMatrix::Map(v.data(), static_cast<Eigen::Index>(v.size()), 1);
}

// max |actual - expected| / max |expected| over a column; NaN in actual counts as Inf.
double RelativeError(const FrameMatrix& actual, int64_t channel,
                     const std::vector<double>& expected) {
  double worst = 0.0;
  for (size_t f = 0; f < expected.size(); ++f) {
    const double e = std::abs(actual(static_cast<Eigen::Index>(f), channel) - expected[f]);
    worst = std::isnan(e) ? INFINITY : std::max(worst, e);
  }
  return worst / testing::MaxAbs(expected);
}

bool SameBits(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// ---------------------------------------------------------------------------------------------
// (a) The RTS smoother is the cubic smoothing spline.

// Measured (scipy 1.10.1, this file's cases): positions agree to 1.4e-12 of max|y| and velocities
// to 2.5e-12 of max|g'| in the stiff case (lam = 1e-3, where scipy itself is 5.5e-12 from the
// dense Reinsch solve), to 3.4e-15 and 3.4e-14 in all the others. The diffuse prior is exact
// (core/filters/kalman_cv.h), so only rounding separates the two.
constexpr double kSplinePositionTolerance = 1e-11;
constexpr double kSplineVelocityTolerance = 1e-10;

void ExpectSplineCase(const ReferenceCase& ref, const FrameMatrix& clip) {
  SCOPED_TRACE(ref.name);
  ASSERT_EQ(clip.rows(), ref.frames);
  // lam = R / q, the correspondence the file's splines were fitted with.
  const double r = ref.params.measurement_noise * ref.params.measurement_noise;
  ASSERT_NEAR(ref.lam, r / ref.params.process_noise, 1e-15 * ref.lam);
  const ConstantVelocityFit out = Smooth(clip, ref.params, ref.frame_rate);
  EXPECT_LE(RelativeError(out.position, 0, ref.position), kSplinePositionTolerance);
  EXPECT_LE(RelativeError(out.velocity, 0, ref.velocity), kSplineVelocityTolerance);
}

TEST(KalmanCvTest, RtsSmootherIsTheCubicSmoothingSpline) {
  for (const char* name : {"synthetic_n600_default", "synthetic_n300_stiff", "synthetic_n300_loose",
                           "synthetic_n200_30hz"}) {
    const ReferenceCase& ref = Case(name);
    ExpectSplineCase(ref, Column(ref.input));
  }
}

TEST(KalmanCvTest, RtsSmootherIsTheSplineThroughGapsAndLinearBeyondTheEnds) {
  // Leading and trailing runs of missing frames and gaps of 1, 5 and 30 frames: the spline of
  // the valid samples, continued as its end tangents.
  const ReferenceCase& ref = Case("gaps_n400_default");
  ExpectSplineCase(ref, Column(ref.input));
}

TEST(KalmanCvTest, DefaultsPutThePaperChannelInTheAcceptableBand) {
  // CMU 11_01 root RZ (the paper's channel 3) with the default parameters: scipy's spline, and
  // %SM1 (Eq. 10) of 13.2456, inside the paper's acceptable 10-15 % (Section 2.4); this is the
  // defaults' justification (core/filters/kalman_cv.h).
  const ReferenceCase& ref = Case("cmu_11_01_rz_default");
  SMOOTHD_REQUIRE_SHARED(amc, ref.shared.path);
  std::vector<double> raw;  // The clip scipy saw.
  ASSERT_NO_FATAL_FAILURE(testing::ReadSharedInput(amc, ref.shared, ref.frames, &raw));
  ConstantVelocityParams defaults;
  ASSERT_EQ(ref.params.measurement_noise, defaults.measurement_noise);
  ASSERT_EQ(ref.params.process_noise, defaults.process_noise);
  ExpectSplineCase(ref, Column(raw));
  const ConstantVelocityFit out = Smooth(Column(raw), defaults);
  const double pct =
      PercentChange(Sm1(raw), Sm1(absl::MakeConstSpan(out.position.data(), out.position.size())));
  EXPECT_NEAR(pct, ref.pct_sm1, 1e-6);
  EXPECT_GE(pct, 10.0);
  EXPECT_LE(pct, 15.0);
}

// ---------------------------------------------------------------------------------------------
// (b) The RTS smoother is the batch MAP solution of the same model.

// Minimizes sum_{k valid} (z_k - p_k)^2 / R + sum_k |x_{k+1} - F x_k|^2_{Q^-1} over all 2n
// states (no prior term: diffuse), by the dense normal equations. Returns [p_0, v_0, p_1, ...].
Eigen::VectorXd DenseMap(const std::vector<double>& z, const ConstantVelocityParams& params,
                         double frame_rate) {
  const int n = static_cast<int>(z.size());
  const double dt = 1.0 / frame_rate, r = params.measurement_noise * params.measurement_noise,
               q = params.process_noise;
  Eigen::Matrix2d f, qm;
  f << 1, dt, 0, 1;
  qm << q * dt * dt * dt / 3, q * dt * dt / 2, q * dt * dt / 2, q * dt;
  const Eigen::Matrix2d qi = qm.inverse();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(2 * n);
  for (int k = 0; k + 1 < n; ++k) {
    // Residual x_{k+1} - F x_k = J [x_k; x_{k+1}], J = [-F, I].
    Eigen::Matrix<double, 2, 4> j;
    j << -f, Eigen::Matrix2d::Identity();
    a.block<4, 4>(2 * k, 2 * k) += j.transpose() * qi * j;
  }
  for (int k = 0; k < n; ++k) {
    if (std::isnan(z[static_cast<size_t>(k)])) continue;
    a(2 * k, 2 * k) += 1 / r;
    b(2 * k) += z[static_cast<size_t>(k)] / r;
  }
  return a.ldlt().solve(b);
}

TEST(KalmanCvTest, RtsSmootherIsTheDenseBatchMapSolution) {
  // n = 50, with missing frames at the start, inside and at the end, for three parameter sets.
  std::vector<double> z(50);
  for (int k = 0; k < 50; ++k)
    z[k] = 20 * std::sin(0.13 * k) + 3 * std::cos(0.71 * k) + (k % 3) * 0.4;
  for (int k : {0, 1, 2, 17, 18, 19, 20, 33, 48, 49}) z[static_cast<size_t>(k)] = NAN;
  for (ConstantVelocityParams params : {ConstantVelocityParams{}, ConstantVelocityParams{1.0, 1e3},
                                        ConstantVelocityParams{0.05, 1e7}}) {
    SCOPED_TRACE(params.process_noise);
    const Eigen::VectorXd map = DenseMap(z, params, 120.0);
    const ConstantVelocityFit out = Smooth(Column(z), params);
    double p_scale = 0, v_scale = 0, p_err = 0, v_err = 0;
    for (int k = 0; k < 50; ++k) {
      p_scale = std::max(p_scale, std::abs(map(2 * k)));
      v_scale = std::max(v_scale, std::abs(map(2 * k + 1)));
      p_err = std::max(p_err, std::abs(out.position(k, 0) - map(2 * k)));
      v_err = std::max(v_err, std::abs(out.velocity(k, 0) - map(2 * k + 1)));
    }
    // Measured: <= 6.5e-15 relative, 3.2e-12 for the stiff {1, 1e3}, whose dense normal
    // equations (condition ~ (Q^-1 / R^-1)^2) are the less accurate side.
    EXPECT_LE(p_err / p_scale, 1e-10);
    EXPECT_LE(v_err / v_scale, 1e-10);
  }
}

// ---------------------------------------------------------------------------------------------
// (c) The filter's steady state solves the discrete algebraic Riccati equation.

TEST(KalmanCvTest, SteadyStateGainSolvesTheDiscreteRiccatiEquation) {
  for (const char* name : {"riccati_default", "riccati_stiff", "riccati_30hz"}) {
    const ReferenceCase& ref = Case(name);
    SCOPED_TRACE(name);
    ConstantVelocityKalman k = Make(ref.params, ref.frame_rate);
    for (int i = 0; i < 5000; ++i) k.Filter(10 * std::sin(0.01 * i) + (i % 5) * 0.1);
    // Measured: within 6e-15 of scipy. The covariance does not depend on the samples; the gain
    // of the next step is
    // K = P' H' / (H P' H' + R) with P' = F P F' + Q the prediction from the filtered P.
    const ConstantVelocityKalman::State s = k.state();
    const double dt = 1.0 / ref.frame_rate, q = ref.params.process_noise;
    const double r = ref.params.measurement_noise * ref.params.measurement_noise;
    const double b00 = s.position_variance + dt * (2 * s.covariance + dt * s.velocity_variance) +
                       q * dt * dt * dt / 3;
    const double b01 = s.covariance + dt * s.velocity_variance + q * dt * dt / 2;
    const double b11 = s.velocity_variance + q * dt;
    const std::vector<double>& p = ref.predicted_covariance;
    EXPECT_NEAR(b00, p[0], 1e-12 * p[0]);
    EXPECT_NEAR(b01, p[1], 1e-12 * p[1]);
    EXPECT_NEAR(b11, p[2], 1e-12 * p[2]);
    EXPECT_NEAR(b00 / (b00 + r), ref.gain[0], 1e-12 * ref.gain[0]);
    EXPECT_NEAR(b01 / (b00 + r), ref.gain[1], 1e-12 * ref.gain[1]);
    const std::vector<double>& pf = ref.filtered_covariance;
    EXPECT_NEAR(s.position_variance, pf[0], 1e-12 * pf[0]);
    EXPECT_NEAR(s.covariance, pf[1], 1e-12 * pf[1]);
    EXPECT_NEAR(s.velocity_variance, pf[2], 1e-12 * pf[2]);
  }
}

// ---------------------------------------------------------------------------------------------
// (d), (e) Straight lines and gaps.

TEST(KalmanCvTest, StraightLineIsTrackedExactlyWithItsVelocity) {
  // z = 3 - 40 t: the second sample gives the line exactly (position z2, velocity
  // (z2 - z1) / h), and a prediction on the line has no innovation, so it stays on it.
  ConstantVelocityKalman k = Make({});
  EXPECT_EQ(k.Filter(3.0), 3.0);
  EXPECT_EQ(k.velocity(), 0.0);  // The diffuse prior's mean until a second sample.
  for (int f = 1; f < 600; ++f) {
    const double t = f / 120.0;
    ASSERT_NEAR(k.Filter(3.0 - 40.0 * t), 3.0 - 40.0 * t, 1e-11) << f;
    ASSERT_NEAR(k.velocity(), -40.0, 1e-9) << f;
  }
}

TEST(KalmanCvTest, GapInAStraightLineIsFilledWithTheLine) {
  // Missing frames at the start, inside (1 and 25 frames) and at the end, two channels.
  const int64_t frames = 240;
  FrameMatrix clip(frames, 2);
  for (int64_t f = 0; f < frames; ++f) {
    const double t = f / 120.0;
    clip(f, 0) = -5.0 + 12.5 * t;
    clip(f, 1) = 100.0 - 0.75 * t;
    if (f < 6 || f == 40 || (f >= 100 && f < 125) || f >= 230) clip(f, 0) = NAN;
    if (f < 1 || (f >= 60 && f < 90)) clip(f, 1) = NAN;
  }
  const ConstantVelocityFit out = Smooth(clip, {});
  const absl::StatusOr<FrameMatrix> forward = FilterConstantVelocity(ClipView::Of(clip, 120.0), {});
  ASSERT_TRUE(forward.ok()) << forward.status();
  for (int64_t f = 0; f < frames; ++f) {
    const double t = f / 120.0;
    ASSERT_NEAR(out.position(f, 0), -5.0 + 12.5 * t, 1e-10) << f;
    ASSERT_NEAR(out.velocity(f, 0), 12.5, 1e-8) << f;
    ASSERT_NEAR(out.position(f, 1), 100.0 - 0.75 * t, 1e-10) << f;
    ASSERT_NEAR(out.velocity(f, 1), -0.75, 1e-8) << f;
    if (f > 6) {
      ASSERT_NEAR((*forward)(f, 0), -5.0 + 12.5 * t, 1e-10) << f;  // Filtered or predicted.
    }
  }
  EXPECT_TRUE(std::isnan((*forward)(0, 0)));  // Causal: nothing to say before the first sample.
}

TEST(KalmanCvTest, SmootherNeverReturnsNan) {
  // Scattered gaps, a channel with one valid sample (constant), one with two (the line through
  // them: a natural spline through two points has no curvature to pay for).
  const int64_t frames = 300, channels = 6;
  FrameMatrix clip = FrameMatrix::Constant(frames, channels, NAN);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < 4; ++c) {
      if ((f * 13 + c * 7) % 5 != 0 && f > 10 * c) clip(f, c) = std::cos(0.02 * f + c) * 30;
    }
  }
  clip(150, 4) = 7.5;
  clip(100, 5) = 1.0;
  clip(160, 5) = 4.0;  // Half a second later: slope 6 / s.
  const ConstantVelocityFit out = Smooth(clip, {});
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      ASSERT_TRUE(std::isfinite(out.position(f, c)) && std::isfinite(out.velocity(f, c)))
          << "frame " << f << " channel " << c;
    }
    EXPECT_NEAR(out.position(f, 4), 7.5, 1e-12);
    EXPECT_NEAR(out.velocity(f, 4), 0.0, 1e-12);
    EXPECT_NEAR(out.position(f, 5), 1.0 + 6.0 * (f - 100) / 120.0, 1e-9);
    EXPECT_NEAR(out.velocity(f, 5), 6.0, 1e-9);
  }
}

TEST(KalmanCvTest, SecondSampleGivesTheDiffuseLimitOfTheUpdate) {
  // A textbook Kalman filter from P0 = kappa I, kappa = 1e10 (in Eigen, Joseph form), reaches
  // the exact diffuse state after two samples 4 frames apart, within its prior's pull
  // (~ P11 / kappa = 7e-8) and its own cancellation (~ kappa h^2 / R * 1e-16 = 1e-8): measured
  // 3.4e-8 relative at worst.
  const ConstantVelocityParams params{0.5, 2e4};
  ConstantVelocityKalman k = Make(params);
  const std::vector<double> z = {2.0, NAN, NAN, NAN, 3.0};
  for (double v : z) k.Filter(v);
  const double dt = 1.0 / 120, r = 0.25, q = 2e4, h = 4 * dt;
  const ConstantVelocityKalman::State s = k.state();
  EXPECT_TRUE(s.velocity_known);
  EXPECT_EQ(s.position, 3.0);
  EXPECT_DOUBLE_EQ(s.velocity, 1.0 / h);
  EXPECT_DOUBLE_EQ(s.position_variance, r);
  EXPECT_DOUBLE_EQ(s.covariance, r / h);
  EXPECT_DOUBLE_EQ(s.velocity_variance, (2 * r + q * h * h * h / 3) / (h * h));

  Eigen::Matrix2d f, qm, p = 1e10 * Eigen::Matrix2d::Identity();
  f << 1, dt, 0, 1;
  qm << q * dt * dt * dt / 3, q * dt * dt / 2, q * dt * dt / 2, q * dt;
  Eigen::Vector2d x(0, 0), hv(1, 0);
  for (size_t i = 0; i < z.size(); ++i) {
    if (i > 0) {
      x = f * x;
      p = f * p * f.transpose() + qm;
    }
    if (std::isnan(z[i])) continue;
    const Eigen::Vector2d gain = p * hv / (p(0, 0) + r);
    x += gain * (z[i] - x(0));
    const Eigen::Matrix2d a = Eigen::Matrix2d::Identity() - gain * hv.transpose();
    p = a * p * a.transpose() + r * gain * gain.transpose();
  }
  EXPECT_NEAR(x(0), s.position, 1e-6 * s.position);
  EXPECT_NEAR(x(1), s.velocity, 1e-6 * s.velocity);
  EXPECT_NEAR(p(0, 0), s.position_variance, 1e-6 * s.position_variance);
  EXPECT_NEAR(p(0, 1), s.covariance, 1e-6 * s.covariance);
  EXPECT_NEAR(p(1, 1), s.velocity_variance, 1e-6 * s.velocity_variance);
}

TEST(KalmanCvTest, MissingSamplePredictsOnly) {
  ConstantVelocityKalman k = Make({});
  EXPECT_TRUE(std::isnan(k.Filter(NAN)));  // Nothing known yet.
  EXPECT_TRUE(std::isnan(k.velocity()));
  k.Filter(1.0);
  EXPECT_EQ(k.Filter(NAN), 1.0);  // The first sample held until a velocity is known.
  k.Filter(2.0);
  k.Filter(2.5);
  const ConstantVelocityKalman::State s = k.state();
  const double dt = 1.0 / 120;
  EXPECT_EQ(k.Filter(NAN), s.position + dt * s.velocity);
  EXPECT_EQ(k.velocity(), s.velocity);
  EXPECT_GT(k.state().position_variance, s.position_variance);  // The prediction's uncertainty.
}

// ---------------------------------------------------------------------------------------------
// (f) State, the clip filter, validation.

TEST(KalmanCvTest, StateRestoreContinuesBitForBitInEveryPhase) {
  // Cut before any sample, after one, and in the proper phase.
  std::vector<double> z(400);
  for (size_t i = 0; i < z.size(); ++i) z[i] = 15 * std::sin(0.04 * i) + (i % 9) * 0.05;
  z[0] = z[1] = NAN;
  z[3] = z[4] = z[5] = NAN;
  for (size_t i = 120; i < 140; ++i) z[i] = NAN;
  for (size_t cut : {1, 4, 200}) {
    SCOPED_TRACE(cut);
    ConstantVelocityKalman a = Make({});
    for (size_t i = 0; i < cut; ++i) a.Filter(z[i]);
    ConstantVelocityKalman b = Make({});
    b.Filter(99.0);  // Something to overwrite.
    ASSERT_TRUE(b.Restore(a.state()).ok());
    for (size_t i = cut; i < z.size(); ++i) {
      ASSERT_TRUE(SameBits(a.Filter(z[i]), b.Filter(z[i]))) << i;
      ASSERT_TRUE(SameBits(a.velocity(), b.velocity())) << i;
    }
  }
}

TEST(KalmanCvTest, ClipFilterEqualsOneFilterPerChannelBitForBit) {
  const int64_t frames = 300, channels = 7;
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) = std::sin(0.05 * f + c) * (10 + c) + ((f * 7 + c * 3) % 11) * 0.01;
      if ((f + 3 * c) % 37 == 0 || f < 3 * c) clip(f, c) = NAN;
    }
  }
  absl::StatusOr<FrameMatrix> out = FilterConstantVelocity(ClipView::Of(clip, 120.0), {});
  ASSERT_TRUE(out.ok()) << out.status();
  for (int64_t c = 0; c < channels; ++c) {
    ConstantVelocityKalman k = Make({});
    for (int64_t f = 0; f < frames; ++f) {
      ASSERT_TRUE(SameBits((*out)(f, c), k.Filter(clip(f, c))))
          << "channel " << c << " frame " << f;
    }
  }
}

TEST(KalmanCvTest, InvalidParametersNameTheField) {
  ConstantVelocityParams p;
  p.measurement_noise = 0;
  EXPECT_EQ(ConstantVelocityKalman::Create(p, 120).status().message(),
            "constant_velocity.measurement_noise = 0: must be >= 1e-50 and <= 1e50");
  p = {};
  p.measurement_noise = NAN;
  EXPECT_EQ(ValidateConstantVelocityParams(p).message(),
            "constant_velocity.measurement_noise = nan: must be >= 1e-50 and <= 1e50");
  p = {};
  p.process_noise = -1;
  EXPECT_EQ(ConstantVelocityKalman::Create(p, 120).status().message(),
            "constant_velocity.process_noise = -1: must be >= 1e-100 and <= 1e100");
  p = {};
  p.process_noise = INFINITY;
  EXPECT_EQ(ValidateConstantVelocityParams(p).message(),
            "constant_velocity.process_noise = inf: must be >= 1e-100 and <= 1e100");
  EXPECT_EQ(ConstantVelocityKalman::Create({}, 0).status().message(),
            "constant_velocity.frame_rate = 0: must be a finite number in [0.001, 1e+07]");
  FrameMatrix clip(2, 1);
  clip << NAN, NAN;
  EXPECT_FALSE(FitConstantVelocity(ClipView::Of(clip, 120.0), {}).ok());  // No valid sample.
  clip << 1.0, 2.0;
  EXPECT_EQ(FitConstantVelocity(ClipView::Of(clip, 120.0), p).status().message(),
            "constant_velocity.process_noise = inf: must be >= 1e-100 and <= 1e100");
  EXPECT_EQ(FitConstantVelocity(ClipView::Of(clip, 0.0), {}).status().message(),
            "constant_velocity.frame_rate = 0: must be a finite number in [0.001, 1e+07]");
}

TEST(KalmanCvTest, RestoreRejectsWhatIsNotAState) {
  ConstantVelocityKalman k = Make({});
  k.Filter(1.0);
  k.Filter(2.0);
  const ConstantVelocityKalman::State good = k.state();
  ConstantVelocityKalman::State s = good;
  s.velocity = NAN;
  EXPECT_EQ(k.Restore(s).message(), "constant_velocity state: every value must be finite");
  s = good;
  s.covariance = 1e9;
  EXPECT_EQ(
      k.Restore(s).message(),
      "constant_velocity state: covariance [[0.04, 1e+09], [1e+09, 2540.89]] must be positive "
      "definite");
  s = good;
  s.started = false;
  EXPECT_EQ(
      k.Restore(s).message(),
      "constant_velocity state: velocity_known without started is not a state of this filter");
  s = {};
  s.started = true;
  s.frames_since_first = 2.5;
  EXPECT_EQ(k.Restore(s).message(),
            "constant_velocity state: frames_since_first = 2.5: must be a whole number >= 0");
  const ConstantVelocityKalman::State after = k.state();  // Nothing changed.
  EXPECT_EQ(after.position, good.position);
  EXPECT_EQ(after.velocity_variance, good.velocity_variance);
}

}  // namespace
}  // namespace smoothd
