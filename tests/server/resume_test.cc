// StreamFilter resume tokens: a stream broken by the loss of its server continues on another
// replica, from the last token, exactly as the unbroken stream would have gone on.
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

// Three channels, one per causal filter: Kalman (default), a trailing average and none.
v1::StreamConfig ResumableConfig(int resume_every) {
  v1::StreamConfig config = SimpleConfig(3, KalmanSpec());
  v1::ChannelOverride* ma = config.add_overrides();
  ma->add_channels("c1");
  *ma->mutable_filter() = MovingAverageSpec(4, v1::WINDOW_TYPE_TRAILING);
  v1::ChannelOverride* none = config.add_overrides();
  none->add_channels("c2");
  *none->mutable_filter() = NoneSpec();
  config.set_resume_every(resume_every);
  return config;
}

FrameMatrix ClipWithGaps() {
  FrameMatrix clip = NoisyClip(100, 3);
  clip(13, 0) = clip(14, 1) = clip(55, 2) = NAN;  // Missing samples cross the break too.
  return clip;
}

std::vector<double> Frame(const FrameMatrix& clip, int64_t f) {
  return {clip(f, 0), clip(f, 1), clip(f, 2)};
}

TEST(ResumeTest, AStreamResumedOnAnotherReplicaGoesOnBitForBit) {
  const FrameMatrix clip = ClipWithGaps();
  const v1::StreamConfig config = ResumableConfig(10);

  // The unbroken stream: one frame a request.
  TestServer reference;
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(config)};
  for (int64_t f = 0; f < clip.rows(); ++f)
    requests.push_back(StreamFramesRequest(f, Frame(clip, f)));
  const StreamRun unbroken = RunStreamRequests(reference.stub(), requests);
  ASSERT_TRUE(unbroken.status.ok()) << unbroken.status.error_message();
  ASSERT_EQ(unbroken.responses.size(), 101u);  // 100 frames and the summary.
  // Tokens on the responses that complete frames 10, 20, ..., 100 and on no other.
  for (int64_t f = 0; f < 100; ++f) {
    EXPECT_EQ(unbroken.responses[static_cast<size_t>(f)].frames().resume_token().empty(),
              (f + 1) % 10 != 0)
        << f;
  }

  // A replica serves the first 47 frames, keeping the last token (after frame 40), and dies.
  std::string token;
  int64_t resume_from = 0;
  {
    auto replica = std::make_unique<TestServer>();
    StreamCall call(replica->stub());
    ASSERT_TRUE(call.Config(config));
    for (int64_t f = 0; f < 47; ++f) {
      ASSERT_TRUE(call.Frames(f, 0, Frame(clip, f)));
      v1::StreamFilterResponse response;
      ASSERT_TRUE(call.Read(response));
      if (!response.frames().resume_token().empty()) {
        token = response.frames().resume_token();
        resume_from = f + 1;
      }
    }
    replica->server().Shutdown(absl::ZeroDuration());  // Gone mid-stream.
    EXPECT_FALSE(call.Close().ok());
  }
  ASSERT_EQ(resume_from, 40);

  // Another replica: the same config with the token, then the frames after it.
  TestServer other;
  v1::StreamConfig resumed = config;
  resumed.set_resume_token(token);
  std::vector<v1::StreamFilterRequest> rest = {ConfigRequest(resumed)};
  for (int64_t f = resume_from; f < clip.rows(); ++f)
    rest.push_back(StreamFramesRequest(f, Frame(clip, f)));
  const StreamRun continued = RunStreamRequests(other.stub(), rest);
  ASSERT_TRUE(continued.status.ok()) << continued.status.error_message();
  ASSERT_EQ(continued.responses.size(), 61u);
  for (int64_t f = resume_from; f < clip.rows(); ++f) {
    const v1::StreamFrames& want = unbroken.responses[static_cast<size_t>(f)].frames();
    const v1::StreamFrames& got =
        continued.responses[static_cast<size_t>(f - resume_from)].frames();
    EXPECT_TRUE(BitwiseEqual(got.samples(), want.samples())) << "frame " << f;
    EXPECT_EQ(got.resume_token(), want.resume_token()) << "frame " << f;
  }
  // The summary too: the metrics went on from the token.
  const v1::StreamSummary& want = unbroken.responses.back().summary();
  const v1::StreamSummary& got = continued.responses.back().summary();
  EXPECT_EQ(got.frames(), 100);
  EXPECT_EQ(got.requests(), 100);
  EXPECT_EQ(got.SerializeAsString(), want.SerializeAsString());
}

TEST(ResumeTest, ATokenThatDoesNotFitIsRefused) {
  TestServer server;
  const FrameMatrix clip = ClipWithGaps();
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(ResumableConfig(5))};
  for (int64_t f = 0; f < 5; ++f) requests.push_back(StreamFramesRequest(f, Frame(clip, f)));
  const StreamRun run = RunStreamRequests(server.stub(), requests);
  ASSERT_TRUE(run.status.ok());
  const std::string token = run.responses[4].frames().resume_token();
  ASSERT_FALSE(token.empty());

  struct Case {
    std::string what;
    v1::StreamConfig config;
    std::string message;
  };
  v1::StreamConfig garbage = ResumableConfig(5);
  garbage.set_resume_token("not a token at all");
  v1::StreamConfig other_filter = ResumableConfig(5);
  other_filter.mutable_overrides(0)->mutable_filter()->mutable_moving_average()->set_window(5);
  other_filter.set_resume_token(token);
  v1::StreamConfig negative = ResumableConfig(-1);
  for (const Case& c : std::vector<Case>{
           {"garbage", garbage, "config.resume_token: not a resume token"},
           {"another config", other_filter,
            "config.resume_token: made by a stream with another config (channels or filters "
            "differ)"},
           {"negative period", negative,
            "config.resume_every = -1: must be >= 0 frames (0 = no resume tokens)"}}) {
    const StreamRun bad = RunStreamRequests(server.stub(), {ConfigRequest(c.config)});
    EXPECT_EQ(bad.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.what;
    EXPECT_EQ(bad.status.error_message(), c.message) << c.what;
  }
  // The resume period is not part of the fingerprint: a token resumes with another period.
  v1::StreamConfig again = ResumableConfig(0);
  again.set_resume_token(token);
  EXPECT_TRUE(RunStreamRequests(server.stub(), {ConfigRequest(again)}).status.ok());
}

}  // namespace
}  // namespace smoothd::server::testing
