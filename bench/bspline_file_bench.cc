// The smoothd side of bench/compare_scipy.py: reads a raw clip, fits the least-squares B-spline
// (FitBSpline) and evaluates it at every frame (EvaluateFrames) --repeat times, prints the
// median time of fit + evaluate (file I/O excluded) and the peak RSS as one JSON object on
// stdout, and writes the last run's smoothed clip for the script to compare with scipy's.
// Each run is timed twice: wall clock, and this process's CPU time (user + system, so page
// faults count), which on a shared machine leaves out the time other processes held the core.
//
//   bspline_file_bench IN.raw OUT.raw [--repeat=R] [--control-points=M] [--degree=P]
//
// Raw clip format (the script writes and reads the same one), native little-endian:
//   int64 frames, int64 channels, float64 frame rate (Hz): a 24-byte header, then
//   frames x channels float64, frame-major (sample (f, c) at f * channels + c), as
//   core/signal/clip.h.
// Defaults: degree 3, control points max(degree + 1, frames / 10), as bench/core_bench.cc.
// Knots and times follow core/spline/bspline_basis.h: t_f = f / rate, T = (frames - 1) / rate,
// knots np.r_[[0] * p, np.linspace(0, T, m - p + 1), [T] * p].
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_format.h"
#include "core/signal/clip.h"
#include "core/spline/bspline_fit.h"

namespace smoothd {
namespace {

struct RawClip {
  int64_t frames = 0;
  int64_t channels = 0;
  double frame_rate = 0.0;
  std::vector<double> samples;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

absl::StatusOr<RawClip> ReadRawClip(const std::string& path) {
  File file(std::fopen(path.c_str(), "rb"));
  if (!file)
    return absl::NotFoundError(absl::StrFormat("%s: cannot open: %s", path, std::strerror(errno)));
  RawClip clip;
  if (std::fread(&clip.frames, sizeof(int64_t), 1, file.get()) != 1 ||
      std::fread(&clip.channels, sizeof(int64_t), 1, file.get()) != 1 ||
      std::fread(&clip.frame_rate, sizeof(double), 1, file.get()) != 1) {
    return absl::DataLossError(absl::StrFormat("%s: shorter than the 24-byte header", path));
  }
  // The same bounds as the core's: a corrupt header is reported, not allocated.
  if (absl::Status s = ValidateClipShape(clip.frames, clip.channels, clip.frame_rate); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrFormat("%s: header: %s", path, s.message()));
  }
  if (clip.frames > (int64_t{1} << 40) / clip.channels) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s: header: %d frames x %d channels is too large", path, clip.frames, clip.channels));
  }
  const size_t count = static_cast<size_t>(clip.frames * clip.channels);
  clip.samples.resize(count);
  if (std::fread(clip.samples.data(), sizeof(double), count, file.get()) != count) {
    return absl::DataLossError(absl::StrFormat("%s: fewer than the header's %d x %d samples", path,
                                               clip.frames, clip.channels));
  }
  return clip;
}

absl::Status WriteRawClip(const std::string& path, const FrameMatrix& out, double frame_rate) {
  File file(std::fopen(path.c_str(), "wb"));
  if (!file)
    return absl::NotFoundError(
        absl::StrFormat("%s: cannot create: %s", path, std::strerror(errno)));
  const int64_t header[2] = {out.rows(), out.cols()};
  const size_t count = static_cast<size_t>(out.size());
  if (std::fwrite(header, sizeof(int64_t), 2, file.get()) != 2 ||
      std::fwrite(&frame_rate, sizeof(double), 1, file.get()) != 1 ||
      std::fwrite(out.data(), sizeof(double), count, file.get()) != count ||
      std::fflush(file.get()) != 0) {
    return absl::DataLossError(absl::StrFormat("%s: write failed: %s", path, std::strerror(errno)));
  }
  return absl::OkStatus();
}

// Peak resident set of this process so far: VmHWM of /proc/self/status (Linux). Not
// getrusage's ru_maxrss, which execve carries over from the parent (a Python driver's tens of MB
// would be reported as ours); that is only the fallback where /proc is missing.
int64_t PeakRssBytes() {
  if (File status{std::fopen("/proc/self/status", "r")}) {
    char line[256];
    long long kib = 0;
    while (std::fgets(line, sizeof(line), status.get()) != nullptr) {
      if (std::sscanf(line, "VmHWM: %lld kB", &kib) == 1) return static_cast<int64_t>(kib) * 1024;
    }
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<int64_t>(usage.ru_maxrss) * 1024;  // KiB on Linux.
}

double CpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

std::string JsonList(const std::vector<double>& v) {
  std::string out = "[";
  for (size_t i = 0; i < v.size(); ++i) absl::StrAppendFormat(&out, "%s%.6f", i ? ", " : "", v[i]);
  return out + "]";
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Parses "--name=value" as a positive integer into *out; false if `arg` is not that flag.
bool IntFlag(std::string_view arg, std::string_view name, int64_t* out, bool* bad) {
  if (!arg.starts_with(name) || arg.size() <= name.size() || arg[name.size()] != '=') return false;
  const std::string value(arg.substr(name.size() + 1));
  char* end = nullptr;
  const long long v = std::strtoll(value.c_str(), &end, 10);
  if (end == value.c_str() || *end != '\0' || v < 1) *bad = true;
  *out = v;
  return true;
}

int Usage(const char* message) {
  std::fprintf(stderr,
               "%s\nusage: bspline_file_bench IN.raw OUT.raw [--repeat=R] [--control-points=M] "
               "[--degree=P]\n",
               message);
  return 2;
}

int Run(int argc, char** argv) {
  std::vector<std::string> paths;
  int64_t repeat = 1, control_points = 0, degree = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    bool bad = false;
    if (IntFlag(arg, "--repeat", &repeat, &bad) ||
        IntFlag(arg, "--control-points", &control_points, &bad) ||
        IntFlag(arg, "--degree", &degree, &bad)) {
      if (bad) return Usage(absl::StrFormat("%s: expected a positive integer", arg).c_str());
    } else if (arg.starts_with("--")) {
      return Usage(absl::StrFormat("unknown flag %s", arg).c_str());
    } else {
      paths.emplace_back(arg);
    }
  }
  if (paths.size() != 2) return Usage("expected IN.raw and OUT.raw");

  absl::StatusOr<RawClip> clip = ReadRawClip(paths[0]);
  if (!clip.ok()) {
    std::fprintf(stderr, "bspline_file_bench: %s\n", std::string(clip.status().message()).c_str());
    return 1;
  }
  if (degree > kMaxBSplineDegree) {
    return Usage(absl::StrFormat("--degree=%d: at most %d", degree, kMaxBSplineDegree).c_str());
  }
  BSplineParams params;
  params.degree = static_cast<int>(degree);
  params.control_points =
      control_points > 0 ? control_points : std::max<int64_t>(params.degree + 1, clip->frames / 10);
  const ClipView view{absl::MakeConstSpan(clip->samples), clip->frames, clip->channels,
                      clip->frame_rate};

  using Clock = std::chrono::steady_clock;
  std::vector<double> total_ms, fit_ms, evaluate_ms, cpu_ms;
  FrameMatrix out;
  for (int64_t r = 0; r < repeat; ++r) {
    out = FrameMatrix();  // Each run allocates its output, as scipy's does: no reuse.
    const double cpu_start = CpuMs();
    const Clock::time_point start = Clock::now();
    absl::StatusOr<BSplineFit> fit = FitBSpline(view, params);
    if (!fit.ok()) {
      std::fprintf(stderr, "bspline_file_bench: %s\n", std::string(fit.status().message()).c_str());
      return 1;
    }
    const Clock::time_point fitted = Clock::now();
    out = fit->curve.EvaluateFrames(0, clip->frames, clip->frame_rate);
    const Clock::time_point done = Clock::now();
    cpu_ms.push_back(CpuMs() - cpu_start);
    fit_ms.push_back(std::chrono::duration<double, std::milli>(fitted - start).count());
    evaluate_ms.push_back(std::chrono::duration<double, std::milli>(done - fitted).count());
    total_ms.push_back(std::chrono::duration<double, std::milli>(done - start).count());
  }
  const int64_t peak_rss = PeakRssBytes();  // Before writing: stdio buffers are not the core's.
  if (absl::Status s = WriteRawClip(paths[1], out, clip->frame_rate); !s.ok()) {
    std::fprintf(stderr, "bspline_file_bench: %s\n", std::string(s.message()).c_str());
    return 1;
  }

  const int64_t samples = clip->frames * clip->channels;
  const double median_ms = Median(total_ms);
  absl::PrintF(
      "{\"frames\": %d, \"channels\": %d, \"samples\": %d, \"frame_rate\": %.17g, "
      "\"degree\": %d, \"control_points\": %d, \"repeat\": %d, \"median_ms\": %.6f, "
      "\"min_ms\": %.6f, \"fit_median_ms\": %.6f, \"evaluate_median_ms\": %.6f, "
      "\"cpu_median_ms\": %.6f, \"ns_per_sample\": %.4f, \"peak_rss_bytes\": %d, "
      "\"input_bytes\": %d, \"output_bytes\": %d, \"times_ms\": %s, \"cpu_times_ms\": %s}\n",
      clip->frames, clip->channels, samples, clip->frame_rate, params.degree, params.control_points,
      repeat, median_ms, *std::min_element(total_ms.begin(), total_ms.end()), Median(fit_ms),
      Median(evaluate_ms), Median(cpu_ms), median_ms * 1e6 / static_cast<double>(samples), peak_rss,
      samples * 8, static_cast<int64_t>(out.size()) * 8, JsonList(total_ms), JsonList(cpu_ms));
  return 0;
}

}  // namespace
}  // namespace smoothd

int main(int argc, char** argv) { return smoothd::Run(argc, argv); }
