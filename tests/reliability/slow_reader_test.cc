// A client that writes StreamFilter requests and never reads the answers cannot make the server
// buffer without bound: HTTP/2 flow control fills the windows, the server's Write waits, it stops
// reading, and the client's Write blocks. Then the client cancels and the server is fine.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <thread>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/smoothd_child.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kChannels = 132;
// 200,000 frames of 132 channels: 211 MB of requests and as much of answers, which a server
// buffering without bound would have to hold.
constexpr int64_t kRequests = 200'000;
// The writer is taken to be blocked when no Write has completed for this long.
constexpr auto kStall = 1s;
constexpr auto kMostWait = 20s;
// While the client is stalled, the server's VmRSS may exceed its idle value by at most this:
// the flow-control windows (gRPC's default BDP-probed window grows to a few MB a stream) and a
// response or two, not the 211 MB the requests add up to. With malloc's mmap threshold pinned.
constexpr int64_t kBoundedKb = 32 * 1024;

TEST(SlowReaderTest, AClientThatNeverReadsIsHeldBackByFlowControlNotBufferedWithoutBound) {
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({}, kPinnedMallocEnvironment);
  ASSERT_NE(server, nullptr);
  auto stub = v1::Smoothd::NewStub(server->NewChannel());
  {  // Warm: one good stream, so that threads and the connection exist before the baseline.
    std::atomic<bool> stop{true};
    StreamLoad warm;
    warm.rate_hz = 0;
    ASSERT_TRUE(RunKalmanStream(*stub, warm, stop).Complete());
  }
  const int64_t baseline = server->RssKb();

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 60s);
  auto stream = stub->StreamFilter(&context);
  v1::StreamFilterRequest config;
  for (int c = 0; c < kChannels; ++c) {
    config.mutable_config()->add_channels()->set_name(absl::StrCat("c", c));
  }
  config.mutable_config()->mutable_filter()->mutable_kalman();
  ASSERT_TRUE(stream->Write(config));
  v1::StreamFilterRequest request;
  request.mutable_frames()->mutable_samples()->Resize(kChannels, 1.5);

  std::atomic<int64_t> written{0};
  std::atomic<bool> write_failed{false};
  std::thread writer([&] {
    for (int64_t i = 1; i <= kRequests; ++i) {
      request.mutable_frames()->set_sequence(static_cast<uint64_t>(i));
      if (!stream->Write(request)) {
        write_failed.store(true);
        return;
      }
      written.store(i);
    }
  });

  // Wait until the writer stalls (or finishes, or the bound passes).
  const Clock::time_point start = Clock::now();
  int64_t last = -1;
  Clock::time_point last_change = start;
  int64_t peak = 0;
  while (Clock::now() - start < kMostWait) {
    std::this_thread::sleep_for(50ms);
    peak = std::max(peak, server->RssKb());
    const int64_t now = written.load();
    if (now != last) {
      last = now;
      last_change = Clock::now();
    } else if (Clock::now() - last_change >= kStall || now == kRequests || write_failed.load()) {
      break;
    }
  }
  const int64_t stalled_at = written.load();
  const int64_t stalled_rss = server->RssKb();
  peak = std::max(peak, stalled_rss);
  std::printf(
      "slow reader: the client's Write blocked after %lld of %lld requests (%.1f MB); "
      "server RSS %lld KiB idle, at most %lld KiB while the client did not read\n",
      static_cast<long long>(stalled_at), static_cast<long long>(kRequests),
      stalled_at * (kChannels * 8 + 8) / 1e6, static_cast<long long>(baseline),
      static_cast<long long>(peak));
  EXPECT_FALSE(write_failed.load()) << "the server ended the stream";
  EXPECT_LT(stalled_at, kRequests) << "every request was taken without one answer being read";
  EXPECT_LE(peak, baseline + kBoundedKb)
      << "the server buffered for a client that does not read: " << peak << " KiB against "
      << baseline << " idle";

  // The client gives up: its blocked Write returns, the server ends the call and is fine.
  context.TryCancel();
  writer.join();
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  const std::optional<RpcLine> line = server->WaitForRpc(
      [](const RpcLine& l) { return l.method == "StreamFilter" && l.frames > 1; }, 5s);
  ASSERT_TRUE(line.has_value()) << server->Tail();
  EXPECT_EQ(line->status, "CANCELLED") << line->message;
  EXPECT_LE(line->frames, stalled_at);
  const int64_t after = WaitForRss(
      server->pid(), [&](int64_t rss) { return rss <= baseline + 4096; }, 5s);
  std::printf(
      "slow reader: server answered %lld frames before the client cancelled; RSS %lld "
      "KiB after\n",
      static_cast<long long>(line->frames), static_cast<long long>(after));
  EXPECT_LE(after, baseline + 4096);
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(200ms);
    stop.store(true);
  });
  StreamLoad next;
  next.rate_hz = 0;
  const StreamOutcome good = RunKalmanStream(*stub, next, stop);
  stopper.join();
  EXPECT_TRUE(good.Complete()) << CodeName(good.status.error_code()) << " "
                               << good.status.error_message();
  server->process().Signal(SIGTERM);
  // 20 s: gRPC's shutdown sometimes lingers 10 s (ProcessExitsPromptlyOnceStopped pins it).
  EXPECT_EQ(server->process().WaitForExit(20s), std::optional<int>(0)) << server->Tail();
}

}  // namespace
}  // namespace smoothd::reliability
