// 10,000 bad requests against the real binary: each gets its status code, the server's memory
// does not grow with them, and a good call still works at the end.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/smoothd_child.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;

constexpr int kCalls = 10'000;
constexpr int kFirstPhase = 1'000;
constexpr int kClientThreads = 4;
// Small limits, so that going over them is cheap: the over-limit cases then cost one header or
// a few hundred KB each, not the defaults' 800 MB.
constexpr int64_t kMaxClipSamples = 200'000;
constexpr int64_t kMaxChannels = 256;
constexpr int64_t kMaxMessageBytes = 256 << 10;
// VmRSS after 10,000 bad calls against after the first 1,000 (once the server's threads and
// connections exist), with malloc's mmap threshold pinned (kPinnedMallocEnvironment): at most
// 4 MiB more. Measured: +1.0-1.3 MB by 10,000 calls (heap fragmentation settling), then flat to
// within 0.4 MB up to 50,000; a leak of 1 KiB a call would add ~9 MB between the readings.
constexpr int64_t kRssGrowthBoundKb = 4096;

struct BadCase {
  std::string name;
  grpc::StatusCode code;
  bool stream = false;  // StreamFilter; SmoothClip otherwise.
  std::vector<v1::SmoothClipRequest> clip;
  std::vector<v1::StreamFilterRequest> frames;
};

v1::ClipHeader Header(int channels, double frame_rate = 120.0) {
  v1::ClipHeader header;
  for (int c = 0; c < channels; ++c) {
    v1::Channel* channel = header.add_channels();
    channel->set_name(absl::StrCat("c", c));
    channel->set_kind(v1::CHANNEL_KIND_POSITION);
  }
  header.set_frame_rate(frame_rate);
  header.mutable_filter()->mutable_kalman();
  return header;
}

v1::SmoothClipRequest HeaderRequest(const v1::ClipHeader& header) {
  v1::SmoothClipRequest request;
  *request.mutable_header() = header;
  return request;
}

v1::SmoothClipRequest Chunk(int64_t values, double value = 1.0) {
  v1::SmoothClipRequest request;
  request.mutable_frames()->mutable_samples()->Resize(static_cast<int>(values), value);
  return request;
}

v1::StreamFilterRequest Config(int channels, const v1::FilterSpec& filter) {
  v1::StreamFilterRequest request;
  for (int c = 0; c < channels; ++c) {
    request.mutable_config()->add_channels()->set_name(absl::StrCat("c", c));
  }
  *request.mutable_config()->mutable_filter() = filter;
  return request;
}

v1::StreamFilterRequest StreamFrames(int64_t values) {
  v1::StreamFilterRequest request;
  request.mutable_frames()->set_sequence(1);
  request.mutable_frames()->mutable_samples()->Resize(static_cast<int>(values), 1.0);
  return request;
}

// The mix: bad headers, wrong channel counts, NaN and Inf where they are not allowed, unknown
// channels in overrides, calls out of order, and each limit exceeded. The codes are the
// contract's (smoothd.proto): INVALID_ARGUMENT, FAILED_PRECONDITION, RESOURCE_EXHAUSTED.
std::vector<BadCase> Cases() {
  const auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  const auto kOrder = grpc::StatusCode::FAILED_PRECONDITION;
  const auto kLimit = grpc::StatusCode::RESOURCE_EXHAUSTED;
  std::vector<BadCase> cases;
  auto clip = [&](std::string name, grpc::StatusCode code, std::vector<v1::SmoothClipRequest> r) {
    cases.push_back({std::move(name), code, false, std::move(r), {}});
  };
  auto stream = [&](std::string name, grpc::StatusCode code,
                    std::vector<v1::StreamFilterRequest> r) {
    cases.push_back({std::move(name), code, true, {}, std::move(r)});
  };
  v1::FilterSpec kalman;
  kalman.mutable_kalman();

  clip("ClipFrameRateZero", kInvalid, {HeaderRequest(Header(3, 0.0)), Chunk(30)});
  clip("ClipNoFilter", kInvalid,
       {[] {
          v1::ClipHeader h = Header(3);
          h.clear_filter();
          return HeaderRequest(h);
        }(),
        Chunk(30)});
  clip("ClipSamplesNotWholeFrames", kInvalid, {HeaderRequest(Header(3)), Chunk(30), Chunk(7)});
  clip("ClipFrameRateNaN", kInvalid, {HeaderRequest(Header(3, NAN)), Chunk(30)});
  clip("ClipKalmanMeasurementErrorNaN", kInvalid,
       {[] {
          v1::ClipHeader h = Header(3);
          h.mutable_filter()->mutable_kalman()->set_measurement_error(NAN);
          return HeaderRequest(h);
        }(),
        Chunk(30)});
  clip("ClipInfSample", kInvalid, {HeaderRequest(Header(3)), Chunk(30), Chunk(3, INFINITY)});
  clip("ClipAllNaNChannels", kInvalid, {HeaderRequest(Header(3)), Chunk(30, NAN)});
  clip("ClipUnknownChannelInOverride", kInvalid,
       {[] {
          v1::ClipHeader h = Header(3);
          v1::ChannelOverride* o = h.add_overrides();
          o->add_channels("c1");
          o->add_channels("nope");
          o->mutable_filter()->mutable_none();
          return HeaderRequest(h);
        }(),
        Chunk(30)});
  clip("ClipFramesBeforeHeader", kOrder, {Chunk(30), HeaderRequest(Header(3))});
  clip("ClipTooManyChannels", kLimit, {HeaderRequest(Header(kMaxChannels + 1)), Chunk(300)});
  clip("ClipDeclaredFramesOverLimit", kLimit, {[] {
         v1::ClipHeader h = Header(3);
         h.set_frame_count(kMaxClipSamples / 3 + 1);
         return HeaderRequest(h);
       }()});
  {
    // Undeclared: the limit is found as the chunks arrive (7 chunks of 30,000 samples, 240 KB).
    std::vector<v1::SmoothClipRequest> r = {HeaderRequest(Header(3))};
    for (int i = 0; i < 7; ++i) r.push_back(Chunk(30'000));
    clip("ClipSentSamplesOverLimit", kLimit, std::move(r));
  }
  clip("ClipMessageOverLimit", kLimit, {HeaderRequest(Header(3)), Chunk(kMaxMessageBytes / 8 + 3)});
  stream("StreamSamplesNotWholeFrames", kInvalid,
         {Config(3, kalman), StreamFrames(3), StreamFrames(4)});
  stream("StreamBSpline", kInvalid,
         {[] {
            v1::FilterSpec b;
            b.mutable_bspline()->set_control_points(10);
            return Config(3, b);
          }(),
          StreamFrames(3)});
  stream("StreamProcessNoiseNaN", kInvalid,
         {[] {
            v1::FilterSpec k;
            k.mutable_kalman()->set_process_noise(NAN);
            return Config(3, k);
          }(),
          StreamFrames(3)});
  stream("StreamFramesBeforeConfig", kOrder, {StreamFrames(3), Config(3, kalman)});
  stream("StreamTooManyChannels", kLimit, {Config(kMaxChannels + 1, kalman)});
  return cases;
}

grpc::Status RunStream(v1::Smoothd::Stub& stub, const std::vector<v1::StreamFilterRequest>& r) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 10s);
  auto stream = stub.StreamFilter(&context);
  for (const v1::StreamFilterRequest& request : r) {
    if (!stream->Write(request)) break;
  }
  stream->WritesDone();
  v1::StreamFilterResponse response;
  while (stream->Read(&response)) {
  }
  return stream->Finish();
}

TEST(BadRequestsTest, TenThousandBadRequestsGetTheirCodesAndDoNotGrowTheServer) {
  std::unique_ptr<SmoothdChild> server =
      SmoothdChild::Start({absl::StrCat("--max_clip_samples=", kMaxClipSamples),
                           absl::StrCat("--max_channels=", kMaxChannels),
                           absl::StrCat("--max_message_bytes=", kMaxMessageBytes)},
                          kPinnedMallocEnvironment);
  ASSERT_NE(server, nullptr);
  const std::vector<BadCase> cases = Cases();
  std::vector<std::unique_ptr<v1::Smoothd::Stub>> stubs;
  for (int i = 0; i < kClientThreads; ++i)
    stubs.push_back(v1::Smoothd::NewStub(server->NewChannel(i)));

  // Per case: calls made, and calls that got another code (with the first such status).
  struct Tally {
    int calls = 0, wrong = 0;
    std::string first_wrong;
  };
  std::vector<std::vector<Tally>> tallies(kClientThreads, std::vector<Tally>(cases.size()));
  auto run = [&](int from, int to) {
    std::vector<std::thread> threads;
    for (int t = 0; t < kClientThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int i = from + t; i < to; i += kClientThreads) {
          const size_t k = static_cast<size_t>(i) % cases.size();
          const BadCase& c = cases[k];
          const grpc::Status status =
              c.stream ? RunStream(*stubs[t], c.frames) : RunClip(*stubs[t], c.clip, 10s).status;
          Tally& tally = tallies[t][k];
          ++tally.calls;
          if (status.error_code() != c.code && tally.wrong++ == 0) {
            tally.first_wrong = CodeName(status.error_code()) + ": " + status.error_message();
          }
        }
      });
    }
    for (std::thread& t : threads) t.join();
  };
  const int64_t rss_start = server->RssKb();
  run(0, kFirstPhase);
  const int64_t rss_1000 = server->RssKb();
  run(kFirstPhase, kCalls);
  const int64_t rss_10000 = server->RssKb();

  int total = 0;
  for (size_t k = 0; k < cases.size(); ++k) {
    Tally sum;
    for (int t = 0; t < kClientThreads; ++t) {
      sum.calls += tallies[t][k].calls;
      sum.wrong += tallies[t][k].wrong;
      if (sum.first_wrong.empty()) sum.first_wrong = tallies[t][k].first_wrong;
    }
    total += sum.calls;
    EXPECT_EQ(sum.wrong, 0) << cases[k].name << ": " << sum.wrong << " of " << sum.calls
                            << " calls got another code than " << CodeName(cases[k].code)
                            << "; first: " << sum.first_wrong;
  }
  EXPECT_EQ(total, kCalls);
  std::printf(
      "bad requests: %d calls over %zu cases; server RSS %lld KiB at the start, %lld "
      "after 1,000, %lld after 10,000 (%+.2f %%)\n",
      total, cases.size(), static_cast<long long>(rss_start), static_cast<long long>(rss_1000),
      static_cast<long long>(rss_10000),
      100.0 * (static_cast<double>(rss_10000) / static_cast<double>(rss_1000) - 1.0));
  EXPECT_LE(rss_10000, rss_1000 + kRssGrowthBoundKb)
      << "the server grew from " << rss_1000 << " KiB after 1,000 bad calls to " << rss_10000
      << " KiB after 10,000";

  // A good clip and a good stream still work, whole.
  ClipLoad load;
  load.frames = 1000;
  load.channels = 132;
  load.chunk_frames = 100;  // 105 KB a chunk, under the 256 KiB message limit.
  const ClipOutcome good = RunClip(*stubs[0], ClipRequests(load), 10s);
  EXPECT_TRUE(good.Complete(load))
      << CodeName(good.status.error_code()) << ": " << good.status.error_message();
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(300ms);
    stop.store(true);
  });
  StreamLoad stream_load;
  stream_load.rate_hz = 0;  // Closed loop for 0.3 s.
  const StreamOutcome stream = RunKalmanStream(*stubs[1], stream_load, stop);
  stopper.join();
  EXPECT_TRUE(stream.Complete()) << CodeName(stream.status.error_code()) << " "
                                 << stream.status.error_message() << ", " << stream.wrong
                                 << " wrong: " << stream.first_wrong;
  EXPECT_GT(stream.sent, 10);

  // The server logged each bad call as the error its client got, and nothing else went wrong.
  const std::vector<RpcLine> lines =
      server->RpcLinesOnceThereAre(static_cast<size_t>(kCalls) + 2, 10s);
  std::map<std::string, int> logged;
  for (const RpcLine& line : lines) ++logged[line.status];
  EXPECT_EQ(logged["OK"], 2) << server->Tail();
  int logged_bad = 0;
  for (const auto& [status, n] : logged) {
    if (status != "OK") logged_bad += n;
  }
  EXPECT_EQ(logged_bad, kCalls) << server->Tail();
  server->process().Signal(SIGTERM);
  // 20 s: gRPC's shutdown sometimes lingers 10 s (ProcessExitsPromptlyOnceStopped pins it).
  EXPECT_EQ(server->process().WaitForExit(20s), std::optional<int>(0)) << server->Tail();
}

}  // namespace
}  // namespace smoothd::reliability
