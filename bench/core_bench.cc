// Google Benchmark over the numerical core: B-spline fit + evaluation, moving averages,
// Kalman, metrics, and a plain copy of the same data (the physical floor), on mocap-shaped
// clips (frames x channels, frame-major). items_processed = samples (frames x channels).
//
//   build/bench/core_bench --benchmark_filter=BSpline   (see docs/performance.md)
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "Eigen/SparseCholesky"
#include "Eigen/SparseCore"
#include "bench/mocap_like_clip.h"
#include "benchmark/benchmark.h"
#include "core/filters/kalman.h"
#include "core/filters/moving_average.h"
#include "core/linalg/band_ldlt.h"
#include "core/signal/metrics.h"
#include "core/spline/bspline_fit.h"

namespace smoothd {
namespace {

constexpr double kRate = 120.0;

const FrameMatrix& CachedClip(int64_t frames, int64_t channels) {
  static std::map<std::pair<int64_t, int64_t>, FrameMatrix>* cache =
      new std::map<std::pair<int64_t, int64_t>, FrameMatrix>;
  auto key = std::pair(frames, channels);
  auto it = cache->find(key);
  if (it == cache->end()) it = cache->emplace(key, MocapLikeClip(frames, channels)).first;
  return it->second;
}

// Args: total samples, channels, control points (0 = frames / 10).
void BM_BSplineFitEvaluate(benchmark::State& state) {
  const int64_t channels = state.range(1);
  const int64_t frames = state.range(0) / channels;
  const int64_t m =
      state.range(2) > 0 ? std::min(state.range(2), frames) : std::max<int64_t>(4, frames / 10);
  const FrameMatrix& clip = CachedClip(frames, channels);
  for (auto _ : state) {
    absl::StatusOr<BSplineFit> fit = FitBSpline(ClipView::Of(clip, kRate), BSplineParams{3, m});
    FrameMatrix out = fit->curve.EvaluateFrames(0, frames, kRate);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * frames * channels);
  state.SetBytesProcessed(state.iterations() * frames * channels * 16);  // In + out.
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(frames * channels),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// The floor: reading the input and writing an output of the same size.
void BM_Copy(benchmark::State& state) {
  const int64_t channels = state.range(1);
  const int64_t frames = state.range(0) / channels;
  const FrameMatrix& clip = CachedClip(frames, channels);
  for (auto _ : state) {
    FrameMatrix out(frames, channels);
    std::memcpy(out.data(), clip.data(), sizeof(double) * static_cast<size_t>(clip.size()));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * frames * channels);
  state.SetBytesProcessed(state.iterations() * frames * channels * 16);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(frames * channels),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_MovingAverage(benchmark::State& state) {
  const int64_t channels = 132, frames = state.range(0) / channels;
  const FrameMatrix& clip = CachedClip(frames, channels);
  const MovingAverageParams params{
      static_cast<int>(state.range(1)),
      state.range(2) ? MovingAverageWindow::kCentered : MovingAverageWindow::kTrailing,
      MovingAverageConvention::kTextbook};
  for (auto _ : state) {
    absl::StatusOr<FrameMatrix> out = FilterMovingAverage(ClipView::Of(clip, kRate), params);
    benchmark::DoNotOptimize(out->data());
  }
  state.SetItemsProcessed(state.iterations() * frames * channels);
}

void BM_Kalman(benchmark::State& state) {
  const int64_t channels = 132, frames = state.range(0) / channels;
  const FrameMatrix& clip = CachedClip(frames, channels);
  KalmanParams params;
  params.convention = state.range(1) ? KalmanConvention::kPaper : KalmanConvention::kTextbook;
  for (auto _ : state) {
    absl::StatusOr<FrameMatrix> out = FilterKalman(ClipView::Of(clip, kRate), params);
    benchmark::DoNotOptimize(out->data());
  }
  state.SetItemsProcessed(state.iterations() * frames * channels);
}

void BM_Metrics(benchmark::State& state) {
  const int64_t channels = 132, frames = state.range(0) / channels;
  const FrameMatrix& clip = CachedClip(frames, channels);
  for (auto _ : state) {
    auto m = ComputeMetrics(ClipView::Of(clip, kRate), ClipView::Of(clip, kRate));
    benchmark::DoNotOptimize(m->data());
  }
  state.SetItemsProcessed(state.iterations() * frames * channels);
}

// The B-spline's band solve, side by side: Eigen's SimplicialLDLT (natural ordering, dense
// column-major right-hand sides) against core/linalg/band_ldlt.h on row-major ones, as the fit uses
// them. Args: control points, channels (right-hand sides); p = 3.
std::vector<double> SpdBand(int64_t m, int w) {
  std::vector<double> band(static_cast<size_t>(m * (w + 1)), 0.1);
  for (int64_t j = 0; j < m; ++j) band[static_cast<size_t>(j * (w + 1))] = 2.0 * w + 1.0;
  return band;
}

void BM_BandSolveEigen(benchmark::State& state) {
  const int64_t m = state.range(0), k = state.range(1);
  const int w = 3;
  const std::vector<double> band = SpdBand(m, w);
  const FrameMatrix rhs = MocapLikeClip(m, k);
  for (auto _ : state) {
    std::vector<Eigen::Triplet<double>> entries;
    for (int64_t j = 0; j < m; ++j) {
      for (int d = 0; d <= w && j + d < m; ++d) {
        entries.emplace_back(static_cast<int>(j + d), static_cast<int>(j),
                             band[static_cast<size_t>(j * (w + 1) + d)]);
      }
    }
    Eigen::SparseMatrix<double> g(static_cast<int>(m), static_cast<int>(m));
    g.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>>
        solver(g);
    const Eigen::MatrixXd columns = rhs;    // Column-major, as Eigen's solve wants it.
    FrameMatrix x = solver.solve(columns);  // And back to the fit's row-major layout.
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * m * k);
}

void BM_BandSolveLdlt(benchmark::State& state) {
  const int64_t m = state.range(0), k = state.range(1);
  const int w = 3;
  const std::vector<double> band = SpdBand(m, w);
  const FrameMatrix rhs = MocapLikeClip(m, k);
  for (auto _ : state) {
    std::optional<BandLdlt> ldlt = BandLdlt::Factor(band, m, w, 0.0);
    FrameMatrix x = rhs;
    ldlt->Solve(x.data(), k);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(state.iterations() * m * k);
}

BENCHMARK(BM_BandSolveEigen)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 132}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BandSolveLdlt)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 132}})
    ->Unit(benchmark::kMicrosecond);

void SizesAndChannels(benchmark::internal::Benchmark* b) {
  for (int64_t channels : {1, 32, 132}) {
    for (int64_t samples : {1'000, 10'000, 100'000, 1'000'000, 10'000'000}) {
      if (samples / channels < 40) continue;
      b->Args({samples, channels, 0});
    }
  }
  for (int64_t samples : {100'000, 1'000'000, 10'000'000}) b->Args({samples, 132, 100});
}

BENCHMARK(BM_BSplineFitEvaluate)->Apply(SizesAndChannels)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Copy)->Apply(SizesAndChannels)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MovingAverage)
    ->ArgsProduct({{1'000'000, 10'000'000}, {3, 5}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Kalman)->ArgsProduct({{1'000'000, 10'000'000}, {0, 1}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Metrics)->Arg(10'000'000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace smoothd

BENCHMARK_MAIN();
