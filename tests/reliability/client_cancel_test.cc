// A client that cancels a large SmoothClip mid-upload: the server ends the call (logged
// CANCELLED), frees the clip it was buffering (its VmRSS falls back), and serves the next call.
#include <csignal>
#include <cstdio>
#include <memory>

#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/smoothd_child.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kChannels = 132;
constexpr int64_t kFrames = 200'000;     // 26.4 M samples, 211 MB of doubles: a 28-minute take.
constexpr int64_t kChunkFrames = 1'000;  // 1.06 MB a request.
constexpr int64_t kChunksBeforeCancel = 120;  // 127 MB sent, 60 % of the clip.
// The clip is buffered (no frame_count): 120 chunks are >= 120 x 1.06 MB = 127 MB the server
// must hold; seeing 100 MB of it in VmRSS shows the server has them before the cancel.
constexpr int64_t kHeldKb = 100 * 1024;
// After the cancel, VmRSS back within this of what it was before the call (malloc's mmap
// threshold pinned, so that freed buffers leave VmRSS): the clip gone. Measured: +1.5 MB.
// With glibc's default, dynamic threshold, ~35 MB of the freed 127 MB stays in malloc's arenas
// for reuse (measured 24 -> 171 -> 59 MB); that is the allocator's, not a leak of the server's.
constexpr int64_t kFreedWithinKb = 8 * 1024;

TEST(ClientCancelTest, CancelMidUploadEndsTheCallFreesTheClipAndTheNextCallSucceeds) {
  std::unique_ptr<SmoothdChild> server = SmoothdChild::Start({}, kPinnedMallocEnvironment);
  ASSERT_NE(server, nullptr);
  auto stub = v1::Smoothd::NewStub(server->NewChannel());
  // Warm: a first whole clip, so that threads, connection and caches exist before the baseline.
  ClipLoad small;
  const std::vector<v1::SmoothClipRequest> small_requests = ClipRequests(small);
  ASSERT_TRUE(RunClip(*stub, small_requests, 30s).Complete(small));
  const int64_t baseline = server->RssKb();

  ClipLoad big;
  big.frames = kFrames;
  big.chunk_frames = kChunkFrames;
  big.declare_frame_count = false;
  ClipLoad one_chunk = big;  // Every chunk is the same 1,000 frames: only the size matters here.
  one_chunk.frames = kChunkFrames;
  const std::vector<v1::SmoothClipRequest> requests = ClipRequests(one_chunk);
  ASSERT_EQ(requests.size(), 2u);

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 30s);
  auto stream = stub->SmoothClip(&context);
  ASSERT_TRUE(stream->Write(requests[0]));
  for (int64_t i = 0; i < kChunksBeforeCancel; ++i) {
    ASSERT_TRUE(stream->Write(requests[1])) << "chunk " << i;
  }
  const int64_t held = WaitForRss(
      server->pid(), [&](int64_t rss) { return rss >= baseline + kHeldKb; }, 10s);
  ASSERT_GE(held, baseline + kHeldKb) << "the server never held the chunks sent";

  const Clock::time_point cancelled = Clock::now();
  context.TryCancel();
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();

  // The server's side: the call ends CANCELLED, having taken what was sent, and the memory goes.
  const std::optional<RpcLine> line = server->WaitForRpc(
      [](const RpcLine& l) { return l.method == "SmoothClip" && l.frames > 10'000; }, 5s);
  ASSERT_TRUE(line.has_value()) << server->Tail();
  EXPECT_EQ(line->status, "CANCELLED") << line->message;
  EXPECT_LE(line->frames, kChunksBeforeCancel * kChunkFrames);
  const int64_t after = WaitForRss(
      server->pid(), [&](int64_t rss) { return rss <= baseline + kFreedWithinKb; }, 5s);
  const double freed_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - cancelled).count();
  std::printf(
      "client cancel: server RSS %lld KiB before the call, %lld KiB holding %lld frames "
      "x %d channels, %lld KiB %.0f ms after the cancel; logged %s after %.0f ms\n",
      static_cast<long long>(baseline), static_cast<long long>(held),
      static_cast<long long>(line->frames), kChannels, static_cast<long long>(after), freed_ms,
      line->status.c_str(), line->duration_ms);
  EXPECT_LE(after, baseline + kFreedWithinKb)
      << "the cancelled clip's memory was not given back: " << after << " KiB, against " << baseline
      << " before the call and " << held << " while holding it";

  // The next call is served, whole.
  const ClipOutcome next = RunClip(*stub, small_requests, 30s);
  EXPECT_TRUE(next.Complete(small))
      << CodeName(next.status.error_code()) << ": " << next.status.error_message();
  server->process().Signal(SIGTERM);
  // 20 s: gRPC's shutdown sometimes lingers 10 s (ProcessExitsPromptlyOnceStopped pins it).
  EXPECT_EQ(server->process().WaitForExit(20s), std::optional<int>(0)) << server->Tail();
}

}  // namespace
}  // namespace smoothd::reliability
