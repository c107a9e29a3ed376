// ClipSession without a transport: what it hands out before and after Complete, and the memory
// a buffered clip gives back as its responses are made.
#include "server/clip_session.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <vector>

#include "core/filters/kalman.h"
#include "core/signal/angles.h"
#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

// This process's resident memory (/proc/self/statm's second field, in pages), in bytes.
int64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  int64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<int64_t>(sysconf(_SC_PAGESIZE));
}

absl::Status Feed(ClipSession& session, const v1::ClipHeader& header, const FrameMatrix& clip,
                  int64_t frames_per_chunk) {
  const std::vector<v1::SmoothClipRequest> requests = ClipRequests(
      header, absl::MakeConstSpan(clip.data(), static_cast<size_t>(clip.size())), frames_per_chunk);
  for (const v1::SmoothClipRequest& request : requests) {
    if (absl::Status s = session.OnRequest(request); !s.ok()) return s;
  }
  return absl::OkStatus();
}

TEST(ClipSessionTest, ACausalClipHasResponsesBeforeCompleteABufferedOneOnlyAfter) {
  const FrameMatrix clip = NoisyClip(1000, 3);
  v1::ClipHeader causal = SimpleHeader(3, KalmanSpec(), 1000);
  causal.set_response_chunk_frames(100);
  ClipSession early{ServerLimits{}};
  ASSERT_TRUE(Feed(early, causal, clip, 250).ok());
  v1::SmoothClipResponse response;
  int64_t frames = 0;
  while (early.Next(response)) frames += response.frames().frame_count();
  EXPECT_EQ(frames, 1000);  // Every frame is answered before the clip is complete.
  EXPECT_FALSE(early.done());
  ASSERT_TRUE(early.Complete().ok());
  ASSERT_TRUE(early.Next(response));
  EXPECT_TRUE(response.has_summary());
  EXPECT_TRUE(early.done());
  EXPECT_FALSE(early.Next(response));

  v1::ClipHeader centered = SimpleHeader(3, MovingAverageSpec(5, v1::WINDOW_TYPE_CENTERED), 1000);
  centered.set_response_chunk_frames(100);
  ClipSession buffered{ServerLimits{}};
  ASSERT_TRUE(Feed(buffered, centered, clip, 250).ok());
  EXPECT_FALSE(buffered.Next(response));  // A centered window needs the frames after.
  ASSERT_TRUE(buffered.Complete().ok());
  int64_t chunks = 0;
  while (buffered.Next(response) && response.has_frames()) ++chunks;
  EXPECT_EQ(chunks, 10);
  EXPECT_TRUE(response.has_summary());
  EXPECT_EQ(buffered.Complete().message(), "the clip was completed already");
}

// Rotations of a causal clip are answered as their wrap settles: joint angles through 0 (a
// negative input early rules the unsigned convention out, and every smoothed value within
// [-180, 180] is then settled) come back before the clip is complete; a yaw through +-180,
// whose smoothed value lags past -180 right after the turn, waits from there until the end.
// Either way the frames equal core's unwrap, Kalman, rewrap of the whole clip.
TEST(ClipSessionTest, RotationsAreAnsweredAsTheirWrapSettles) {
  const int64_t frames = 2000;
  for (bool turns : {false, true}) {
    SCOPED_TRACE(turns ? "a yaw through +-180" : "joint angles through 0");
    FrameMatrix clip(frames, 3);
    for (int64_t f = 0; f < frames; ++f) {
      const double t = static_cast<double>(f);
      const double yaw = 100.0 + 0.1 * t;  // Passes 180 at frame 800.
      clip(f, 0) = turns ? (yaw > 180.0 ? yaw - 360.0 : yaw) : 40.0 * std::sin(0.01 * t) - 0.5;
      clip(f, 1) = 30.0 * std::sin(0.013 * t) + 0.2 * std::sin(977.0 * t);
      clip(f, 2) = std::cos(0.02 * t);
    }
    v1::ClipHeader header = SimpleHeader(3, KalmanSpec(), frames);
    header.mutable_channels(0)->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
    header.mutable_channels(1)->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
    header.set_response_chunk_frames(100);
    ClipSession session{ServerLimits{}};
    ASSERT_TRUE(Feed(session, header, clip, 250).ok());
    std::vector<double> got;
    v1::SmoothClipResponse response;
    while (session.Next(response)) {
      got.insert(got.end(), response.frames().samples().begin(), response.frames().samples().end());
    }
    const int64_t early = static_cast<int64_t>(got.size()) / 3;
    if (turns) {
      EXPECT_GE(early, 700);  // Up to the turn ...
      EXPECT_LE(early, 800);  // ... and not past it.
    } else {
      EXPECT_EQ(early, frames);
    }
    ASSERT_TRUE(session.Complete().ok());
    while (session.Next(response) && response.has_frames()) {
      got.insert(got.end(), response.frames().samples().begin(), response.frames().samples().end());
    }
    EXPECT_TRUE(response.has_summary());
    FrameMatrix want = clip;
    const std::vector<int64_t> rotations = {0, 1};
    UnwrapDegreesColumns(want.data(), frames, 3, rotations);
    absl::StatusOr<FrameMatrix> filtered = FilterKalman(ClipView::Of(want, 120.0), KalmanParams{});
    ASSERT_TRUE(filtered.ok()) << filtered.status();
    RewrapDegreesColumns(clip.data(), filtered->data(), frames, 3, rotations);
    EXPECT_TRUE(BitwiseEqual(got, Samples(*filtered)));
  }
}

// A centered moving average keeps its input and its output (80 MB each here) until it has
// sent them; their pages go back to the system as the chunks are made, so that by the last
// chunk the session holds almost nothing of either.
TEST(ClipSessionTest, ABufferedClipGivesItsMemoryBackAsItsResponsesAreMade) {
  const int64_t frames = 200'000, channels = 50;
  const int64_t bytes = frames * channels * 8;
  ClipSession session{ServerLimits{}};
  {
    const FrameMatrix clip = NoisyClip(frames, channels);
    ASSERT_TRUE(Feed(session,
                     SimpleHeader(channels, MovingAverageSpec(5, v1::WINDOW_TYPE_CENTERED), frames),
                     clip, 2000)
                    .ok());
  }  // The caller's copy gone: what is resident now is the session's input.
  ASSERT_TRUE(session.Complete().ok());
  const int64_t holding = ResidentBytes();
  v1::SmoothClipResponse response;
  int64_t sent = 0;
  while (sent < frames - 2000 && session.Next(response)) sent += response.frames().frame_count();
  const int64_t released = holding - ResidentBytes();
  // Input and output, 2 x 80 MB, less the last chunk's and partial pages: at least 90 % back.
  EXPECT_GE(released, 2 * bytes * 9 / 10) << "released " << released << " of " << 2 * bytes;
  while (session.Next(response)) {
  }
  EXPECT_TRUE(session.done());
}

}  // namespace
}  // namespace smoothd::server::testing
