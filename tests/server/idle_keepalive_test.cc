// Exhaustion by doing nothing: an idle stream is ended by the watchdog (--idle_timeout), and a
// client that pings too often is disconnected (keepalive policy).
#include <chrono>
#include <thread>

#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

using std::chrono::milliseconds;
using std::chrono::steady_clock;

ServerLimits IdleLimits(absl::Duration idle) {
  ServerLimits limits;
  limits.idle_timeout = idle;
  return limits;
}

TEST(IdleTimeoutTest, AStreamThatSendsNothingIsCancelledAndTheServerGoesOn) {
  TestServer server(IdleLimits(absl::Milliseconds(300)));
  StreamCall call(server.stub());
  ASSERT_TRUE(call.Config(SimpleConfig(2, KalmanSpec())));
  const auto start = steady_clock::now();
  v1::StreamFilterResponse response;
  EXPECT_FALSE(call.Read(response));  // Ends without an answer: nothing was asked.
  const grpc::Status status = call.Close();
  const auto waited = steady_clock::now() - start;
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  // The watchdog checks four times a timeout: ended after 300 ms and well before 3 s.
  EXPECT_GE(waited, milliseconds(290));
  EXPECT_LT(waited, milliseconds(3000));
  // The handler lets go of its stream slot as it returns, just after the client hears the end.
  for (auto until = steady_clock::now() + std::chrono::seconds(2);
       server.server().service().active_streams() > 0 && steady_clock::now() < until;) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  EXPECT_EQ(server.server().service().active_streams(), 0);
  ExpectNextCallsSucceed(server.stub());
}

TEST(IdleTimeoutTest, AStreamThatKeepsSendingIsNotCancelled) {
  // 12 requests 100 ms apart: 1.2 s in all, four times the timeout, never 300 ms idle.
  TestServer server(IdleLimits(absl::Milliseconds(300)));
  StreamCall call(server.stub());
  ASSERT_TRUE(call.Config(SimpleConfig(1, NoneSpec())));
  for (int i = 0; i < 12; ++i) {
    std::this_thread::sleep_for(milliseconds(100));
    ASSERT_TRUE(call.Frames(static_cast<uint64_t>(i), 0.0, std::vector<double>{1.0 * i}));
    v1::StreamFilterResponse response;
    ASSERT_TRUE(call.Read(response)) << "request " << i;
    EXPECT_EQ(response.frames().sequence(), static_cast<uint64_t>(i));
  }
  EXPECT_TRUE(call.Close().ok());
}

TEST(IdleTimeoutTest, AClipWhoseClientStopsSendingIsCancelled) {
  TestServer server(IdleLimits(absl::Milliseconds(300)));
  grpc::ClientContext context;
  SetDeadline(context);
  auto stream = server.stub().SmoothClip(&context);
  v1::SmoothClipRequest header;
  *header.mutable_header() = SimpleHeader(1, NoneSpec());
  ASSERT_TRUE(stream->Write(header));
  v1::SmoothClipResponse response;
  EXPECT_FALSE(stream->Read(&response));  // The client never half-closes; the server gives up.
  EXPECT_EQ(stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  ExpectNextCallsSucceed(server.stub());
}

TEST(KeepaliveTest, AClientPingingTooOftenIsDisconnected) {
  // The server allows a ping without data every 10 s at most, two strikes. This client pings
  // every 100 ms with no call data: the server sends GOAWAY (too_many_pings) and its open call
  // fails, within a few pings.
  TestServer server;
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 100);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 1000);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  auto channel = grpc::CreateCustomChannel(server.server().address(),
                                           grpc::InsecureChannelCredentials(), args);
  auto stub = v1::Smoothd::NewStub(channel);
  StreamCall call(*stub);
  ASSERT_TRUE(call.Config(SimpleConfig(1, NoneSpec())));
  v1::StreamFilterResponse response;
  const auto start = steady_clock::now();
  EXPECT_FALSE(call.Read(response));
  const grpc::Status status = call.Close();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_LT(steady_clock::now() - start, std::chrono::seconds(20));
  ExpectNextCallsSucceed(server.stub());  // Other clients are served.
}

}  // namespace
}  // namespace smoothd::server::testing
