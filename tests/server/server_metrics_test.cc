// The server's Prometheus metrics (server/metrics.h), read back as a scrape reads them. Expected
// numbers: the calls made here, counted by hand; the histogram's buckets from the boundaries
// metrics.cc declares (cumulative, as the text format defines them); the process metrics from
// what the kernel says of this process (proc(5): /proc/self/statm, getrlimit, getrusage).
#include "server/metrics.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "gtest/gtest.h"
#include "smoothd_version.h"

namespace smoothd::server {
namespace {

const absl::Time kTestStarted = absl::Now();

// The value of the one sample named `series` (name{labels} exactly as serialized), or nullopt.
std::optional<double> Sample(const std::string& text, absl::string_view series) {
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    if (!absl::ConsumePrefix(&line, series) || !absl::ConsumePrefix(&line, " ")) continue;
    double value = 0;
    if (line == "+Inf") return INFINITY;
    if (absl::SimpleAtod(line, &value)) return value;
  }
  return std::nullopt;
}

double PageSize() { return static_cast<double>(::sysconf(_SC_PAGESIZE)); }

// Resident set size as /proc/self/statm's second field gives it, in bytes.
double StatmResidentBytes() {
  std::ifstream in("/proc/self/statm");
  double size = 0, resident = 0;
  in >> size >> resident;
  return resident * PageSize();
}

struct HttpResponse {
  int status = 0;
  std::vector<std::string> headers;  // "Name: value", as sent.
  std::string body;
};

// A blocking HTTP/1.0 GET of 127.0.0.1:<port><path>: the request a scraper sends, read until the
// server closes the connection (HTTP/1.0 has no keep-alive unless asked).
std::optional<HttpResponse> HttpGet(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return std::nullopt;
  timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string raw;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0) {
    const std::string request = absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1:", port,
                                             "\r\nAccept: text/plain\r\n\r\n");
    if (::send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[4096];
      for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) raw.append(buffer, n);
    }
  }
  ::close(fd);
  const size_t head_end = raw.find("\r\n\r\n");
  if (head_end == std::string::npos) return std::nullopt;
  HttpResponse response;
  std::vector<std::string> head = absl::StrSplit(raw.substr(0, head_end), "\r\n");
  // Status line: HTTP/1.x <code> <reason>.
  const std::vector<std::string> status_line = absl::StrSplit(head[0], ' ');
  if (status_line.size() < 2 || !absl::SimpleAtoi(status_line[1], &response.status)) {
    return std::nullopt;
  }
  response.headers.assign(head.begin() + 1, head.end());
  response.body = raw.substr(head_end + 4);
  return response;
}

TEST(ServerMetricsTest, CallsAreCountedByMethodAndCode) {
  ServerMetrics metrics;
  for (int i = 0; i < 3; ++i) {
    metrics.CallStarted("SmoothClip");
    metrics.CallEnded("SmoothClip", grpc::StatusCode::OK, absl::Milliseconds(5));
  }
  metrics.CallStarted("SmoothClip");
  metrics.CallEnded("SmoothClip", grpc::StatusCode::RESOURCE_EXHAUSTED, absl::Milliseconds(1));
  for (int i = 0; i < 2; ++i) {
    metrics.CallStarted("StreamFilter");
    metrics.CallEnded("StreamFilter", grpc::StatusCode::CANCELLED, absl::Seconds(3));
  }
  const std::string text = metrics.Text();
  EXPECT_EQ(Sample(text, "smoothd_calls_total{code=\"OK\",method=\"SmoothClip\"}"), 3) << text;
  EXPECT_EQ(Sample(text, "smoothd_calls_total{code=\"RESOURCE_EXHAUSTED\",method=\"SmoothClip\"}"),
            1);
  EXPECT_EQ(Sample(text, "smoothd_calls_total{code=\"CANCELLED\",method=\"StreamFilter\"}"), 2);
  // No call ended so, and none of GetCapabilities: no series rather than a made-up 0.
  EXPECT_EQ(Sample(text, "smoothd_calls_total{code=\"OK\",method=\"StreamFilter\"}"), std::nullopt);
  EXPECT_EQ(text.find("GetCapabilities"), std::string::npos);
  EXPECT_NE(text.find("# TYPE smoothd_calls_total counter\n"), std::string::npos);
}

TEST(ServerMetricsTest, LatenciesFallInTheirBuckets) {
  ServerMetrics metrics;
  for (absl::Duration latency : {absl::Milliseconds(2), absl::Milliseconds(40), absl::Seconds(7)}) {
    metrics.CallStarted("SmoothClip");
    metrics.CallEnded("SmoothClip", grpc::StatusCode::OK, latency);
  }
  const std::string text = metrics.Text();
  const std::string name = "smoothd_call_duration_seconds";
  auto bucket = [&](absl::string_view le) {
    return Sample(text, absl::StrCat(name, "_bucket{method=\"SmoothClip\",le=\"", le, "\"}"));
  };
  // Cumulative counts: 2 ms is <= 0.0025 and above, 40 ms <= 0.05 and above, 7 s <= 10 and above.
  const std::vector<std::pair<std::string, double>> expected = {
      {"0.001", 0}, {"0.0025", 1}, {"0.005", 1}, {"0.01", 1}, {"0.025", 1}, {"0.05", 2},
      {"0.1", 2},   {"0.25", 2},   {"0.5", 2},   {"1", 2},    {"2.5", 2},   {"5", 2},
      {"10", 3},    {"30", 3},     {"60", 3},    {"120", 3},  {"300", 3},   {"+Inf", 3}};
  for (const auto& [le, count] : expected)
    EXPECT_EQ(bucket(le), count) << "le=" << le << "\n" << text;
  EXPECT_EQ(Sample(text, name + "_count{method=\"SmoothClip\"}"), 3);
  const std::optional<double> sum = Sample(text, name + "_sum{method=\"SmoothClip\"}");
  ASSERT_TRUE(sum.has_value());
  EXPECT_NEAR(*sum, 0.002 + 0.040 + 7.0, 1e-12);
  EXPECT_NE(text.find("# TYPE smoothd_call_duration_seconds histogram\n"), std::string::npos);
}

TEST(ServerMetricsTest, InFlightGoesUpAtStartAndDownAtEnd) {
  ServerMetrics metrics;
  auto in_flight = [&](absl::string_view method) {
    return Sample(metrics.Text(), absl::StrCat("smoothd_calls_in_flight{method=\"", method, "\"}"));
  };
  metrics.CallStarted("SmoothClip");
  metrics.CallStarted("SmoothClip");
  metrics.CallStarted("StreamFilter");
  EXPECT_EQ(in_flight("SmoothClip"), 2);
  EXPECT_EQ(in_flight("StreamFilter"), 1);
  metrics.CallEnded("SmoothClip", grpc::StatusCode::OK, absl::Milliseconds(10));
  EXPECT_EQ(in_flight("SmoothClip"), 1);
  metrics.CallEnded("SmoothClip", grpc::StatusCode::INTERNAL, absl::Milliseconds(10));
  metrics.CallEnded("StreamFilter", grpc::StatusCode::OK, absl::Milliseconds(10));
  EXPECT_EQ(in_flight("SmoothClip"), 0);
  EXPECT_EQ(in_flight("StreamFilter"), 0);
}

TEST(ServerMetricsTest, CallsFromManyThreadsAreAllCounted) {
  ServerMetrics metrics;
  constexpr int kThreads = 4, kCallsEach = 2000;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&metrics] {
      for (int i = 0; i < kCallsEach; ++i) {
        metrics.CallStarted("StreamFilter");
        metrics.Smoothed("kalman", 10, 30);
        metrics.CallEnded("StreamFilter", grpc::StatusCode::OK, absl::Milliseconds(3));
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  const std::string text = metrics.Text();
  EXPECT_EQ(Sample(text, "smoothd_calls_total{code=\"OK\",method=\"StreamFilter\"}"),
            kThreads * kCallsEach);
  EXPECT_EQ(Sample(text, "smoothd_call_duration_seconds_count{method=\"StreamFilter\"}"),
            kThreads * kCallsEach);
  EXPECT_EQ(Sample(text, "smoothd_calls_in_flight{method=\"StreamFilter\"}"), 0);
  EXPECT_EQ(Sample(text, "smoothd_frames_total{filter=\"kalman\"}"), 10.0 * kThreads * kCallsEach);
}

TEST(ServerMetricsTest, SmoothedSumsFramesAndSamplesByFilter) {
  ServerMetrics metrics;
  metrics.Smoothed("bspline", 100, 300);
  metrics.Smoothed("bspline", 20, 60);
  metrics.Smoothed("kalman", 5, 10);
  // Beyond 2^32: a day of 120 Hz x 132 channels is 1.4e9 samples, a month of them 4e10.
  metrics.Smoothed("butterworth", int64_t{3} << 32, int64_t{99} << 32);
  const std::string text = metrics.Text();
  EXPECT_EQ(Sample(text, "smoothd_frames_total{filter=\"bspline\"}"), 120);
  EXPECT_EQ(Sample(text, "smoothd_samples_total{filter=\"bspline\"}"), 360);
  EXPECT_EQ(Sample(text, "smoothd_frames_total{filter=\"kalman\"}"), 5);
  EXPECT_EQ(Sample(text, "smoothd_samples_total{filter=\"kalman\"}"), 10);
  EXPECT_EQ(Sample(text, "smoothd_frames_total{filter=\"butterworth\"}"), 3.0 * 4294967296.0);
  EXPECT_EQ(Sample(text, "smoothd_samples_total{filter=\"butterworth\"}"), 99.0 * 4294967296.0);
}

TEST(ServerMetricsTest, RefusalsStartAtZeroForEveryReason) {
  ServerMetrics metrics;
  const std::string before = metrics.Text();
  for (const char* reason : {"memory", "concurrency", "draining", "unauthenticated"}) {
    EXPECT_EQ(Sample(before, absl::StrCat("smoothd_refusals_total{reason=\"", reason, "\"}")), 0)
        << reason << "\n"
        << before;
  }
  metrics.Refused("memory");
  metrics.Refused("memory");
  metrics.Refused("draining");
  const std::string after = metrics.Text();
  EXPECT_EQ(Sample(after, "smoothd_refusals_total{reason=\"memory\"}"), 2);
  EXPECT_EQ(Sample(after, "smoothd_refusals_total{reason=\"draining\"}"), 1);
  EXPECT_EQ(Sample(after, "smoothd_refusals_total{reason=\"concurrency\"}"), 0);
  EXPECT_EQ(Sample(after, "smoothd_refusals_total{reason=\"unauthenticated\"}"), 0);
}

TEST(ServerMetricsTest, MemoryGaugesHoldTheLastValuesSet) {
  ServerMetrics metrics;
  EXPECT_EQ(Sample(metrics.Text(), "smoothd_memory_reserved_bytes"), 0);
  EXPECT_EQ(Sample(metrics.Text(), "smoothd_memory_budget_bytes"), 0);
  // 12 GiB + 1 byte: exact, past int32, below 2^53.
  const int64_t budget = (int64_t{12} << 30) + 1;
  metrics.SetMemory(int64_t{300} << 20, budget);
  EXPECT_EQ(Sample(metrics.Text(), "smoothd_memory_reserved_bytes"), 300.0 * 1048576);
  EXPECT_EQ(Sample(metrics.Text(), "smoothd_memory_budget_bytes"), static_cast<double>(budget));
  metrics.SetMemory(0, budget);
  EXPECT_EQ(Sample(metrics.Text(), "smoothd_memory_reserved_bytes"), 0);
}

TEST(ServerMetricsTest, BuildInfoNamesTheVersion) {
  ServerMetrics metrics;
  EXPECT_EQ(
      Sample(metrics.Text(), absl::StrCat("smoothd_build_info{version=\"", SMOOTHD_VERSION, "\"}")),
      1);
}

TEST(ServerMetricsTest, ProcessMetricsAreThisProcesssOwn) {
  ServerMetrics metrics;
  const double rss_before = StatmResidentBytes();
  std::string text = metrics.Text();
  const double rss_after = StatmResidentBytes();
  const std::optional<double> rss = Sample(text, "process_resident_memory_bytes");
  ASSERT_TRUE(rss.has_value()) << text;
  EXPECT_GT(*rss, 0);
  // Read between the two statm readings; a serialization may touch a few pages more.
  EXPECT_GE(*rss, std::min(rss_before, rss_after) - 64 * PageSize());
  EXPECT_LE(*rss, std::max(rss_before, rss_after) + 64 * PageSize());
  EXPECT_GE(*Sample(text, "process_virtual_memory_bytes"), *rss);

  // Five more descriptors, exactly five more counted.
  const double fds = *Sample(text, "process_open_fds");
  EXPECT_GE(fds, 3);  // stdin, stdout, stderr.
  std::vector<int> extra;
  for (int i = 0; i < 5; ++i) extra.push_back(::dup(2));
  EXPECT_EQ(Sample(metrics.Text(), "process_open_fds"), fds + 5);
  for (int fd : extra) ::close(fd);
  EXPECT_EQ(Sample(metrics.Text(), "process_open_fds"), fds);

  rlimit limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &limit), 0);
  EXPECT_EQ(Sample(text, "process_max_fds"), static_cast<double>(limit.rlim_cur));

  // CPU time: burn about 0.1 s, then compare with getrusage; /proc counts in clock ticks
  // (1/100 s each for user and system), hence the tolerance.
  const std::clock_t burn_until = std::clock() + CLOCKS_PER_SEC / 10;
  volatile double sink = 0;
  while (std::clock() < burn_until) sink = sink + std::sqrt(sink + 1);
  text = metrics.Text();
  rusage usage{};
  ASSERT_EQ(::getrusage(RUSAGE_SELF, &usage), 0);
  const double rusage_cpu = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 +
                            usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6;
  const std::optional<double> cpu = Sample(text, "process_cpu_seconds_total");
  ASSERT_TRUE(cpu.has_value());
  EXPECT_GE(*cpu, 0.09);
  EXPECT_NEAR(*cpu, rusage_cpu, 0.05);
  EXPECT_NE(text.find("# TYPE process_cpu_seconds_total counter\n"), std::string::npos);

  // Started before this file's first static initializer ran, and not long before: the test binary
  // was just launched. Whole seconds (btime) plus ticks, so 2 s of slack each way.
  const std::optional<double> start = Sample(text, "process_start_time_seconds");
  ASSERT_TRUE(start.has_value());
  EXPECT_LE(*start, absl::ToUnixMicros(kTestStarted) * 1e-6 + 2);
  EXPECT_GE(*start, absl::ToUnixMicros(kTestStarted) * 1e-6 - 60);
}

TEST(ServerMetricsTest, ServeAnswersAScrapeInTheTextFormat) {
  ServerMetrics metrics;
  EXPECT_EQ(metrics.port(), 0);
  ASSERT_TRUE(metrics.Serve("127.0.0.1:0").ok());
  ASSERT_GT(metrics.port(), 0);
  metrics.CallStarted("SmoothClip");
  metrics.CallEnded("SmoothClip", grpc::StatusCode::OK, absl::Milliseconds(2));

  const std::optional<HttpResponse> response = HttpGet(metrics.port(), "/metrics");
  ASSERT_TRUE(response.has_value());
  EXPECT_EQ(response->status, 200);
  // The text exposition format's media type. prometheus-cpp 1.0.1 sends it without
  // "version=0.0.4"; Prometheus parses any text/plain as that format (model/textparse picks
  // OpenMetrics or protobuf only when asked for by name).
  std::vector<std::string> content_types;
  for (const std::string& header : response->headers) {
    if (absl::StartsWithIgnoreCase(header, "Content-Type:")) content_types.push_back(header);
  }
  EXPECT_EQ(content_types, std::vector<std::string>{"Content-Type: text/plain; charset=utf-8"});

  // Every line: a # HELP or # TYPE comment, or name{label="value",...} value.
  const std::regex sample_line(
      R"re(([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="([^"\\]|\\.)*",?)*\})? (\S+))re");
  const std::regex comment_line(R"re(# (HELP|TYPE) [a-zA-Z_:][a-zA-Z0-9_:]* .+)re");
  int samples = 0;
  for (absl::string_view line : absl::StrSplit(response->body, '\n', absl::SkipEmpty())) {
    const std::string text(line);
    if (text.front() == '#') {
      EXPECT_TRUE(std::regex_match(text, comment_line)) << text;
      continue;
    }
    std::smatch match;
    ASSERT_TRUE(std::regex_match(text, match, sample_line)) << text;
    const std::string value = match[5];
    double parsed = 0;
    EXPECT_TRUE(value == "+Inf" || value == "-Inf" || value == "NaN" ||
                absl::SimpleAtod(value, &parsed))
        << text;
    ++samples;
  }
  EXPECT_GT(samples, 20);
  EXPECT_EQ(Sample(response->body, "smoothd_calls_total{code=\"OK\",method=\"SmoothClip\"}"), 1);
  EXPECT_EQ(Sample(response->body, "smoothd_refusals_total{reason=\"memory\"}"), 0);
  EXPECT_TRUE(Sample(response->body, "process_resident_memory_bytes").has_value());

  // Serve is once: the second says where it already serves.
  const absl::Status again = metrics.Serve("127.0.0.1:0");
  EXPECT_EQ(again.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(again.message(), absl::StrCat("--metrics_listen = \"127.0.0.1:0\": already serving "
                                          "metrics on port ",
                                          metrics.port()));
}

TEST(ServerMetricsTest, ListenMustBeHostColonPort) {
  for (const char* listen :
       {"", "9090", "localhost", ":9090", "localhost:", "localhost:http", "localhost:65536",
        "localhost:-1", "localhost:9090s", "127.0.0.1:9090,127.0.0.1:9091", "local host:9090"}) {
    ServerMetrics metrics;
    const absl::Status status = metrics.Serve(listen);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << listen;
    EXPECT_EQ(status.message(),
              absl::StrCat("--metrics_listen = \"", listen, "\": expected host:port"));
    EXPECT_EQ(metrics.port(), 0);
  }
}

TEST(ServerMetricsTest, APortInUseIsUnavailable) {
  ServerMetrics first;
  ASSERT_TRUE(first.Serve("127.0.0.1:0").ok());
  const std::string taken = absl::StrCat("127.0.0.1:", first.port());
  ServerMetrics second;
  const absl::Status status = second.Serve(taken);
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable);
  // civetweb's own words for the reason: "cannot bind to <address>: 98 (Address already in use)".
  EXPECT_TRUE(absl::StartsWith(
      status.message(), absl::StrCat("--metrics_listen = \"", taken, "\": cannot listen there: ")))
      << status;
  EXPECT_TRUE(absl::StrContains(status.message(), "Address already in use")) << status;
  EXPECT_EQ(second.port(), 0);
  // The first still serves.
  const std::optional<HttpResponse> response = HttpGet(first.port(), "/metrics");
  ASSERT_TRUE(response.has_value());
  EXPECT_EQ(response->status, 200);
}

}  // namespace
}  // namespace smoothd::server
