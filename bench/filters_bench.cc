// Every offline filter side by side on one mocap-shaped clip (132 channels, slow sinusoids plus
// noise, 120 Hz), as the time per sample and as a ratio to the paper's least-squares B-spline
// run in the same process: the numbers docs/performance.md quotes. Automatic choices (GCV,
// the %SM1 band, leave-one-out) include their whole search.
//
//   build/bench/filters_bench --benchmark_filter=/12000    (10^5-frame clips: /100000)
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <utility>

#include "bench/mocap_like_clip.h"
#include "benchmark/benchmark.h"
#include "core/filters/butterworth.h"
#include "core/filters/kalman_cv.h"
#include "core/filters/one_euro.h"
#include "core/filters/running_median.h"
#include "core/filters/savitzky_golay.h"
#include "core/penalized/pspline.h"
#include "core/penalized/whittaker.h"
#include "core/spline/bspline_auto.h"
#include "core/spline/bspline_fit.h"
#include "core/spline/bspline_robust.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;
constexpr int64_t kChannels = 132;

// bench/core_bench.cc's clip, cached per length.
const FrameMatrix& Clip(int64_t frames) {
  static auto* cache = new std::map<int64_t, FrameMatrix>;
  auto it = cache->find(frames);
  if (it == cache->end()) it = cache->emplace(frames, MocapLikeClip(frames, kChannels)).first;
  return it->second;
}

// Runs `smooth` (which returns something to keep) on the clip of state.range(0) frames.
template <typename F>
void Run(benchmark::State& state, F smooth) {
  const int64_t frames = state.range(0);
  const ClipView view = ClipView::Of(Clip(frames), kRate);
  for (auto _ : state) {
    auto out = smooth(view);
    if (!out.ok()) {
      state.SkipWithError(std::string(out.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(state.iterations() * frames * kChannels);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(frames * kChannels),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BSplineParams PaperSpline(int64_t frames) {
  BSplineParams p;
  p.control_points = std::max<int64_t>(4, frames / 10);  // As core_bench: 12 a second.
  return p;
}

void BM_BSpline(benchmark::State& state) {
  Run(state, [&](const ClipView& v) { return FitBSpline(v, PaperSpline(v.frames)); });
}
void BM_BSplineAutoGcv(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FitBSplineAuto(v, BSplineParams{}, {}); });
}
void BM_BSplineAutoSm1Band(benchmark::State& state) {
  AutoControlPointsParams a;
  a.criterion = ControlPointCriterion::kSm1Band;
  Run(state, [&](const ClipView& v) { return FitBSplineAuto(v, BSplineParams{}, a); });
}
void BM_BSplineRobustHuber(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FitBSplineRobust(v, PaperSpline(v.frames), {}); });
}
void BM_PSplineGcv(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FitPSpline(v, PSplineParams{}); });
}
void BM_WhittakerGcv(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FitWhittaker(v, WhittakerParams{}); });
}
void BM_WhittakerFixedLambda(benchmark::State& state) {
  WhittakerParams p;
  p.lambda = 1e4;
  Run(state, [&](const ClipView& v) { return FitWhittaker(v, p); });
}
void BM_Butterworth(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FilterButterworth(v, ButterworthParams{}); });
}
void BM_SavitzkyGolay(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FilterSavitzkyGolay(v, SavitzkyGolayParams{}); });
}
void BM_OneEuro(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FilterOneEuro(v, OneEuroParams{}); });
}
void BM_RunningMedian(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FilterRunningMedian(v, RunningMedianParams{}); });
}
void BM_RunningMedian21(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FilterRunningMedian(v, RunningMedianParams{21}); });
}
void BM_ConstantVelocityRts(benchmark::State& state) {
  Run(state, [](const ClipView& v) { return FitConstantVelocity(v, ConstantVelocityParams{}); });
}

// 100 s and about 14 min of 120 Hz capture.
#define SMOOTHD_FILTER_BENCH(name) \
  BENCHMARK(name)->Arg(12'000)->Arg(100'000)->Unit(benchmark::kMillisecond)
SMOOTHD_FILTER_BENCH(BM_BSpline);
SMOOTHD_FILTER_BENCH(BM_BSplineAutoGcv);
SMOOTHD_FILTER_BENCH(BM_BSplineAutoSm1Band);
SMOOTHD_FILTER_BENCH(BM_BSplineRobustHuber);
SMOOTHD_FILTER_BENCH(BM_PSplineGcv);
SMOOTHD_FILTER_BENCH(BM_WhittakerGcv);
SMOOTHD_FILTER_BENCH(BM_WhittakerFixedLambda);
SMOOTHD_FILTER_BENCH(BM_Butterworth);
SMOOTHD_FILTER_BENCH(BM_SavitzkyGolay);
SMOOTHD_FILTER_BENCH(BM_OneEuro);
SMOOTHD_FILTER_BENCH(BM_ConstantVelocityRts);
SMOOTHD_FILTER_BENCH(BM_RunningMedian);
SMOOTHD_FILTER_BENCH(BM_RunningMedian21);

}  // namespace
}  // namespace smoothd

BENCHMARK_MAIN();
