// smoothctl demo: the paper's noisy-sine case (Section 3.1) through the server, as Tables 1-3.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "client/commands.h"
#include "client/connection.h"
#include "client/exit_codes.h"
#include "client/table.h"

namespace smoothd::client {
namespace {

// The paper's sine: 1 Hz over two periods, 1000 samples (500 Hz), uniform noise in
// [-0.1, 0.1]. mt19937_64 is specified bit for bit, and the uniform draw is done by hand, so
// every platform gets the same clip.
constexpr int kSamples = 1000;
constexpr double kRate = 500.0;
constexpr uint64_t kSeed = 20230101;

struct Row {
  std::string table, label, channel;
  v1::FilterSpec filter;
};

v1::FilterSpec MovingAverageSpec(int window, v1::WindowType type, v1::Convention convention) {
  v1::FilterSpec spec;
  spec.mutable_moving_average()->set_window(window);
  spec.mutable_moving_average()->set_type(type);
  spec.mutable_moving_average()->set_convention(convention);
  return spec;
}

std::vector<Row> Rows() {
  std::vector<Row> rows;
  for (auto [convention, name] :
       {std::pair{v1::CONVENTION_PAPER, "paper"}, std::pair{v1::CONVENTION_TEXTBOOK, "textbook"}}) {
    for (auto [type, window, label] : {std::tuple{v1::WINDOW_TYPE_TRAILING, 2, "asym. 2"},
                                       std::tuple{v1::WINDOW_TYPE_TRAILING, 3, "asym. 3"},
                                       std::tuple{v1::WINDOW_TYPE_CENTERED, 3, "sym. 3"},
                                       std::tuple{v1::WINDOW_TYPE_CENTERED, 5, "sym. 5"}}) {
      rows.push_back(
          {"1", absl::StrCat(label, " (", name, ")"),
           absl::StrCat("ma_", name, "_", window, type == v1::WINDOW_TYPE_TRAILING ? "t" : "c"),
           MovingAverageSpec(window, type, convention)});
    }
  }
  for (int m : {500, 200, 100, 50}) {
    v1::FilterSpec spec;
    spec.mutable_bspline()->set_control_points(m);
    rows.push_back({"2", absl::StrCat(m), absl::StrCat("bspline_", m), spec});
  }
  for (auto [convention, name] :
       {std::pair{v1::CONVENTION_PAPER, "paper"}, std::pair{v1::CONVENTION_TEXTBOOK, "textbook"}}) {
    for (double emea : {0.01, 0.02}) {
      v1::FilterSpec spec;
      spec.mutable_kalman()->set_measurement_error(emea);
      spec.mutable_kalman()->set_convention(convention);
      rows.push_back({"3", absl::StrCat("Emea = ", emea, " (", name, ")"),
                      absl::StrCat("kalman_", name, "_", emea), spec});
    }
  }
  return rows;
}

std::string F(double v) { return absl::StrFormat("%.2f", v); }

int Demo(const Command& cmd) {
  std::mt19937_64 rng(kSeed);
  std::vector<double> truth(kSamples), noisy(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1).
    truth[static_cast<size_t>(i)] = std::sin(2 * M_PI * i / kRate);
    noisy[static_cast<size_t>(i)] = truth[static_cast<size_t>(i)] - 0.1 + 0.2 * u;
  }

  // One call: the sine on as many channels as there are rows, each row's filter an override.
  const std::vector<Row> rows = Rows();
  v1::ClipHeader header;
  header.set_frame_rate(kRate);
  header.set_frame_count(kSamples);
  header.mutable_filter()->mutable_none();
  for (const Row& row : rows) {
    v1::Channel* channel = header.add_channels();
    channel->set_name(row.channel);
    channel->set_kind(v1::CHANNEL_KIND_OTHER);
    v1::ChannelOverride* o = header.add_overrides();
    o->add_channels(row.channel);
    *o->mutable_filter() = row.filter;
  }
  const size_t width = rows.size();
  std::vector<double> samples(kSamples * width);
  for (size_t f = 0; f < kSamples; ++f) {
    for (size_t c = 0; c < width; ++c) samples[f * width + c] = noisy[f];
  }
  const std::string& address = cmd.connection.address;
  absl::StatusOr<ClipResult> result = SmoothClip(cmd.connection, header, samples, cmd.timeout);
  if (!result.ok()) return cmd.ServerError(result.status());

  std::printf(
      "The paper's noisy sine (1 Hz, 1000 samples at %.0f Hz, noise U[-0.1, 0.1], seed %llu),"
      " smoothed by smoothd at %s.\n"
      "RMS to truth: the error against the noise-free sine (the paper's figures show it).\n",
      kRate, static_cast<unsigned long long>(kSeed), address.c_str());
  const char* titles[] = {"Table 1. Moving average", "Table 2. B-spline, p = 3",
                          "Table 3. Kalman filter"};
  const char* first_column[] = {"window", "control points", "measurement error"};
  for (int t = 0; t < 3; ++t) {
    TextTable table({first_column[t], "SM10", "SM20", "SM11", "SM21", "%SM1", "%SM2",
                     "RMS to truth", "review"});
    for (size_t c = 0; c < width; ++c) {
      if (rows[c].table != absl::StrCat(t + 1)) continue;
      const v1::ChannelMetrics& m = result->summary.results(static_cast<int>(c)).metrics();
      double sq = 0;
      for (size_t f = 0; f < kSamples; ++f) {
        const double e = result->samples[f * width + c] - truth[f];
        sq += e * e;
      }
      table.AddRow({rows[c].label, F(m.sm1_before()), F(m.sm2_before()), F(m.sm1_after()),
                    F(m.sm2_after()), F(m.pct_sm1()), F(m.pct_sm2()),
                    absl::StrFormat("%.4f", std::sqrt(sq / kSamples)),
                    m.needs_review() ? "yes" : ""});
    }
    std::printf("\n%s\n%s", titles[t], table.Render().c_str());
  }
  return kExitOk;
}

}  // namespace

Subcommand DemoSubcommand() {
  Subcommand s;
  s.name = "demo";
  s.summary = "The paper's noisy-sine case through the server (Tables 1-3).";
  s.usage =
      "Usage: smoothctl demo [flags]\n\n"
      "The paper's noisy-sine case (Section 3.1: 1000 samples of a 1 Hz sine over two\n"
      "periods, uniform noise in [-0.1, 0.1], fixed seed) smoothed by the server with\n"
      "every method of Tables 1-3, printed as those tables.\n";
  s.run = Demo;
  return s;
}

}  // namespace smoothd::client
