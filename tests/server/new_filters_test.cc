// The filters beyond the paper, through the service: each gives what its core function gives
// on the same samples (the server adapts, it holds no math), and reports per channel what it
// chose and how it filled the gaps. Rotation channels are unwrapped and wrapped back.
#include <cmath>
#include <string>
#include <vector>

#include "core/filters/butterworth.h"
#include "core/filters/kalman.h"
#include "core/filters/kalman_cv.h"
#include "core/filters/moving_average.h"
#include "core/filters/one_euro.h"
#include "core/filters/savitzky_golay.h"
#include "core/penalized/pspline.h"
#include "core/penalized/whittaker.h"
#include "core/signal/angles.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"
#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

constexpr double kRate = 120.0;

// Column c of a frame-major sample array of `channels` channels.
std::vector<double> Column(absl::Span<const double> samples, int64_t channels, int64_t c) {
  std::vector<double> out;
  for (size_t i = static_cast<size_t>(c); i < samples.size(); i += static_cast<size_t>(channels)) {
    out.push_back(samples[i]);
  }
  return out;
}

ClipView View(const FrameMatrix& clip) { return ClipView::Of(clip, kRate); }

class NewFiltersTest : public ::testing::Test {
 protected:
  ClipCall Smooth(const v1::FilterSpec& spec, const FrameMatrix& clip, int64_t frame_count = 0) {
    ClipCall call = RunClip(server_.stub(), SimpleHeader(clip.cols(), spec, frame_count), clip, 97);
    EXPECT_TRUE(call.status.ok()) << StatusText(call.status);
    return call;
  }
  TestServer server_;
};

TEST_F(NewFiltersTest, ButterworthIsCoreButterworthFiltFilt) {
  const FrameMatrix clip = NoisyClip(400, 3);
  v1::FilterSpec spec;
  spec.mutable_butterworth()->set_order(4);
  spec.mutable_butterworth()->set_cutoff_hz(8.0);
  const ClipCall call = Smooth(spec, clip);
  ButterworthParams params;
  params.order = 4;
  params.cutoff_hz = 8.0;
  const FrameMatrix want = *FilterButterworth(View(clip), params);
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(want)));
  EXPECT_EQ(call.summary().results(0).filter(), "butterworth");
}

TEST_F(NewFiltersTest, SavitzkyGolayIsCoreSavitzkyGolay) {
  const FrameMatrix clip = NoisyClip(300, 2);
  v1::FilterSpec spec;
  spec.mutable_savitzky_golay()->set_window(15);
  spec.mutable_savitzky_golay()->set_polyorder(2);
  const ClipCall call = Smooth(spec, clip);
  SavitzkyGolayParams params;
  params.window = 15;
  params.polyorder = 2;
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(*FilterSavitzkyGolay(View(clip), params))));
}

TEST_F(NewFiltersTest, WhittakerReportsTheLambdaGcvChose) {
  const FrameMatrix clip = NoisyClip(300, 2);
  v1::FilterSpec spec;
  spec.mutable_whittaker();  // Defaults: order 2, lambda by GCV.
  const ClipCall call = Smooth(spec, clip);
  const WhittakerFit want = *FitWhittaker(View(clip), WhittakerParams{});
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(want.output)));
  for (int c = 0; c < 2; ++c) {
    const v1::ChannelResult& r = call.summary().results(c);
    EXPECT_EQ(r.lambda(), want.lambda[c]);
    EXPECT_EQ(r.effective_dof(), want.effective_dof[c]);
    EXPECT_EQ(r.auto_choice().criterion(), "gcv");
    EXPECT_EQ(r.auto_choice().score(), want.score[c]);
  }
}

TEST_F(NewFiltersTest, PSplineWithFixedLambdaHasNoAutoChoiceAndGivesDerivatives) {
  const FrameMatrix clip = NoisyClip(300, 2);
  v1::FilterSpec spec;
  spec.mutable_pspline()->set_lambda(10.0);
  spec.mutable_pspline()->set_derivatives(1);
  const ClipCall call = Smooth(spec, clip);
  PSplineParams params;
  params.lambda = 10.0;
  const PSplineFit want = *FitPSpline(View(clip), params);
  EXPECT_TRUE(
      BitwiseEqual(call.samples(), Samples(want.curve.EvaluateFrames(0, clip.rows(), kRate))));
  EXPECT_TRUE(
      BitwiseEqual(call.velocity(), Samples(want.curve.EvaluateFrames(0, clip.rows(), kRate, 1))));
  EXPECT_EQ(call.summary().results(0).lambda(), 10.0);
  EXPECT_EQ(call.summary().results(0).control_points(), want.control_points);
  EXPECT_FALSE(call.summary().results(0).has_auto_choice());
}

TEST_F(NewFiltersTest, OneEuroAndConstantVelocityOfflineAreTheirCoreClipFunctions) {
  const FrameMatrix clip = NoisyClip(200, 2);
  v1::FilterSpec euro;
  euro.mutable_one_euro()->set_beta(0.5);
  OneEuroParams euro_params;
  euro_params.beta = 0.5;
  EXPECT_TRUE(
      BitwiseEqual(Smooth(euro, clip).samples(), Samples(*FilterOneEuro(View(clip), euro_params))));

  v1::FilterSpec rts;
  rts.mutable_constant_velocity();
  const ClipCall smoothed = Smooth(rts, clip);
  EXPECT_TRUE(
      BitwiseEqual(smoothed.samples(),
                   Samples(FitConstantVelocity(View(clip), ConstantVelocityParams{})->position)));
  EXPECT_EQ(smoothed.summary().results(0).gap_fill(), "smoother");

  v1::FilterSpec forward = rts;
  forward.mutable_constant_velocity()->set_forward_only(true);
  EXPECT_TRUE(BitwiseEqual(Smooth(forward, clip).samples(),
                           Samples(*FilterConstantVelocity(View(clip), ConstantVelocityParams{}))));
}

TEST_F(NewFiltersTest, AutoControlPointsAreChosenAndReportedPerChannel) {
  const FrameMatrix clip = NoisyClip(360, 3);
  for (const auto criterion :
       {v1::CONTROL_POINT_CRITERION_GCV, v1::CONTROL_POINT_CRITERION_SM1_BAND}) {
    v1::FilterSpec spec;
    spec.mutable_bspline()->mutable_auto_control_points()->set_criterion(criterion);
    // frame_count declared: the auto fit still buffers (it needs the samples per candidate).
    const ClipCall call = Smooth(spec, clip, clip.rows());
    AutoControlPointsParams params;
    params.criterion = criterion == v1::CONTROL_POINT_CRITERION_GCV
                           ? ControlPointCriterion::kGcv
                           : ControlPointCriterion::kSm1Band;
    const BSplineAutoFit want = *FitBSplineAuto(View(clip), BSplineParams{}, params);
    for (int c = 0; c < 3; ++c) {
      const v1::ChannelResult& r = call.summary().results(c);
      EXPECT_EQ(r.control_points(), want.channels[c].control_points) << c;
      EXPECT_EQ(r.auto_choice().criterion(),
                criterion == v1::CONTROL_POINT_CRITERION_GCV ? "gcv" : "sm1_band");
      const std::vector<double> got = Column(call.samples(), 3, c);
      const FrameMatrix curve = want.channels[c].curve.EvaluateFrames(0, clip.rows(), kRate);
      EXPECT_TRUE(BitwiseEqual(got, Samples(curve))) << c;
      if (criterion == v1::CONTROL_POINT_CRITERION_SM1_BAND && want.choices[c].in_band) {
        // The band is the paper's 10-15 %; the reported %SM1 is the metrics' own.
        EXPECT_GE(r.metrics().pct_sm1(), 10.0 - 1e-9);
        EXPECT_LE(r.metrics().pct_sm1(), 15.0 + 1e-9);
        EXPECT_TRUE(r.auto_choice().in_band());
      }
    }
  }
}

TEST_F(NewFiltersTest, RobustBSplineReportsTheSpikesItIgnored) {
  FrameMatrix clip = NoisyClip(360, 1);
  for (int64_t f : {50, 120, 121, 260}) clip(f, 0) += 25.0;  // Marker spikes.
  v1::FilterSpec spec;
  spec.mutable_bspline()->set_control_points(40);
  spec.mutable_bspline()->mutable_robust()->set_loss(v1::ROBUST_LOSS_TUKEY);
  const ClipCall call = Smooth(spec, clip, clip.rows());
  BSplineParams params;
  params.control_points = 40;
  RobustParams robust;
  robust.loss = RobustLoss::kTukey;
  const BSplineRobustFit want = *FitBSplineRobust(View(clip), params, robust);
  EXPECT_TRUE(BitwiseEqual(call.samples(),
                           Samples(want.channels[0].curve.EvaluateFrames(0, clip.rows(), kRate))));
  const v1::RobustReport& r = call.summary().results(0).robust();
  EXPECT_EQ(r.outliers(), want.robust[0].outliers);
  EXPECT_GE(r.outliers(), 4);  // At least the four injected spikes.
  EXPECT_EQ(r.iterations(), want.robust[0].iterations);
}

TEST_F(NewFiltersTest, EveryFilterReportsItsGapsAndWhetherItFilledThem) {
  FrameMatrix clip = NoisyClip(240, 1);
  for (int64_t f = 100; f < 110; ++f) clip(f, 0) = NAN;  // Ten frames.
  clip(30, 0) = NAN;
  struct Case {
    v1::FilterSpec spec;
    std::string gap_fill;
    bool filled;  // Both gaps.
  };
  std::vector<Case> cases;
  cases.push_back({BSplineSpec(30), "spline", true});
  cases.push_back({MovingAverageSpec(5, v1::WINDOW_TYPE_CENTERED), "window", false});
  v1::FilterSpec s;
  s.mutable_whittaker()->set_lambda(100);
  cases.push_back({s, "penalty", true});
  s.mutable_butterworth();
  cases.push_back({s, "interpolation", true});
  s.mutable_constant_velocity();
  cases.push_back({s, "smoother", true});
  s.mutable_one_euro();
  cases.push_back({s, "hold", true});
  for (const Case& c : cases) {
    const ClipCall call = Smooth(c.spec, clip);
    const v1::ChannelResult& r = call.summary().results(0);
    SCOPED_TRACE(r.filter());
    EXPECT_EQ(r.gap_fill(), c.gap_fill);
    ASSERT_EQ(r.gaps_size(), 2);
    EXPECT_EQ(r.gaps(0).first_frame(), 30);
    EXPECT_EQ(r.gaps(0).frame_count(), 1);
    EXPECT_EQ(r.gaps(1).first_frame(), 100);
    EXPECT_EQ(r.gaps(1).frame_count(), 10);
    // A 5-sample window fills the single missing sample but not the middle of ten.
    EXPECT_TRUE(r.gaps(0).filled());
    EXPECT_EQ(r.gaps(1).filled(), c.filled);
    const std::vector<double> out = call.samples();
    EXPECT_EQ(std::isnan(out[105]), !c.filled);
  }
}

TEST_F(NewFiltersTest, GapPenaltiesReachTheFit) {
  FrameMatrix clip = NoisyClip(240, 1);
  for (int64_t f = 100; f < 160; ++f) clip(f, 0) = NAN;  // Empties knot spans at m = 40.
  for (double weight : {0.0, 100.0, 1e4}) {
    v1::FilterSpec spec = BSplineSpec(40);
    spec.mutable_bspline()->set_gap_curvature_weight(weight);
    const ClipCall call = Smooth(spec, clip, clip.rows());
    BSplineParams params;
    params.control_points = 40;
    params.gap_curvature_weight = weight;
    const BSplineFit want = *FitBSpline(View(clip), params);
    EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(want.curve.EvaluateFrames(0, 240, kRate))))
        << weight;
    EXPECT_TRUE(call.summary().results(0).regularized());
  }
  v1::FilterSpec bad = BSplineSpec(40);
  bad.mutable_bspline()->set_gap_curvature_weight(-1.0);
  const ClipCall call = RunClip(server_.stub(), SimpleHeader(1, bad), clip, 50);
  EXPECT_EQ(call.status.error_message(),
            "header.filter.bspline.gap_curvature_weight = -1: must be >= 0 and <= 1e8");
}

// A yaw turning steadily through +-180 degrees, in (-180, 180], with noise: the true angle is
// 150 + 40 t degrees, t in seconds, so it crosses 180 at t = 0.75 s (frame 90).
FrameMatrix WrappingYaw(int64_t frames) {
  FrameMatrix clip = NoisyClip(frames, 1);  // For its noise: its channel 0 less sin(2 pi 0.7 t).
  for (int64_t f = 0; f < frames; ++f) {
    const double t = FrameTime(f, kRate);
    const double noise = clip(f, 0) - std::sin(2.0 * M_PI * 0.7 * t);
    double a = 150.0 + 40.0 * t + noise;
    a = std::remainder(a, 360.0);
    if (a <= -180.0) a += 360.0;
    clip(f, 0) = a;
  }
  return clip;
}

double CircularDistance(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

TEST_F(NewFiltersTest, RotationChannelsAreUnwrappedAndWrappedBack) {
  const FrameMatrix clip = WrappingYaw(240);
  v1::ClipHeader header = SimpleHeader(1, BSplineSpec(20));
  header.mutable_channels(0)->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
  const ClipCall call = RunClip(server_.stub(), header, clip, 50);
  ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
  // Declared, the length lets the B-spline fit the chunks as they come, unwrapping them as they
  // arrive and wrapping the output back from the turns it logged: the same output.
  header.set_frame_count(clip.rows());
  const ClipCall fitted_as_sent = RunClip(server_.stub(), header, clip, 50);
  ASSERT_TRUE(fitted_as_sent.status.ok()) << StatusText(fitted_as_sent.status);
  EXPECT_TRUE(BitwiseEqual(fitted_as_sent.samples(), call.samples()));
  EXPECT_TRUE(fitted_as_sent.summary().results(0).unwrapped());
  EXPECT_FALSE(fitted_as_sent.summary().results(0).metrics().has_max_abs_deviation());
  const std::vector<double> out = call.samples();
  double worst = 0.0;
  for (int64_t f = 0; f < clip.rows(); ++f) {
    const double truth = 150.0 + 40.0 * FrameTime(f, kRate);
    worst = std::max(worst, CircularDistance(out[f], truth));
    EXPECT_GT(out[f], -180.0);  // The input's convention, (-180, 180].
    EXPECT_LE(out[f], 180.0);
  }
  // The noise is uniform in +-0.05 degrees; a cubic spline of 20 control points through a
  // straight line plus that noise stays well within 0.1 of the line.
  EXPECT_LT(worst, 0.1);
  const v1::ChannelResult& r = call.summary().results(0);
  EXPECT_TRUE(r.unwrapped());
  // SM1 of the unwrapped input: about 40 degrees a second over 2 s plus the noise's
  // differences, far below the single 360-degree jump of the wrapped signal.
  EXPECT_LT(r.metrics().sm1_before(), 100.0);

  // raw_rotations: smoothed as given, the jump is smeared (the error reaches tens of degrees).
  header.set_raw_rotations(true);
  const ClipCall raw = RunClip(server_.stub(), header, clip, 50);
  ASSERT_TRUE(raw.status.ok()) << StatusText(raw.status);
  double raw_worst = 0.0;
  for (int64_t f = 0; f < clip.rows(); ++f) {
    raw_worst =
        std::max(raw_worst, CircularDistance(raw.samples()[f], 150.0 + 40.0 * FrameTime(f, kRate)));
  }
  EXPECT_GT(raw_worst, 30.0);
  EXPECT_FALSE(raw.summary().results(0).unwrapped());
}

// ---------------------------------------------------------------------------------------------
// Streams

std::vector<double> StreamOutputs(v1::Smoothd::Stub& stub, const v1::StreamConfig& config,
                                  const FrameMatrix& clip, v1::StreamSummary* summary = nullptr) {
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(config)};
  for (int64_t f = 0; f < clip.rows(); ++f) {
    requests.push_back(StreamFramesRequest(
        static_cast<uint64_t>(f),
        absl::MakeConstSpan(clip.data() + f * clip.cols(), static_cast<size_t>(clip.cols()))));
  }
  const StreamRun run = RunStreamRequests(stub, requests);
  EXPECT_TRUE(run.status.ok()) << StatusText(run.status);
  std::vector<double> out;
  for (const auto& r : run.responses) {
    if (r.has_frames())
      out.insert(out.end(), r.frames().samples().begin(), r.frames().samples().end());
    if (r.has_summary() && summary != nullptr) *summary = r.summary();
  }
  return out;
}

TEST_F(NewFiltersTest, StreamedOneEuroAndConstantVelocityAreTheirCoreFiltersSampleBySample) {
  FrameMatrix clip = NoisyClip(150, 2);
  clip(40, 1) = NAN;
  v1::FilterSpec spec;
  spec.mutable_one_euro();
  v1::StreamConfig config = SimpleConfig(2, spec);
  v1::ChannelOverride* o = config.add_overrides();
  o->add_channels("c1");
  o->mutable_filter()->mutable_constant_velocity();
  const std::vector<double> got = StreamOutputs(server_.stub(), config, clip);
  OneEuroFilter euro = *OneEuroFilter::Create(OneEuroParams{}, kRate);
  ConstantVelocityKalman cv = *ConstantVelocityKalman::Create(ConstantVelocityParams{}, kRate);
  std::vector<double> want;
  for (int64_t f = 0; f < clip.rows(); ++f) {
    want.push_back(euro.Filter(clip(f, 0), FrameTime(f, kRate)));
    want.push_back(cv.Filter(clip(f, 1)));
  }
  EXPECT_TRUE(BitwiseEqual(got, want));
}

TEST_F(NewFiltersTest, StreamedRotationsAreUnwrappedCausally) {
  const FrameMatrix clip = WrappingYaw(240);
  v1::StreamConfig config = SimpleConfig(1, KalmanSpec());
  config.mutable_channels(0)->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
  const std::vector<double> got = StreamOutputs(server_.stub(), config, clip);
  ScalarKalman kalman = *ScalarKalman::Create(KalmanParams{});
  AngleUnwrapper angles;
  std::vector<double> want;
  for (int64_t f = 0; f < clip.rows(); ++f) {
    want.push_back(angles.Rewrap(kalman.Filter(angles.Unwrap(clip(f, 0)))));
  }
  EXPECT_TRUE(BitwiseEqual(got, want));
  for (double v : got) {
    EXPECT_GT(v, -180.0);
    EXPECT_LE(v, 180.0);
  }
}

TEST_F(NewFiltersTest, NewStreamingFiltersResumeBitForBit) {
  FrameMatrix clip = NoisyClip(120, 2);
  for (int64_t f = 0; f < clip.rows(); ++f) clip(f, 1) = std::remainder(100.0 * f, 360.0);
  v1::FilterSpec spec;
  spec.mutable_one_euro();
  v1::StreamConfig config = SimpleConfig(2, spec);
  config.mutable_channels(1)->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
  v1::ChannelOverride* o = config.add_overrides();
  o->add_channels("c1");
  o->mutable_filter()->mutable_constant_velocity();
  config.set_resume_every(10);
  clip(20, 0) = clip(21, 0) = clip(55, 1) = NAN;  // Gaps before and after the token.
  v1::StreamSummary unbroken_summary;
  const std::vector<double> unbroken =
      StreamOutputs(server_.stub(), config, clip, &unbroken_summary);

  // The first 57 frames, keeping the last token (after frame 50).
  std::string token;
  {
    StreamCall call(server_.stub());
    ASSERT_TRUE(call.Config(config));
    for (int64_t f = 0; f < 57; ++f) {
      ASSERT_TRUE(call.Frames(f, 0, {clip(f, 0), clip(f, 1)}));
      v1::StreamFilterResponse response;
      ASSERT_TRUE(call.Read(response));
      if (!response.frames().resume_token().empty()) token = response.frames().resume_token();
    }
    EXPECT_TRUE(call.Close().ok());
  }
  ASSERT_FALSE(token.empty());
  v1::StreamConfig resumed = config;
  resumed.set_resume_token(token);
  const FrameMatrix rest = clip.bottomRows(clip.rows() - 50);
  v1::StreamSummary continued_summary;
  const std::vector<double> continued =
      StreamOutputs(server_.stub(), resumed, rest, &continued_summary);
  EXPECT_TRUE(BitwiseEqual(continued, absl::MakeConstSpan(unbroken).subspan(100)));
  // The whole stream's results, gaps and metrics included, as if unbroken.
  ASSERT_EQ(continued_summary.results_size(), 2);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(continued_summary.results(c).SerializeAsString(),
              unbroken_summary.results(c).SerializeAsString())
        << c;
  }
  EXPECT_EQ(continued_summary.results(0).gaps_size(), 1);
  EXPECT_EQ(continued_summary.results(1).gaps(0).first_frame(), 55);
}

TEST_F(NewFiltersTest, StreamsReportTheirGapsAndWhetherTheOutputFilledThem) {
  FrameMatrix clip = NoisyClip(300, 2);
  clip(0, 0) = clip(1, 0) = NAN;  // Before Kalman's first measurement.
  for (int64_t f = 100; f < 105; ++f) clip(f, 0) = clip(f, 1) = NAN;  // Five frames.
  v1::StreamConfig config = SimpleConfig(2, KalmanSpec());
  v1::ChannelOverride* o = config.add_overrides();
  o->add_channels("c1");
  *o->mutable_filter() = MovingAverageSpec(3, v1::WINDOW_TYPE_TRAILING);
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(config)};
  for (int64_t f = 0; f < clip.rows(); ++f) {
    requests.push_back(StreamFramesRequest(static_cast<uint64_t>(f), {clip(f, 0), clip(f, 1)}));
  }
  const StreamRun run = RunStreamRequests(server_.stub(), requests);
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  const v1::StreamSummary& summary = run.responses.back().summary();
  // Kalman: no estimate before the first measurement (NaN), the prediction after.
  const v1::ChannelResult& k = summary.results(0);
  EXPECT_EQ(k.gap_fill(), "prediction");
  ASSERT_EQ(k.gaps_size(), 2);
  EXPECT_EQ(k.gaps(0).first_frame(), 0);
  EXPECT_EQ(k.gaps(0).frame_count(), 2);
  EXPECT_FALSE(k.gaps(0).filled());
  EXPECT_EQ(k.gaps(1).first_frame(), 100);
  EXPECT_EQ(k.gaps(1).frame_count(), 5);
  EXPECT_TRUE(k.gaps(1).filled());
  // A trailing window of 3 has nothing from the third missing frame on.
  const v1::ChannelResult& ma = summary.results(1);
  EXPECT_EQ(ma.gap_fill(), "window");
  ASSERT_EQ(ma.gaps_size(), 1);
  EXPECT_FALSE(ma.gaps(0).filled());
  EXPECT_EQ(ma.gaps_not_listed(), 0);
}

TEST_F(NewFiltersTest, AStreamListsItsFirstThousandGapsAndCountsTheRest) {
  const int64_t frames = 2 * 1003;
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(SimpleConfig(1, KalmanSpec()))};
  std::vector<double> samples;
  for (int64_t f = 0; f < frames; ++f) samples.push_back(f % 2 == 1 ? NAN : 1.0);
  for (size_t i = 0; i < samples.size(); i += 500) {
    const size_t n = std::min<size_t>(500, samples.size() - i);
    requests.push_back(StreamFramesRequest(i, absl::MakeConstSpan(samples).subspan(i, n)));
  }
  const StreamRun run = RunStreamRequests(server_.stub(), requests);
  ASSERT_TRUE(run.status.ok()) << StatusText(run.status);
  const v1::ChannelResult& r = run.responses.back().summary().results(0);
  ASSERT_EQ(r.gaps_size(), 1000);  // StreamGaps::kMaxListed.
  EXPECT_EQ(r.gaps(999).first_frame(), 1999);
  EXPECT_EQ(r.gaps_not_listed(), 3);  // 1003 runs of one frame in all.
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST_F(NewFiltersTest, BadParametersNameTheFieldAndTheReason) {
  struct Case {
    std::string name;
    v1::FilterSpec spec;
    std::string message;
  };
  std::vector<Case> cases;
  {
    v1::FilterSpec s;
    s.mutable_butterworth()->set_cutoff_hz(70.0);
    cases.push_back({"AboveNyquist", s, "header.filter.butterworth.cutoff_hz = 70"});
  }
  {
    v1::FilterSpec s;
    s.mutable_savitzky_golay()->set_window(51);
    cases.push_back({"WindowLongerThanClip", s, "header.filter.savitzky_golay.window = 51"});
  }
  {
    v1::FilterSpec s;
    s.mutable_whittaker()->set_lambda(-1.0);
    cases.push_back({"NegativeLambda", s, "header.filter.whittaker.lambda = -1"});
  }
  {
    v1::FilterSpec s = BSplineSpec(10);
    s.mutable_bspline()->clear_control_points();
    s.mutable_bspline()->mutable_auto_control_points();
    s.mutable_bspline()->mutable_robust();
    cases.push_back({"RobustWithAuto", s,
                     "header.filter.bspline.robust: needs control_points or "
                     "control_points_per_second, not auto_control_points"});
  }
  {
    v1::FilterSpec s;
    s.mutable_one_euro()->set_min_cutoff(0.0);
    cases.push_back({"ZeroCutoff", s, "header.filter.one_euro.min_cutoff = 0"});
  }
  const FrameMatrix clip = NoisyClip(40, 1);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const ClipCall call = RunClip(server_.stub(), SimpleHeader(1, c.spec), clip, 10);
    EXPECT_EQ(call.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(call.status.error_message().rfind(c.message, 0), 0u) << call.status.error_message();
  }
  ExpectNextCallsSucceed(server_.stub());
}

TEST_F(NewFiltersTest, StreamsRejectOfflineFiltersAndNeedTheFrameRateForTimedOnes) {
  v1::FilterSpec whittaker;
  whittaker.mutable_whittaker();
  StreamRun run = RunStreamRequests(server_.stub(), {ConfigRequest(SimpleConfig(1, whittaker))});
  EXPECT_EQ(run.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(run.status.error_message(),
            "config.filter.whittaker: the Whittaker smoother solves for whole clips; use "
            "SmoothClip, or a causal filter (none, moving_average, kalman, one_euro, "
            "constant_velocity) here");

  v1::FilterSpec euro;
  euro.mutable_one_euro();
  v1::StreamConfig config = SimpleConfig(1, euro);
  config.set_frame_rate(0.0);
  run = RunStreamRequests(server_.stub(), {ConfigRequest(config)});
  EXPECT_EQ(run.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(run.status.error_message(),
            "config.frame_rate = 0: the one_euro filter of channel \"c0\" needs the frame rate "
            "(frames per second, > 0)");
  ExpectNextCallsSucceed(server_.stub());
}

}  // namespace
}  // namespace smoothd::server::testing
