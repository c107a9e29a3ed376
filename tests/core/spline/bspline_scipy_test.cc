// smoothd's least-squares B-spline against an independent implementation. Every expected number
// is scipy 1.10.1's: coefficients from scipy.interpolate.make_lsq_spline, values and first and
// second derivatives (per second) from BSpline and BSpline.derivative, read from
// tests/reference/bspline_scipy_reference.txt. tests/reference/gen_bspline_reference.py writes
// that file; its docstring gives the format and the shared conventions (t_f = f / 120, clamped
// uniform knots over [0, (n - 1) / 120], a NaN sample = weight 0 in scipy).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/signal/clip.h"
#include "core/spline/bspline_curve.h"
#include "core/spline/bspline_fit.h"
#include "gtest/gtest.h"
#include "tests/support/amc.h"
#include "tests/support/reference_file.h"
#include "tests/support/shared_data.h"

namespace smoothd {
namespace {

// The generator checks scipy against a dense QR solve (agreement ~1e-14 of max|y|), so the
// reference is the exact least-squares fit; 1e-9 leaves room for smoothd's normal equations at
// p = 5 and nothing more.
constexpr double kTolerance = 1e-9;

constexpr const char* kRandomCases[] = {
    "random_p1_n50_m10",   "random_p2_n200_m41", "random_p3_n50_m4",     "random_p3_n200_m60",
    "random_p4_n597_m150", "random_p5_n200_m40", "random_p5_n2000_m400", "random_p1_n2000_m400",
};
constexpr const char* kGapCases[] = {"gaps_p3_n2000_m100", "gaps_p1_n200_m21", "gaps_p5_n597_m60"};
constexpr const char* kPaperChannel3Cases[] = {"cmu_11_01_rz_p1_m200", "cmu_11_01_rz_p2_m99",
                                               "cmu_11_01_rz_p3_m60", "cmu_11_01_rz_p5_m150"};
constexpr const char* kMultiChannelCase = "multi_p3_n597_m80_c5";

struct ReferenceCase {
  std::string name;
  int degree = 0;
  int64_t control_points = 0;
  int64_t frames = 0;
  int64_t channels = 0;
  std::vector<double> input;  // frames x channels, frame-major; empty for a shared clip.
  testing::SharedInput shared;
  std::vector<std::vector<Gap>> gaps;  // Per channel, as numpy found the NaN runs.
  std::vector<double> coefficients;    // control points x channels, row-major.
  std::vector<int64_t> frames_evaluated;
  std::vector<double> times;
  // Index = derivative order 0..min(p, 2); each frames_evaluated (or times) x channels.
  std::vector<std::vector<double>> at_frames;
  std::vector<std::vector<double>> at_times;
};

struct Reference {
  double frame_rate = 0.0;
  std::map<std::string, ReferenceCase> cases;
};

Reference ParseReference(const std::filesystem::path& path) {
  Reference ref;
  ReferenceCase current;
  testing::ForEachReferenceLine(path, [&](const std::string& key, std::istringstream& words) {
    if (current.shared.Parse(key, words)) return;  // input_source, input_sum.
    if (key == "frame_rate") {
      words >> ref.frame_rate;
    } else if (key == "case") {
      current = ReferenceCase();
      words >> current.name;
    } else if (key == "degree") {
      words >> current.degree;
    } else if (key == "control_points") {
      words >> current.control_points;
    } else if (key == "frames") {
      words >> current.frames;
    } else if (key == "channels") {
      words >> current.channels;
      current.gaps.resize(static_cast<size_t>(current.channels));
    } else if (key == "input") {
      current.input = testing::ParseDoubles(words);
    } else if (key == "gaps") {
      size_t channel = 0;
      words >> channel;
      Gap gap;
      while (words >> gap.first >> gap.count) current.gaps.at(channel).push_back(gap);
    } else if (key == "coefficients") {
      current.coefficients = testing::ParseDoubles(words);
    } else if (key == "frames_evaluated") {
      for (int64_t f = 0; words >> f;) current.frames_evaluated.push_back(f);
    } else if (key == "times") {
      current.times = testing::ParseDoubles(words);
    } else if (key == "values" || key == "d1" || key == "d2") {
      current.at_frames.push_back(testing::ParseDoubles(words));
    } else if (key == "time_values" || key == "time_d1" || key == "time_d2") {
      current.at_times.push_back(testing::ParseDoubles(words));
    } else if (key == "end") {
      ref.cases[current.name] = current;
    } else {
      throw std::runtime_error("unknown key " + key + " in " + path.string());
    }
  });
  return ref;
}

const Reference& LoadReference() {
  static const Reference* ref = new Reference(ParseReference(
      ::smoothd::testing::SourceDir() / "tests/reference/bspline_scipy_reference.txt"));
  return *ref;
}

const ReferenceCase* FindCase(const std::string& name) {
  const auto& cases = LoadReference().cases;
  auto it = cases.find(name);
  return it == cases.end() ? nullptr : &it->second;
}

FrameMatrix InlineInput(const ReferenceCase& ref) {
  return Eigen::Map<const FrameMatrix>(ref.input.data(), ref.frames, ref.channels);
}

// Compares one fit with scipy's: coefficients relative to max|y| of the channel, values and
// derivatives relative to max|scipy's value| of that order and channel, evaluated both with
// EvaluateFrames over the whole clip and with Evaluate at the frame times and off-grid times.
void ExpectFitMatchesScipy(const ReferenceCase& ref, const FrameMatrix& input,
                           const BSplineFit& fit) {
  const double rate = LoadReference().frame_rate;
  const int64_t c = ref.channels;
  const BSplineCurve& curve = fit.curve;
  ASSERT_EQ(curve.degree(), ref.degree);
  ASSERT_EQ(curve.channels(), c);
  ASSERT_EQ(curve.coefficients().rows(), ref.control_points);
  ASSERT_EQ(ref.coefficients.size(), static_cast<size_t>(ref.control_points * c));
  ASSERT_EQ(fit.regularized.size(), static_cast<size_t>(c));
  ASSERT_EQ(fit.gaps.size(), static_cast<size_t>(c));
  // Values, d1 and (from p = 2) d2: a derivative of order > p is not defined in scipy.
  const size_t orders = static_cast<size_t>(std::min(ref.degree, 2)) + 1;
  ASSERT_EQ(ref.at_frames.size(), orders);
  ASSERT_EQ(ref.at_times.size(), orders);
  const std::vector<double> samples(input.data(), input.data() + input.size());

  std::ostringstream summary;
  summary << "[  scipy   ] " << ref.name << " worst relative error:";
  for (int64_t ch = 0; ch < c; ++ch) {
    SCOPED_TRACE("channel " + std::to_string(ch));
    if (c > 1) summary << (ch == 0 ? "" : ";") << " channel " << ch << ':';
    // scipy has no regularization: a match means none was used, and these gaps leave every
    // knot span with data (the generator checks), so none was needed.
    EXPECT_FALSE(fit.regularized[static_cast<size_t>(ch)]);
    EXPECT_EQ(fit.gaps[static_cast<size_t>(ch)], ref.gaps[static_cast<size_t>(ch)]);

    const double y_scale = testing::MaxAbsPerChannel(samples, c)[static_cast<size_t>(ch)];
    testing::WorstError coefficients;
    for (int64_t i = 0; i < ref.control_points; ++i) {
      coefficients.Add(curve.coefficients()(i, ch),
                       ref.coefficients[static_cast<size_t>(i * c + ch)], y_scale,
                       "control point " + std::to_string(i));
    }
    coefficients.ExpectWithin(kTolerance,
                              "coefficients relative to " + testing::FormatExact(y_scale));
    summary << " coefficients " << coefficients.worst();

    for (int order = 0; order < static_cast<int>(orders); ++order) {
      const std::vector<double>& at_frames = ref.at_frames[static_cast<size_t>(order)];
      const std::vector<double>& at_times = ref.at_times[static_cast<size_t>(order)];
      ASSERT_EQ(at_frames.size(), ref.frames_evaluated.size() * static_cast<size_t>(c));
      ASSERT_EQ(at_times.size(), ref.times.size() * static_cast<size_t>(c));
      const double scale =
          std::max(testing::MaxAbsPerChannel(at_frames, c)[static_cast<size_t>(ch)],
                   testing::MaxAbsPerChannel(at_times, c)[static_cast<size_t>(ch)]);
      ASSERT_GT(scale, 0.0);
      const std::string what = order == 0 ? "values" : "d" + std::to_string(order);
      testing::WorstError error;
      const FrameMatrix all = curve.EvaluateFrames(0, ref.frames, rate, order);
      ASSERT_EQ(all.rows(), ref.frames);
      for (size_t k = 0; k < ref.frames_evaluated.size(); ++k) {
        const int64_t f = ref.frames_evaluated[k];
        const double expected = at_frames[k * static_cast<size_t>(c) + static_cast<size_t>(ch)];
        error.Add(all(f, ch), expected, scale, "EvaluateFrames frame " + std::to_string(f));
        error.Add(curve.Evaluate(FrameTime(f, rate), ch, order), expected, scale,
                  "Evaluate frame " + std::to_string(f));
      }
      for (size_t k = 0; k < ref.times.size(); ++k) {
        error.Add(curve.Evaluate(ref.times[k], ch, order),
                  at_times[k * static_cast<size_t>(c) + static_cast<size_t>(ch)], scale,
                  "Evaluate t = " + std::to_string(ref.times[k]));
      }
      error.ExpectWithin(kTolerance, what + " relative to " + testing::FormatExact(scale));
      summary << ' ' << what << ' ' << error.worst();
    }
  }
  std::cout << summary.str() << std::endl;
}

void ExpectMatchesScipy(const ReferenceCase& ref, const FrameMatrix& input) {
  ASSERT_EQ(input.rows(), ref.frames);
  ASSERT_EQ(input.cols(), ref.channels);
  BSplineParams params;
  params.degree = ref.degree;
  params.control_points = ref.control_points;
  const absl::StatusOr<BSplineFit> fit =
      FitBSpline(ClipView::Of(input, LoadReference().frame_rate), params);
  ASSERT_TRUE(fit.ok()) << fit.status();
  ExpectFitMatchesScipy(ref, input, *fit);
}

TEST(BSplineScipyTest, ReferenceFileHoldsExactlyTheCasesTested) {
  // A case the generator writes but no test reads would be a check that never runs.
  std::set<std::string> tested(std::begin(kRandomCases), std::end(kRandomCases));
  tested.insert(std::begin(kGapCases), std::end(kGapCases));
  tested.insert(std::begin(kPaperChannel3Cases), std::end(kPaperChannel3Cases));
  tested.insert(kMultiChannelCase);
  EXPECT_EQ(testing::CaseNames(LoadReference().cases), tested);
  EXPECT_EQ(LoadReference().frame_rate, 120.0);
}

TEST(BSplineScipyTest, RandomSignalsMatchMakeLsqSplineForDegreesOneToFive) {
  for (const char* name : kRandomCases) {
    SCOPED_TRACE(name);
    const ReferenceCase* ref = FindCase(name);
    ASSERT_NE(ref, nullptr);
    ASSERT_TRUE(ref->gaps[0].empty());
    ExpectMatchesScipy(*ref, InlineInput(*ref));
  }
}

TEST(BSplineScipyTest, MissingSamplesFitLikeZeroWeightsWithoutRegularization) {
  // NaN in smoothd = w_j = 0 in make_lsq_spline. Gaps of at most 5 frames against knot spans of
  // 10-21 frames, including the first and last frames of two clips.
  for (const char* name : kGapCases) {
    SCOPED_TRACE(name);
    const ReferenceCase* ref = FindCase(name);
    ASSERT_NE(ref, nullptr);
    ASSERT_FALSE(ref->gaps[0].empty());
    ExpectMatchesScipy(*ref, InlineInput(*ref));
  }
}

TEST(BSplineScipyTest, PaperChannel3MatchesMakeLsqSpline) {
  SMOOTHD_REQUIRE_SHARED(amc, "data/cmu/11_01.amc");
  const std::vector<double> rz = ::smoothd::testing::ReadPaperChannel3(amc);
  ASSERT_EQ(rz.size(), 597u);
  const FrameMatrix input = Eigen::Map<const FrameMatrix>(rz.data(), 597, 1);
  for (const char* name : kPaperChannel3Cases) {
    SCOPED_TRACE(name);
    const ReferenceCase* ref = FindCase(name);
    ASSERT_NE(ref, nullptr);
    ASSERT_EQ(ref->shared.path, "data/cmu/11_01.amc");
    ASSERT_EQ(ref->shared.segment, "root");
    ASSERT_EQ(ref->shared.value_index, 5);
    ASSERT_NO_FATAL_FAILURE(testing::ExpectSharedInput(rz, ref->shared, 597));
    ExpectMatchesScipy(*ref, input);
  }
}

TEST(BSplineScipyTest, ChannelsFittedTogetherMatchEachFittedAlone) {
  // make_lsq_spline has one weight vector for all columns, so the generator fitted each of the
  // five channels alone; smoothd fits them in one call, sharing a factorization per pattern.
  const ReferenceCase* ref = FindCase(kMultiChannelCase);
  ASSERT_NE(ref, nullptr);
  const FrameMatrix input = InlineInput(*ref);
  // Channels 0 and 2 have no gaps, 1 and 3 share a pattern, 4 has its own: three patterns.
  ASSERT_TRUE(ref->gaps[0].empty() && ref->gaps[2].empty());
  ASSERT_FALSE(ref->gaps[1].empty());
  ASSERT_EQ(ref->gaps[1], ref->gaps[3]);
  ASSERT_FALSE(ref->gaps[4].empty());
  ASSERT_NE(ref->gaps[4], ref->gaps[1]);

  BSplineParams params;
  params.degree = ref->degree;
  params.control_points = ref->control_points;
  const absl::StatusOr<BSplineFit> fit =
      FitBSpline(ClipView::Of(input, LoadReference().frame_rate), params);
  ASSERT_TRUE(fit.ok()) << fit.status();
  EXPECT_EQ(fit->factorizations, 3);
  ExpectFitMatchesScipy(*ref, input, *fit);
}

TEST(BSplineScipyTest, AccumulatorFedInChunksMatchesMakeLsqSpline) {
  // The streaming path on the multi-channel case, in chunks of 7 frames (597 = 85 x 7 + 2).
  const ReferenceCase* ref = FindCase(kMultiChannelCase);
  ASSERT_NE(ref, nullptr);
  const FrameMatrix input = InlineInput(*ref);
  BSplineParams params;
  params.degree = ref->degree;
  params.control_points = ref->control_points;
  absl::StatusOr<BSplineAccumulator> accumulator =
      BSplineAccumulator::Create(params, ref->frames, ref->channels, LoadReference().frame_rate);
  ASSERT_TRUE(accumulator.ok()) << accumulator.status();
  constexpr int64_t kChunk = 7;
  for (int64_t first = 0; first < ref->frames; first += kChunk) {
    const int64_t count = std::min(kChunk, ref->frames - first);
    ASSERT_TRUE(accumulator
                    ->AddFrames(absl::MakeConstSpan(input.data() + first * ref->channels,
                                                    static_cast<size_t>(count * ref->channels)))
                    .ok());
  }
  ASSERT_EQ(accumulator->frames_added(), ref->frames);
  const absl::StatusOr<BSplineFit> fit = accumulator->Solve();
  ASSERT_TRUE(fit.ok()) << fit.status();
  ExpectFitMatchesScipy(*ref, input, *fit);
}

}  // namespace
}  // namespace smoothd
