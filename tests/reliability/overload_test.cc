// Issue 15's promise, judged from outside: a smoothd under a small memory budget that is sent
// more large clips and streams at once than fit sheds the excess instead of growing until it
// is killed. The process lives and answers health; every call is either answered exactly
// (every sample checked) or refused RESOURCE_EXHAUSTED with a google.rpc.RetryInfo before any
// of it was answered, and nothing else; some of each happen; VmRSS stays under the budget plus
// a stated slack; under a hard limit (an address-space rlimit, a memory cgroup) the same load
// does not kill it; and smoothctl batch, retrying on the hint, gets a whole library through it.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/filters/moving_average.h"
#include "google/protobuf/struct.pb.h"
#include "google/protobuf/util/json_util.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/memory_limits.h"
#include "tests/reliability/overload_clips.h"
#include "tests/reliability/smoothd_child.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int64_t kKiB = 1024;
constexpr int64_t kMiB = 1024 * kKiB;

// The budget under test, what the calls reserve from (gRPC's transport buffers of them
// included). --memory_wait is left at its default, 2 s.
constexpr int64_t kBudgetBytes = 256 * kMiB;
constexpr const char* kBudgetFlag = "--memory_budget=256Mi";
constexpr double kMemoryWaitSeconds = 2.0;

// The load: 8 distinct clips of 60,000 frames x 100 channels (48 MB of samples each; buffered
// with its output, about 100 MB: two fill the calls' share) sent by 2 calls each at once, over
// 4 connections: 16 SmoothClip calls asking for over 1 GB; issue 15 measured 1.89 GB of VmRSS
// for this load on a server without a budget. Beside them, Kalman streams of 132 channels at
// 120 Hz: 2 open before the clips, 4 more opened while they run.
constexpr ClipShape kLargeClip{60'000, 100, 120.0};
constexpr int kCallsPerClip = 2;
constexpr int kConnections = 4;
constexpr int kStreamsBefore = 2;
constexpr int kStreamsDuring = 4;
constexpr auto kStreamStagger = 250ms;
// Bounds, far above what a call takes here (the whole load runs in 5-10 s), that only keep a
// stalled call from holding the test.
constexpr auto kCallDeadline = 30s;
constexpr auto kStreamDeadline = 40s;

// What VmRSS may show beyond the budget (the bound is baseline + budget + kUnaccountedBytes):
// - the baseline is the server's own VmRSS measured idle before the load (the binary, its
//   libraries, gRPC's threads and pools: 17 MiB here): the budget is what calls add, not what
//   an idle process holds;
// - the budget itself already holds gRPC's buffers of the calls (their windows and responses
//   are reserved), so no more is added for them;
// - kUnaccountedBytes is what the calls hold that no reservation can count: the stacks their
//   threads touch (one thread a call, up to 22 here, each well under 512 KiB: ~11 MiB), and
//   malloc's free lists between one call's free and the next's allocation (~16 MiB for the
//   1 MiB messages and the fits' scratch).
// The server runs with glibc's malloc as deployed (not kPinnedMallocEnvironment): what its
// arenas keep after a call is resident, and counts against a cgroup's limit as much as what
// the call held. The peak is the larger of the samples taken every 20 ms and the kernel's own
// high-water mark (VmHWM), which a peak between two samples does not escape.
constexpr int64_t kUnaccountedBytes = 32 * kMiB;

// The address space an idle server maps is measured; under load it maps more that holds
// nothing: 8 MiB of stack reserved a thread (22 calls), and glibc's malloc arenas, 64 MiB of
// address space reserved each, one a thread up to 8 a core. The arenas are capped for this
// test (glibc.malloc.arena_max=4) so that the slack does not grow with the machine's cores:
// 4 x 64 MiB, 32 threads' stacks (the 22 calls' and gRPC's own) x 8 MiB, plus
// kUnaccountedBytes. Measured here: VmPeak 605 MiB for an idle VmSize of 316 MiB.
constexpr int kArenaMax = 4;
constexpr int64_t kAddressSpaceSlack = kArenaMax * 64 * kMiB + 32 * 8 * kMiB + kUnaccountedBytes;
// A memory cgroup also charges the kernel's memory for the process: its sockets' buffers
// (4 connections plus the streams', at most a few MiB each while the clips flow), page tables.
constexpr int64_t kCgroupKernelSlack = 32 * kMiB;

// ---------------------------------------------------------------------------------------------
// The clips and their answers

struct LargeClip {
  ClipKind kind;
  uint32_t seed;
  std::vector<v1::SmoothClipRequest> requests;
  std::vector<double> expected;  // The exact answer, frames x channels.
};

std::vector<double> CenteredMovingAverage(const std::vector<double>& samples) {
  MovingAverageParams params;
  params.window = kMovingAverageWindow;
  params.type = MovingAverageWindow::kCentered;
  ClipView view{absl::MakeConstSpan(samples), kLargeClip.frames, kLargeClip.channels,
                kLargeClip.frame_rate};
  absl::StatusOr<FrameMatrix> out = FilterMovingAverage(view, params);
  if (!out.ok()) return {};
  return std::vector<double>(out->data(), out->data() + out->size());
}

std::string Describe(const ClipCall& call) {
  return absl::StrFormat(
      "%s \"%s\" (retry hint %s); %d frames back, in order %d, summary %d (%d frames, %d "
      "channels), %d samples differ%s",
      CodeName(call.status.error_code()), call.status.error_message().substr(0, 200),
      RetryDelaySeconds(call.status).has_value()
          ? absl::StrFormat("%.3f s", *RetryDelaySeconds(call.status))
          : "none",
      call.frames_back, call.in_order, call.summary, call.summary_frames, call.summary_channels,
      call.mismatches, call.first_mismatch.empty() ? "" : " (first: " + call.first_mismatch + ")");
}

// Two clips of each kind, built once for this binary's tests. The expected answers: `none`
// returns its input unchanged (the contract), the moving average is core's, computed here on
// the same samples (the server runs that code: same bits), and a B-spline fit is what a
// server at its default budget (70 % of the machine's memory, far above one clip), sent the
// same clip alone, answered (the result depends on neither the chunking nor the load). nullptr,
// with the reason as a failure, when that server failed or disagreed with a computed answer.
const std::vector<LargeClip>* LargeClips() {
  static const std::vector<LargeClip>* const clips = []() -> std::vector<LargeClip>* {
    auto built = std::make_unique<std::vector<LargeClip>>();
    uint32_t seed = 1;
    for (ClipKind kind : {ClipKind::kBSplineDeclared, ClipKind::kBSplineBuffered,
                          ClipKind::kMovingAverage, ClipKind::kNone}) {
      for (int copy = 0; copy < 2; ++copy, ++seed) {
        std::vector<double> samples = MarkerSignal(kLargeClip, seed);
        LargeClip clip{kind, seed, SmoothClipRequests(kind, kLargeClip, samples), {}};
        if (kind == ClipKind::kMovingAverage) clip.expected = CenteredMovingAverage(samples);
        if (kind == ClipKind::kNone) clip.expected = std::move(samples);
        built->push_back(std::move(clip));
      }
    }
    std::unique_ptr<SmoothdChild> reference = SmoothdChild::Start();
    if (reference == nullptr) return nullptr;
    auto stub = v1::Smoothd::NewStub(reference->NewChannel());
    // Each clip alone on it: a B-spline's answer is taken from it; the others' computed
    // answers are checked against it first, so that under load a difference means the load.
    for (LargeClip& clip : *built) {
      const bool computed = !clip.expected.empty();
      if (!computed) {
        clip.expected.reserve(static_cast<size_t>(kLargeClip.frames * kLargeClip.channels));
      }
      const ClipCall call =
          CallSmoothClip(*stub, clip.requests, kLargeClip, kCallDeadline,
                         computed ? &clip.expected : nullptr, computed ? nullptr : &clip.expected);
      if (!call.status.ok() || !call.in_order || call.frames_back != kLargeClip.frames ||
          !call.summary || call.mismatches != 0 ||
          clip.expected.size() != static_cast<size_t>(kLargeClip.frames * kLargeClip.channels)) {
        ADD_FAILURE() << "the reference server, sent " << KindName(clip.kind) << " seed "
                      << clip.seed << " alone, answered: " << Describe(call);
        return nullptr;
      }
    }
    return built.release();
  }();
  return clips;
}

// ---------------------------------------------------------------------------------------------
// The load

struct OverloadRun {
  std::vector<const LargeClip*> clip_of_call;
  std::vector<ClipCall> calls;
  std::vector<StreamOutcome> streams;
  std::vector<RssSampler::Sample> rss;
  int64_t baseline_rss_kb = 0;
  double seconds = 0;
};

// The server's VmRSS at rest: the median of 10 samples 20 ms apart.
int64_t IdleRssKb(const SmoothdChild& server) {
  RssSampler sampler(server.pid(), 20ms);
  std::this_thread::sleep_for(200ms);
  sampler.Stop();
  return MedianRssKb(sampler.samples(), 0.0, 1e9);
}

// Every call of every clip at once, and the streams, with VmRSS sampled every 20 ms; returns
// once every call has ended (each is bounded by kCallDeadline).
OverloadRun RunOverload(const SmoothdChild& server, const std::vector<LargeClip>& clips) {
  OverloadRun run;
  run.baseline_rss_kb = IdleRssKb(server);
  std::vector<std::unique_ptr<v1::Smoothd::Stub>> stubs;
  for (int i = 0; i < kConnections; ++i) {
    std::shared_ptr<grpc::Channel> channel = server.NewChannel(i);
    EXPECT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() + 10s))
        << "connection " << i;
    stubs.push_back(v1::Smoothd::NewStub(channel));
  }
  for (int k = 0; k < kCallsPerClip; ++k) {
    for (const LargeClip& clip : clips) run.clip_of_call.push_back(&clip);
  }
  run.calls.resize(run.clip_of_call.size());
  run.streams.resize(kStreamsBefore + kStreamsDuring);

  const Clock::time_point start = Clock::now();
  RssSampler sampler(server.pid(), 20ms);
  std::atomic<bool> stop_streams{false};
  std::vector<std::thread> streams;
  auto open_stream = [&](int i) {
    streams.emplace_back([&, i] {
      StreamLoad load;
      load.seed = static_cast<uint32_t>(1000 + i);
      load.deadline = kStreamDeadline;
      run.streams[static_cast<size_t>(i)] =
          RunKalmanStream(*stubs[static_cast<size_t>(i % kConnections)], load, stop_streams);
    });
  };
  for (int i = 0; i < kStreamsBefore; ++i) open_stream(i);
  std::vector<std::thread> calls;
  for (size_t i = 0; i < run.calls.size(); ++i) {
    calls.emplace_back([&, i] {
      const LargeClip& clip = *run.clip_of_call[i];
      run.calls[i] = CallSmoothClip(*stubs[i % kConnections], clip.requests, kLargeClip,
                                    kCallDeadline, &clip.expected);
    });
  }
  for (int i = kStreamsBefore; i < kStreamsBefore + kStreamsDuring; ++i) {
    std::this_thread::sleep_for(kStreamStagger);
    open_stream(i);
  }
  for (std::thread& t : calls) t.join();
  stop_streams.store(true);
  for (std::thread& t : streams) t.join();
  sampler.Stop();
  run.rss = sampler.samples();
  run.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return run;
}

bool StreamRefusedWithRetryInfo(const StreamOutcome& s) {
  return s.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
         RetryDelaySeconds(s.status).has_value() && s.answered == 0 && s.wrong == 0 && !s.summary;
}

// The server is alive and SERVING, and its capabilities report the budget (with nothing left
// reserved once the calls have ended: a reservation not given back would shrink the budget for
// good).
void ExpectAliveAndBudgetReported(SmoothdChild& server) {
  ASSERT_FALSE(server.process().exited()) << "the server died; its last lines:\n" << server.Tail();
  ASSERT_GT(server.RssKb(), 0);
  auto channel = server.NewChannel(100);
  grpc::health::v1::HealthCheckResponse health;
  {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 5s);
    const grpc::Status status =
        grpc::health::v1::Health::NewStub(channel)->Check(&context, {}, &health);
    ASSERT_TRUE(status.ok()) << CodeName(status.error_code()) << " " << status.error_message();
  }
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  auto stub = v1::Smoothd::NewStub(channel);
  v1::Capabilities capabilities;
  const Clock::time_point give_up = Clock::now() + 5s;
  do {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 5s);
    const grpc::Status status = stub->GetCapabilities(&context, {}, &capabilities);
    ASSERT_TRUE(status.ok()) << CodeName(status.error_code()) << " " << status.error_message();
    if (capabilities.limits().memory_reserved_bytes() == 0) break;
    std::this_thread::sleep_for(50ms);
  } while (Clock::now() < give_up);
  EXPECT_EQ(capabilities.limits().memory_budget_bytes(), kBudgetBytes);
  EXPECT_EQ(capabilities.limits().memory_wait_seconds(), kMemoryWaitSeconds);
  EXPECT_EQ(capabilities.limits().memory_reserved_bytes(), 0)
      << "still reserved 5 s after every call ended";
}

// What every run under the budget must show, whatever limit is around the server. The peak
// VmRSS must stay within `rss_bound_kb`.
void ExpectShedInsteadOfDying(SmoothdChild& server, const OverloadRun& run, int64_t rss_bound_kb,
                              const std::string& under) {
  int exact = 0, refused = 0;
  std::map<std::string, int> exact_by_kind;  // For the report: which kinds got through.
  std::set<double> hints;
  for (size_t i = 0; i < run.calls.size(); ++i) {
    const ClipCall& call = run.calls[i];
    const LargeClip& clip = *run.clip_of_call[i];
    if (call.Exact(kLargeClip)) {
      ++exact;
      ++exact_by_kind[KindName(clip.kind)];
    } else if (call.RefusedWithRetryInfo()) {
      ++refused;
      hints.insert(*RetryDelaySeconds(call.status));
    } else {
      ADD_FAILURE() << "call " << i << ", " << KindName(clip.kind) << " seed " << clip.seed
                    << ": neither exact nor refused with a RetryInfo: " << Describe(call);
    }
  }
  int streams_complete = 0, streams_refused = 0;
  for (size_t i = 0; i < run.streams.size(); ++i) {
    const StreamOutcome& s = run.streams[i];
    if (s.Complete()) {
      ++streams_complete;
    } else if (StreamRefusedWithRetryInfo(s)) {
      ++streams_refused;
    } else {
      ADD_FAILURE() << "stream " << i << ": neither complete nor refused with a RetryInfo: "
                    << CodeName(s.status.error_code()) << " \"" << s.status.error_message()
                    << "\"; sent " << s.sent << ", answered " << s.answered << ", wrong " << s.wrong
                    << " (" << s.first_wrong << "), summary " << s.summary;
    }
  }
  EXPECT_GE(refused, 1) << "no call was refused: the budget was not tested";
  EXPECT_GE(exact, 1) << "no call completed";

  int64_t peak_kb = 0;
  for (const RssSampler::Sample& s : run.rss) peak_kb = std::max(peak_kb, s.rss_kb);
  const int64_t hwm_kb = ReadProcStatusKb(server.pid(), "VmHWM");
  EXPECT_LE(std::max(peak_kb, hwm_kb), rss_bound_kb)
      << "VmRSS peaked at " << peak_kb / 1024 << " MiB sampled, " << hwm_kb / 1024
      << " MiB VmHWM; bound " << rss_bound_kb / 1024 << " MiB (idle " << run.baseline_rss_kb / 1024
      << " MiB)";

  ExpectAliveAndBudgetReported(server);
  // The server's side: every call it logged ended OK or RESOURCE_EXHAUSTED.
  const size_t calls = run.calls.size() + run.streams.size();
  for (const RpcLine& line : server.RpcLinesOnceThereAre(calls, 10s)) {
    EXPECT_TRUE(line.status == "OK" || line.status == "RESOURCE_EXHAUSTED")
        << line.method << " logged " << line.status << ": " << line.message;
  }
  std::string kinds, hinted;
  for (const auto& [kind, n] : exact_by_kind)
    absl::StrAppend(&kinds, kinds.empty() ? "" : ", ", kind, " ", n);
  for (double hint : hints) absl::StrAppend(&hinted, hinted.empty() ? "" : ", ", hint, " s");
  std::printf(
      "%s: %.1f s: %zu clip calls: %d exact (%s), %d refused (retry hints %s); %zu streams: %d "
      "complete, %d refused; VmRSS idle %lld MiB, peak %lld MiB sampled (%zu samples), VmHWM "
      "%lld MiB, bound %lld MiB; VmPeak %lld MiB\n",
      under.c_str(), run.seconds, run.calls.size(), exact, kinds.c_str(), refused, hinted.c_str(),
      run.streams.size(), streams_complete, streams_refused,
      static_cast<long long>(run.baseline_rss_kb / 1024), static_cast<long long>(peak_kb / 1024),
      run.rss.size(), static_cast<long long>(hwm_kb / 1024),
      static_cast<long long>(rss_bound_kb / 1024),
      static_cast<long long>(ReadProcStatusKb(server.pid(), "VmPeak") / 1024));
}

int64_t RssBoundKb(int64_t baseline_kb) {
  return baseline_kb + (kBudgetBytes + kUnaccountedBytes) / kKiB;
}

// What an idle server with the budget maps and holds, from a start of its own.
struct IdleFootprint {
  int64_t rss_kb = -1;
  int64_t vm_kb = -1;
};
IdleFootprint MeasureIdle(const std::vector<std::string>& environment) {
  IdleFootprint idle;
  std::unique_ptr<SmoothdChild> probe = SmoothdChild::Start({kBudgetFlag}, environment);
  if (probe == nullptr) return idle;
  idle.rss_kb = IdleRssKb(*probe);
  idle.vm_kb = ReadProcStatusKb(probe->pid(), "VmSize");
  return idle;
}

// ---------------------------------------------------------------------------------------------
// The tests

TEST(OverloadTest, UnderASmallBudgetEachCallIsExactOrRefusedWithRetryInfoAndRssStaysBounded) {
  const std::vector<LargeClip>* clips = LargeClips();
  ASSERT_NE(clips, nullptr);
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({kBudgetFlag});
  ASSERT_NE(server, nullptr);
  const OverloadRun run = RunOverload(*server, *clips);
  ExpectShedInsteadOfDying(*server, run, RssBoundKb(run.baseline_rss_kb), "budget 256Mi");
}

TEST(OverloadTest, UnderAnAddressSpaceLimitTheSameLoadDoesNotKillIt) {
  const std::vector<LargeClip>* clips = LargeClips();
  ASSERT_NE(clips, nullptr);
  const std::vector<std::string> arenas = {
      absl::StrCat("GLIBC_TUNABLES=glibc.malloc.arena_max=", kArenaMax)};
  const IdleFootprint idle = MeasureIdle(arenas);
  ASSERT_GT(idle.vm_kb, 0);
  const int64_t limit = idle.vm_kb * kKiB + kBudgetBytes + kAddressSpaceSlack;
  std::vector<std::string> environment = arenas;
  for (std::string& word : AddressSpaceLimitPrefix(limit)) environment.push_back(word);
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({kBudgetFlag}, environment);
  ASSERT_NE(server, nullptr);
  const OverloadRun run = RunOverload(*server, *clips);
  ExpectShedInsteadOfDying(*server, run, RssBoundKb(run.baseline_rss_kb),
                           absl::StrFormat("budget 256Mi, prlimit --as=%d MiB (idle VmSize %d MiB)",
                                           limit / kMiB, idle.vm_kb / 1024));
}

TEST(OverloadTest, InAMemoryCgroupTheSameLoadDoesNotKillIt) {
  const std::vector<LargeClip>* clips = LargeClips();
  ASSERT_NE(clips, nullptr);
  const IdleFootprint idle = MeasureIdle({});
  ASSERT_GT(idle.rss_kb, 0);
  const int64_t limit = RssBoundKb(idle.rss_kb) * kKiB + kCgroupKernelSlack;
  absl::StatusOr<std::unique_ptr<MemoryCgroup>> group =
      MemoryCgroup::Create(absl::StrCat("smoothd-overload-test-", getpid()), limit);
  if (!group.ok()) {
    GTEST_SKIP() << "no memory cgroup to put the server in (" << group.status().message()
                 << "); the address-space limit's test still runs";
  }
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({kBudgetFlag}, (*group)->JoinPrefix());
  ASSERT_NE(server, nullptr);
  const OverloadRun run = RunOverload(*server, *clips);
  EXPECT_EQ((*group)->oom_kills(), 0);
  ExpectShedInsteadOfDying(
      *server, run, RssBoundKb(run.baseline_rss_kb),
      absl::StrFormat("budget 256Mi, cgroup limit %d MiB (max usage %d MiB, limit hit %d times)",
                      limit / kMiB, (*group)->max_usage_bytes() / kMiB, (*group)->failcnt()));
}

// ---------------------------------------------------------------------------------------------
// smoothctl batch

std::string SmoothctlBinary() {
#ifdef SMOOTHCTL_BINARY
  return SMOOTHCTL_BINARY;
#else
  // The build tree's layout: server/smoothd beside client/smoothctl.
  return (std::filesystem::path(SMOOTHD_BINARY).parent_path().parent_path() / "client" /
          "smoothctl")
      .string();
#endif
}

// 12 clips of 30,000 x 50 (12 MB of samples; a buffered moving average holds it and its
// output: about 25 MB, so that the 192 MiB the calls share takes some 6 of them at once), all
// at once, against a server that refuses at once what does not fit (--memory_wait=0s): the
// batch gets through only by retrying on the hint.
TEST(OverloadTest, BatchRetryingOnTheHintWritesEveryClipThroughTheSmallBudget) {
  constexpr ClipShape kBatchClip{30'000, 50, 120.0};
  constexpr int kClips = 12;
  const std::string smoothctl = SmoothctlBinary();
  ASSERT_TRUE(std::filesystem::exists(smoothctl))
      << smoothctl << " does not exist (tests/reliability/CMakeLists.txt: "
      << "SMOOTHCTL_BINARY=\"$<TARGET_FILE:smoothctl>\" and a dependency on smoothctl)";
  std::string dir_template = ::testing::TempDir() + "smoothd-overload-XXXXXX";
  ASSERT_NE(mkdtemp(dir_template.data()), nullptr);
  const std::filesystem::path dir = dir_template;
  const std::filesystem::path in = dir / "in", out = dir / "out";
  std::filesystem::create_directories(in);
  // Three distinct clips, four copies of each.
  for (int d = 0; d < 3; ++d) {
    WriteCsvClip(in / absl::StrFormat("clip%02d.csv", d), kBatchClip,
                 MarkerSignal(kBatchClip, static_cast<uint32_t>(500 + d)));
  }
  for (int k = 3; k < kClips; ++k) {
    std::filesystem::copy_file(in / absl::StrFormat("clip%02d.csv", k % 3),
                               in / absl::StrFormat("clip%02d.csv", k));
  }

  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({kBudgetFlag, "--memory_wait=0s"});
  ASSERT_NE(server, nullptr);
  const Clock::time_point start = Clock::now();
  const e2e::RunResult batch = e2e::RunToCompletion(
      smoothctl,
      {"batch", in.string(), out.string(), "--server", server->address(), "--concurrency",
       absl::StrCat(kClips), "--retries", "20", "--timeout", "60s", "--filter", "moving_average",
       "--window", absl::StrCat(kMovingAverageWindow)},
      90s);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_EQ(batch.exit_code, 0) << batch.output;

  for (int k = 0; k < kClips; ++k) {
    const std::filesystem::path path = out / absl::StrFormat("clip%02d.csv", k);
    std::ifstream file(path);
    ASSERT_TRUE(file) << path << " was not written";
    std::string header, line;
    std::getline(file, header);
    int64_t rows = 0;
    while (std::getline(file, line)) rows += line.empty() ? 0 : 1;
    EXPECT_EQ(std::count(header.begin(), header.end(), ','), kBatchClip.channels) << path;
    EXPECT_EQ(rows, kBatchClip.frames) << path;
  }
  int retried = 0, attempts = 0;
  std::ifstream summary_file(out / "batch-summary.json");
  const std::string summary_text((std::istreambuf_iterator<char>(summary_file)),
                                 std::istreambuf_iterator<char>());
  google::protobuf::Struct summary;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(summary_text, &summary).ok())
      << summary_text.substr(0, 500);
  const auto files = summary.fields().find("files");
  ASSERT_NE(files, summary.fields().end()) << summary_text.substr(0, 500);
  EXPECT_EQ(files->second.list_value().values_size(), kClips);
  for (const google::protobuf::Value& file : files->second.list_value().values()) {
    const auto& fields = file.struct_value().fields();
    const auto status = fields.find("status"), tries = fields.find("attempts");
    ASSERT_TRUE(status != fields.end() && tries != fields.end()) << file.ShortDebugString();
    EXPECT_EQ(status->second.string_value(), "ok") << file.ShortDebugString();
    const int n = static_cast<int>(tries->second.number_value());
    attempts += n;
    retried += n > 1 ? 1 : 0;
  }
  ASSERT_FALSE(server->process().exited()) << server->Tail();
  std::printf("batch: %d clips of %lld x %lld in %.1f s, %d attempts, %d clips retried\n", kClips,
              static_cast<long long>(kBatchClip.frames),
              static_cast<long long>(kBatchClip.channels), seconds, attempts, retried);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace smoothd::reliability
