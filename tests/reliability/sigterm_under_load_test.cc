// SIGTERM under load: health turns NOT_SERVING first; every call under way either completes
// (OK, whole) or ends with UNAVAILABLE/CANCELLED (never OK with something missing); the process
// exits 0 within its drain timeout.
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/smoothd_child.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

constexpr int kStreams = 32;  // Even ones half-close 0.5 s into the drain, odd ones never do.
constexpr int kClipLoops = 4;
constexpr auto kDrainTimeout = 2s;
constexpr auto kLoadBeforeSignal = 2s;
// Exit after SIGTERM: the drain timeout, then the cancelled calls' ends and gRPC's shutdown,
// which sometimes lingers 10 s more (ProcessExitsPromptlyOnceStopped below pins that apart).
constexpr auto kExitBound = kDrainTimeout + 15s;

bool EndedByShutdown(const grpc::Status& status) {
  return status.error_code() == grpc::StatusCode::UNAVAILABLE ||
         status.error_code() == grpc::StatusCode::CANCELLED;
}

TEST(SigtermUnderLoadTest, CallsCompleteOrEndUnavailableHealthSaysNotServingAndExitIsZero) {
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start(
      {absl::StrCat("--drain_timeout=", std::chrono::seconds(kDrainTimeout).count(), "s")});
  ASSERT_NE(server, nullptr);
  std::vector<std::unique_ptr<v1::Smoothd::Stub>> stubs;
  for (int i = 0; i < 4; ++i) stubs.push_back(v1::Smoothd::NewStub(server->NewChannel(i)));

  // A health Watch, as a load balancer keeps: every status it hears, and when.
  std::vector<std::pair<HealthCheckResponse::ServingStatus, Clock::time_point>> heard;
  std::mutex heard_mu;
  grpc::ClientContext watch_context;
  watch_context.set_deadline(std::chrono::system_clock::now() + 60s);
  auto health = grpc::health::v1::Health::NewStub(server->NewChannel(99));
  auto watch = health->Watch(&watch_context, HealthCheckRequest());
  HealthCheckResponse first;
  ASSERT_TRUE(watch->Read(&first));
  ASSERT_EQ(first.status(), HealthCheckResponse::SERVING);
  std::thread watcher([&] {
    HealthCheckResponse update;
    while (watch->Read(&update)) {
      std::lock_guard<std::mutex> lock(heard_mu);
      heard.emplace_back(update.status(), Clock::now());
    }
    watch->Finish();
  });

  // The load: live streams and buffered 132 x 20,000 clips (0.2-0.5 s each, so that some are
  // under way at the signal), every answer checked.
  ClipLoad clip;
  clip.frames = 20'000;
  clip.declare_frame_count = false;
  const std::vector<v1::SmoothClipRequest> clip_requests = ClipRequests(clip);
  const ClipOutcome reference = RunClip(*stubs[0], clip_requests, 30s);
  ASSERT_TRUE(reference.Complete(clip));
  std::atomic<bool> stop_even{false}, stop_all{false};
  std::vector<StreamOutcome> streams(kStreams);
  std::vector<ClipLoopOutcome> clips(kClipLoops);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreams; ++i) {
    threads.emplace_back([&, i] {
      StreamLoad load;
      load.seed = static_cast<uint32_t>(i + 1);
      load.deadline = 30s;
      streams[i] = RunKalmanStream(*stubs[i % 4], load, i % 2 == 0 ? stop_even : stop_all);
    });
  }
  for (int i = 0; i < kClipLoops; ++i) {
    threads.emplace_back([&, i] {
      clips[i] = RunClipLoop(*stubs[i % 4], clip, clip_requests, reference.hash, stop_all,
                             /*stop_on_failure=*/true);
    });
  }
  std::this_thread::sleep_for(kLoadBeforeSignal);
  const Clock::time_point signalled = Clock::now();
  server->process().Signal(SIGTERM);
  ASSERT_TRUE(
      server->process()
          .WaitForLine(
              [](const std::string& l) { return l.find("\"draining\"") != std::string::npos; }, 5s)
          .has_value())
      << server->Tail();
  // During the drain the port still answers, and says NOT_SERVING to a new client.
  {
    grpc::ClientContext probe;
    probe.set_deadline(std::chrono::system_clock::now() + 1s);
    HealthCheckResponse response;
    const grpc::Status status =
        grpc::health::v1::Health::NewStub(server->NewChannel(100))->Check(&probe, {}, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.status(), HealthCheckResponse::NOT_SERVING);
  }
  std::this_thread::sleep_for(500ms);
  stop_even.store(true);  // These half-close inside the drain: they must complete.
  const std::optional<int> exit_code = server->process().WaitForExit(kExitBound);
  const double exit_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - signalled).count();
  stop_all.store(true);
  for (std::thread& t : threads) t.join();
  watch_context.TryCancel();
  watcher.join();
  EXPECT_EQ(exit_code, std::optional<int>(0))
      << "no exit 0 within " << std::chrono::milliseconds(kExitBound).count() << " ms of SIGTERM; "
      << server->Tail();

  // Streams: the even ones complete; the odd ones are cut by the server at the drain timeout,
  // visibly; none is OK with an answer missing, and every answer received was right.
  int completed = 0, cut = 0;
  int64_t requests = 0;
  for (int i = 0; i < kStreams; ++i) {
    const StreamOutcome& s = streams[i];
    requests += s.sent;
    EXPECT_EQ(s.wrong, 0) << "stream " << i << ": " << s.first_wrong;
    EXPECT_FALSE(s.SilentlyTruncated())
        << "stream " << i << ": OK with " << s.answered << " of " << s.sent << " answered, summary "
        << s.summary << " (" << s.summary_frames << " frames)";
    if (i % 2 == 0) {
      EXPECT_TRUE(s.Complete()) << "stream " << i << " half-closed inside the drain: "
                                << CodeName(s.status.error_code()) << " "
                                << s.status.error_message();
    } else {
      EXPECT_TRUE(EndedByShutdown(s.status))
          << "stream " << i << ": " << CodeName(s.status.error_code()) << " "
          << s.status.error_message();
    }
    if (s.Complete()) ++completed;
    if (EndedByShutdown(s.status)) ++cut;
  }
  // Clips: each loop's calls complete whole, until one is refused or cut by the shutdown.
  int64_t clip_calls = 0, clips_complete = 0;
  Clock::time_point first_refusal = Clock::time_point::max();
  for (int i = 0; i < kClipLoops; ++i) {
    const ClipLoopOutcome& c = clips[i];
    clip_calls += c.calls;
    clips_complete += c.complete;
    EXPECT_EQ(c.truncated, 0) << "clip loop " << i << ": " << c.first_failure;
    EXPECT_EQ(c.mismatched, 0) << "clip loop " << i;
    int64_t by_shutdown = 0;
    for (const auto& [code, n] : c.failures) {
      if (code == "UNAVAILABLE" || code == "CANCELLED") by_shutdown += n;
    }
    EXPECT_EQ(by_shutdown, 1) << "clip loop " << i << ": " << c.first_failure;
    EXPECT_EQ(c.complete + 1, c.calls) << "clip loop " << i << ": " << c.first_failure;
    if (c.first_failure_at != Clock::time_point{}) {
      first_refusal = std::min(first_refusal, c.first_failure_at);
    }
  }
  // The server's log: clips that were under way at the signal finished OK during the drain.
  int drained_ok = 0;
  bool draining = false;
  for (const std::string& line : server->process().Lines()) {
    if (line.find("\"draining\"") != std::string::npos) draining = true;
    const std::optional<RpcLine> rpc = ParseRpcLine(line);
    if (draining && rpc.has_value() && rpc->method == "SmoothClip" && rpc->status == "OK") {
      ++drained_ok;
    }
  }
  // Health: NOT_SERVING heard, SERVING never again.
  std::optional<Clock::time_point> not_serving;
  for (const auto& [status, at] : heard) {
    if (status == HealthCheckResponse::NOT_SERVING && !not_serving) not_serving = at;
    if (not_serving) {
      EXPECT_NE(status, HealthCheckResponse::SERVING) << "SERVING after NOT_SERVING";
    }
  }
  ASSERT_TRUE(not_serving.has_value()) << "the Watch never heard NOT_SERVING";
  const double health_ms =
      std::chrono::duration<double, std::milli>(*not_serving - signalled).count();
  const double refusal_ms =
      std::chrono::duration<double, std::milli>(first_refusal - signalled).count();
  std::printf(
      "sigterm: %d streams (%lld requests) + %d clip loops (%lld clips, %lld whole); "
      "NOT_SERVING heard %.1f ms after the signal, first clip refused at %.1f ms; "
      "%d clips finished OK during the drain; %d streams completed, %d cut "
      "UNAVAILABLE/CANCELLED, 0 truncated; exit %d after %.0f ms\n",
      kStreams, static_cast<long long>(requests), kClipLoops, static_cast<long long>(clip_calls),
      static_cast<long long>(clips_complete), health_ms, refusal_ms, drained_ok, completed, cut,
      exit_code.value_or(-1), exit_ms);
  // NOT_SERVING is set before new calls are refused (server.cc); a 50 ms allowance covers the
  // Watch's notification crossing its own connection while a refusal crosses another.
  EXPECT_LE(health_ms, refusal_ms + 50.0) << "clients were refused before health said so";
}

// Once the server has logged "stopped" (every call ended, the port closed) the process should
// be gone at once: an orchestrator's grace period (Kubernetes: 30 s by default) has to cover the
// drain timeout and this. After SmoothClip calls of 132 x 100,000 frames (whole, OK), three
// servers in a row.
TEST(SigtermUnderLoadTest, ProcessExitsPromptlyOnceStopped) {
  constexpr auto kPrompt = 2s;
  ClipLoad clip;
  clip.frames = 100'000;
  const std::vector<v1::SmoothClipRequest> requests = ClipRequests(clip);
  for (int run = 0; run < 3; ++run) {
    std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({"--drain_timeout=2s"});
    ASSERT_NE(server, nullptr);
    auto stub = v1::Smoothd::NewStub(server->NewChannel());
    const ClipOutcome call = RunClip(*stub, requests, 60s);
    ASSERT_TRUE(call.Complete(clip)) << call.status.error_message();
    server->process().Signal(SIGTERM);
    ASSERT_TRUE(
        server->process()
            .WaitForLine(
                [](const std::string& l) { return l.find("\"stopped\"") != std::string::npos; }, 5s)
            .has_value())
        << server->Tail();
    const Clock::time_point stopped = Clock::now();
    const std::optional<int> code = server->process().WaitForExit(20s);
    const double linger_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - stopped).count();
    std::printf("run %d: exit %d, %.0f ms after \"stopped\"\n", run, code.value_or(-1), linger_ms);
    EXPECT_EQ(code, std::optional<int>(0));
    EXPECT_LE(linger_ms, static_cast<double>(std::chrono::milliseconds(kPrompt).count()))
        << "run " << run << ": the process lingered after logging \"stopped\"";
  }
}

}  // namespace
}  // namespace smoothd::reliability
