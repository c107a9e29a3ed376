// Deadlines are honoured: a SmoothClip past its deadline stops on the server (logged CANCELLED
// or DEADLINE_EXCEEDED soon after the deadline) instead of running the whole clip, whether the
// deadline falls while the clip is being uploaded or while the result is being sent back.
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

// 132 x 200,000 frames (211 MB, a 28-minute take), B-spline fitted as chunks arrive, with
// velocity and acceleration: 634 MB of answers. Seconds of work on this machine.
ClipLoad BigClip() {
  ClipLoad load;
  load.frames = 200'000;
  load.chunk_frames = 2'000;
  load.derivatives = 2;
  return load;
}
// How long after the deadline the server may take to notice and end the call: a chunk being
// parsed or a response chunk being evaluated (milliseconds each) plus scheduling on a busy
// 2-core machine.
constexpr auto kGrace = 1000ms;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

bool EndedPastDeadline(const RpcLine& line) {
  return line.status == "CANCELLED" || line.status == "DEADLINE_EXCEEDED";
}

struct TimedClip {
  ClipOutcome outcome;
  double upload_ms = 0;  // Until WritesDone (or the first failed Write).
  double total_ms = 0;
};

TimedClip RunTimedClip(v1::Smoothd::Stub& stub, const std::vector<v1::SmoothClipRequest>& requests,
                       std::chrono::milliseconds deadline) {
  TimedClip out;
  out.outcome.hash = 0;
  const int64_t channels = requests[0].header().channels_size();
  grpc::ClientContext context;
  const Clock::time_point start = Clock::now();
  context.set_deadline(std::chrono::system_clock::now() + deadline);
  auto stream = stub.SmoothClip(&context);
  for (const v1::SmoothClipRequest& request : requests) {
    if (!stream->Write(request)) break;
  }
  stream->WritesDone();
  out.upload_ms = Ms(Clock::now() - start);
  v1::SmoothClipResponse response;
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      out.outcome.summary = true;
      out.outcome.summary_frames = response.summary().frames();
      out.outcome.summary_channels = response.summary().results_size();
    } else {
      if (response.frames().samples_size() != response.frames().frame_count() * channels) {
        out.outcome.contiguous = false;
      }
      out.outcome.frames_back += response.frames().frame_count();
    }
  }
  out.outcome.status = stream->Finish();
  out.total_ms = Ms(Clock::now() - start);
  return out;
}

class DeadlineTest : public testing::Test {
 protected:
  void SetUp() override {
    server_ = SmoothdChild::Start();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::Smoothd::NewStub(server_->NewChannel());
    requests_ = ClipRequests(BigClip());
  }
  void TearDown() override {
    if (server_ == nullptr) return;
    server_->process().Signal(SIGTERM);
    // 20 s: gRPC's shutdown sometimes lingers 10 s after large calls
    // (SigtermUnderLoadTest.ProcessExitsPromptlyOnceStopped pins that on its own).
    EXPECT_EQ(server_->process().WaitForExit(20s), std::optional<int>(0)) << server_->Tail();
  }

  // The next SmoothClip line of the log from `seen` on.
  std::optional<RpcLine> NextClipLine(size_t seen, std::chrono::milliseconds timeout) {
    const Clock::time_point until = Clock::now() + timeout;
    while (true) {
      std::vector<RpcLine> lines = server_->RpcLines();
      if (lines.size() > seen) return lines[seen];
      if (Clock::now() >= until) return std::nullopt;
      std::this_thread::sleep_for(5ms);
    }
  }

  std::unique_ptr<SmoothdChild> server_;
  std::unique_ptr<v1::Smoothd::Stub> stub_;
  std::vector<v1::SmoothClipRequest> requests_;
};

TEST_F(DeadlineTest, ADeadlinePassedDuringTheUploadEndsTheCallOnTheServerSoonAfter) {
  constexpr auto kDeadline = 200ms;
  const TimedClip call = RunTimedClip(*stub_, requests_, kDeadline);
  const Clock::time_point client_done = Clock::now();
  EXPECT_EQ(call.outcome.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << call.outcome.status.error_message();
  const std::optional<RpcLine> line = NextClipLine(0, kGrace + 5s);
  ASSERT_TRUE(line.has_value()) << "the server never ended the call; " << server_->Tail();
  const double seen_ms = call.total_ms + Ms(Clock::now() - client_done);
  std::printf(
      "deadline %lld ms during the upload: client ended after %.0f ms, server logged "
      "%s after %.0f ms having taken %lld of %lld frames (line seen at %.0f ms)\n",
      static_cast<long long>(kDeadline.count()), call.total_ms, line->status.c_str(),
      line->duration_ms, static_cast<long long>(line->frames),
      static_cast<long long>(BigClip().frames), seen_ms);
  EXPECT_TRUE(EndedPastDeadline(*line)) << line->status << ": " << line->message;
  EXPECT_LT(line->frames, BigClip().frames) << "the server read the whole clip";
  EXPECT_LE(line->duration_ms, Ms(kDeadline + kGrace));
}

TEST_F(DeadlineTest, ADeadlinePassedWhileTheResultIsSentStopsTheWorkOnTheServer) {
  // First the whole call, with time enough: how long the upload and the whole call take here.
  const TimedClip full = RunTimedClip(*stub_, requests_, 120s);
  ASSERT_TRUE(full.outcome.status.ok()) << full.outcome.status.error_message();
  ASSERT_EQ(full.outcome.frames_back, BigClip().frames);
  const std::optional<RpcLine> full_line = NextClipLine(0, 5s);
  ASSERT_TRUE(full_line.has_value());
  // Then the same call with a deadline halfway through sending the result. The machine is
  // shared: when a call turns out faster than the one it was timed on and ends OK before its
  // deadline, it is timed again and the deadline moved (4 tries at most).
  auto deadline = std::chrono::milliseconds(
      static_cast<int64_t>(full.upload_ms + (full.total_ms - full.upload_ms) / 2));
  TimedClip call;
  size_t lines_before = 1;
  for (int attempt = 0; attempt < 4; ++attempt) {
    lines_before = server_->RpcLines().size();
    call = RunTimedClip(*stub_, requests_, deadline);
    if (!call.outcome.status.ok()) break;
    deadline = std::chrono::milliseconds(
        static_cast<int64_t>(call.upload_ms + (call.total_ms - call.upload_ms) / 2));
  }
  const Clock::time_point client_done = Clock::now();
  const std::optional<RpcLine> line = NextClipLine(lines_before, kGrace + 5s);
  ASSERT_TRUE(line.has_value()) << "the server never ended the call; " << server_->Tail();
  const double seen_ms = call.total_ms + Ms(Clock::now() - client_done);
  std::printf(
      "whole call: upload %.0f ms, total %.0f ms (server %.0f ms); deadline %lld ms: "
      "client ended after %.0f ms (upload %.0f ms) with %lld of %lld frames, server "
      "logged %s after %.0f ms (line seen at %.0f ms)\n",
      full.upload_ms, full.total_ms, full_line->duration_ms,
      static_cast<long long>(deadline.count()), call.total_ms, call.upload_ms,
      static_cast<long long>(call.outcome.frames_back), static_cast<long long>(BigClip().frames),
      line->status.c_str(), line->duration_ms, seen_ms);
  EXPECT_EQ(call.outcome.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << call.outcome.status.error_message();
  EXPECT_LT(call.outcome.frames_back, BigClip().frames);
  EXPECT_TRUE(EndedPastDeadline(*line)) << line->status << ": " << line->message;
  EXPECT_LE(line->duration_ms, Ms(deadline + kGrace))
      << "the server went on working past the deadline";
}

}  // namespace
}  // namespace smoothd::reliability
