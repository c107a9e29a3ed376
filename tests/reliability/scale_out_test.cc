// Scale-out balances (issue 15, item 5). In Kubernetes a client holds one long-lived channel
// to a Service address and kube-proxy balances TCP connections, not calls: a replica the HPA
// adds receives nothing from that client until its connection ends. --max_connection_age
// ends it: the server sends GOAWAY, the client reconnects, and the balancer may send the new
// connection to the new replica. Pinned here with the real binary behind a TCP balancer in the
// test (tcp_proxy.h), which sends each new connection to the replica added last: the outcome
// then depends on the client reconnecting and on nothing else (with round robin, as IPVS does,
// whether a reconnect lands on B would also depend on whose turn it is). What is pinned:
// - with a 1 s age, a round-robin channel opened before replica B existed reaches B within a
//   few ages, and not one of its calls fails across the GOAWAYs (every answer checked);
// - without it, the same client sends B nothing over the same time: the flag is what balances;
// - a stream under way when its connection ages runs to its end with an unlimited grace, and
//   is ended UNAVAILABLE by gRPC once a short grace runs out;
// - --channelz serves grpc.channelz.v1.Channelz (GetServers counts the calls made); without it
//   the method is UNIMPLEMENTED.
//
// Seen on the way, gRPC 1.51's client (its subchannel trace, with or without the balancer in
// between): at a GOAWAY it reconnects at once, then, as the old connection closes, often takes
// that for the new one going away ("Connected subchannel <new> reports SHUTDOWN") and opens
// another, several times over: 1 to 11 connections within 20 ms per GOAWAY here. Harmless to
// the calls (none fails), but connection counts are not GOAWAY counts, and under round robin
// it shifts whose turn a reconnect is.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_format.h"
#include "google/protobuf/unknown_field_set.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/generic/generic_stub.h"
#include "gtest/gtest.h"
#include "tests/reliability/load_clients.h"
#include "tests/reliability/smoothd_child.h"
#include "tests/reliability/tcp_proxy.h"

namespace smoothd::reliability {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// gRPC jitters the age by +-10 %, so with 1 s the client reconnects every 0.9-1.1 s, and its
// first reconnect after B appears lands on B: at most 1.1 s. Five ages leave room for a busy
// 2-core machine.
constexpr std::chrono::milliseconds kMaxAge = 1s;
constexpr std::chrono::milliseconds kBalanceWindow = 5 * kMaxAge;
const std::string kAgeFlag = "--max_connection_age=1s";

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Polls `done` every 50 ms until it holds or `timeout` passes; whether it held.
bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const Clock::time_point until = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= until) return false;
    std::this_thread::sleep_for(50ms);
  }
  return true;
}

// A channel as a long-lived client in a pod holds one to a Service address: the round-robin
// policy (it would spread calls over several addresses; a Service has one, so everything rides
// one connection) and a subchannel pool of its own, so no other channel shares its connection.
std::shared_ptr<grpc::Channel> RoundRobinChannel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetLoadBalancingPolicyName("round_robin");
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetMaxReceiveMessageSize(-1);
  return grpc::CreateCustomChannel("ipv4:" + address, grpc::InsecureChannelCredentials(), args);
}

// ---------------------------------------------------------------------------------------------
// A client calling without pause: a GetCapabilities, then a small SmoothClip, again and again,
// each answer compared with a reference call's. Two of them on the one channel, so that a call
// or two is under way whenever a GOAWAY comes.
constexpr int kCallers = 2;

// 12 channels x 240 frames (2 s at 120 Hz), B-spline fitted as the 4 chunks arrive: a call of a
// few milliseconds.
ClipLoad SmallClip() {
  ClipLoad load;
  load.channels = 12;
  load.frames = 240;
  load.chunk_frames = 60;
  return load;
}

struct Reference {
  v1::Capabilities capabilities;
  uint64_t clip_hash = 0;
};

// Whether `got` is `reference`, but for what is of the moment: the memory reserved by the calls
// in flight when it was answered (Limits.memory_reserved_bytes, where the proto has it). What
// differs goes into `difference`.
bool SameCapabilities(const v1::Capabilities& got, const v1::Capabilities& reference,
                      std::string* difference) {
  google::protobuf::util::MessageDifferencer differencer;
  if (const google::protobuf::FieldDescriptor* now =
          v1::Limits::descriptor()->FindFieldByName("memory_reserved_bytes")) {
    differencer.IgnoreField(now);
  }
  differencer.ReportDifferencesToString(difference);
  return differencer.Compare(got, reference);
}

struct CallTally {
  int64_t ok = 0;      // Status OK and the answer equal to the reference's.
  int64_t failed = 0;  // Anything else.
  std::map<std::string, int64_t> failures;
  std::string first_failure;
};

class Caller {
 public:
  Caller(std::shared_ptr<grpc::Channel> channel, const Reference& reference)
      : stub_(v1::Smoothd::NewStub(std::move(channel))),
        reference_(reference),
        requests_(ClipRequests(SmallClip())),
        thread_([this] { Run(); }) {}
  ~Caller() { Stop(); }

  int64_t ok_so_far() const { return ok_.load(); }

  CallTally Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    return tally_;
  }

 private:
  void Fail(const std::string& kind, const std::string& what) {
    ++tally_.failed;
    ++tally_.failures[kind];
    if (tally_.first_failure.empty()) tally_.first_failure = what;
  }

  void Run() {
    while (!stop_.load()) {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + 10s);
      v1::Capabilities capabilities;
      const grpc::Status status =
          stub_->GetCapabilities(&context, v1::GetCapabilitiesRequest(), &capabilities);
      if (!status.ok()) {
        Fail(CodeName(status.error_code()),
             "GetCapabilities: " + CodeName(status.error_code()) + ": " + status.error_message());
      } else if (std::string difference;
                 !SameCapabilities(capabilities, reference_.capabilities, &difference)) {
        Fail("WRONG", "GetCapabilities answered otherwise than the reference call: " +
                          difference.substr(0, 300));
      } else {
        ++tally_.ok;
        ++ok_;
      }

      const ClipOutcome clip = RunClip(*stub_, requests_, 10s);
      if (!clip.status.ok()) {
        Fail(CodeName(clip.status.error_code()),
             "SmoothClip: " + CodeName(clip.status.error_code()) + ": " +
                 clip.status.error_message());
      } else if (!clip.Complete(SmallClip()) || clip.hash != reference_.clip_hash) {
        Fail("WRONG", absl::StrFormat("SmoothClip OK but %d of %d frames, summary %d, hash %s",
                                      clip.frames_back, SmallClip().frames, clip.summary,
                                      clip.hash == reference_.clip_hash ? "equal" : "differs"));
      } else {
        ++tally_.ok;
        ++ok_;
      }
    }
  }

  std::unique_ptr<v1::Smoothd::Stub> stub_;
  const Reference& reference_;
  const std::vector<v1::SmoothClipRequest> requests_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> ok_{0};
  CallTally tally_;  // Written by the thread only; read after the join.
  std::thread thread_;
};

void Add(CallTally& total, const CallTally& more) {
  total.ok += more.ok;
  total.failed += more.failed;
  for (const auto& [kind, count] : more.failures) total.failures[kind] += count;
  if (total.first_failure.empty()) total.first_failure = more.first_failure;
}

std::string Describe(const CallTally& tally) {
  std::string out = absl::StrFormat("%d OK, %d failed", tally.ok, tally.failed);
  for (const auto& [kind, count] : tally.failures) out += absl::StrFormat(" %s:%d", kind, count);
  if (!tally.first_failure.empty()) out += "; first: " + tally.first_failure;
  return out;
}

// ---------------------------------------------------------------------------------------------
// Replica A behind the balancer with a client on it, then replica B added.

class ScaleOutTest : public testing::Test {
 protected:
  // Starts A with `flags`, the balancer in front of it, the reference answers (straight from A,
  // on a channel of their own) and the callers on one channel through the balancer, and waits
  // until their calls succeed: the client holds its long-lived connection to A.
  void StartOnReplicaA(const std::vector<std::string>& flags) {
    flags_ = flags;
    a_ = SmoothdChild::Start(flags_);
    ASSERT_NE(a_, nullptr);
    proxy_ = TcpProxy::Start(TcpProxy::Policy::kNewest);
    ASSERT_NE(proxy_, nullptr);
    proxy_->AddBackend(a_->port());

    auto direct = v1::Smoothd::NewStub(a_->NewChannel());
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    const grpc::Status status =
        direct->GetCapabilities(&context, v1::GetCapabilitiesRequest(), &reference_.capabilities);
    ASSERT_TRUE(status.ok()) << status.error_message();
    const ClipOutcome clip = RunClip(*direct, ClipRequests(SmallClip()), 10s);
    ASSERT_TRUE(clip.Complete(SmallClip())) << clip.status.error_message();
    reference_.clip_hash = clip.hash;
    reference_lines_ = 2;

    const std::shared_ptr<grpc::Channel> channel = RoundRobinChannel(proxy_->address());
    for (int i = 0; i < kCallers; ++i) {
      callers_.push_back(std::make_unique<Caller>(channel, reference_));
    }
    ASSERT_TRUE(WaitFor([&] { return OkSoFar() >= 20; }, 10s))
        << "the client's calls through the balancer do not succeed; A's log:\n"
        << a_->Tail();
    ASSERT_EQ(proxy_->ConnectionsPerBackend(), std::vector<int64_t>{1});
  }

  int64_t OkSoFar() const {
    int64_t ok = 0;
    for (const auto& caller : callers_) ok += caller->ok_so_far();
    return ok;
  }

  CallTally StopCallers() {
    CallTally total;
    for (auto& caller : callers_) Add(total, caller->Stop());
    return total;
  }

  void AddReplicaB() {
    b_ = SmoothdChild::Start(flags_);
    ASSERT_NE(b_, nullptr);
    proxy_->AddBackend(b_->port());
  }

  // Every call the client made, logged once by A or by B (a line is written after the client
  // has its status: waited for), each OK. Returns B's count.
  int64_t CheckEveryCallLoggedOnce(const CallTally& tally) {
    const size_t expected = static_cast<size_t>(reference_lines_ + tally.ok + tally.failed);
    std::vector<RpcLine> a, b;
    WaitFor(
        [&] {
          a = a_->RpcLines();
          b = b_->RpcLines();
          return a.size() + b.size() >= expected;
        },
        5s);
    EXPECT_EQ(a.size() + b.size(), expected) << "calls logged by A and B vs calls made";
    for (const std::vector<RpcLine>* lines : {&a, &b}) {
      for (const RpcLine& line : *lines) {
        EXPECT_EQ(line.status, "OK") << line.method << ": " << line.message;
      }
    }
    return static_cast<int64_t>(b.size());
  }

  std::vector<std::string> flags_;
  std::unique_ptr<SmoothdChild> a_;
  std::unique_ptr<SmoothdChild> b_;
  std::unique_ptr<TcpProxy> proxy_;
  Reference reference_;
  int64_t reference_lines_ = 0;
  // Declared last: stopped before the balancer and the servers go.
  std::vector<std::unique_ptr<Caller>> callers_;
};

TEST_F(ScaleOutTest, AClientConnectedBeforeAReplicaWasAddedReachesItOnceConnectionsAge) {
  ASSERT_NO_FATAL_FAILURE(StartOnReplicaA({kAgeFlag, "--max_connection_age_grace=10s"}));
  ASSERT_NO_FATAL_FAILURE(AddReplicaB());
  const Clock::time_point added = Clock::now();
  const bool reached_b =
      b_->WaitForRpc([](const RpcLine&) { return true; }, kBalanceWindow).has_value();
  const double seconds_to_b = Seconds(Clock::now() - added);
  // Then on, until B's own connection has aged too: a connection made more than half an age
  // after B's first (a spare one comes within milliseconds of the one it follows). The calls
  // counted then cross A's GOAWAY and B's.
  auto b_reconnected = [&] {
    const std::vector<TcpProxy::Connection> all = proxy_->Connections();
    auto first_b = std::find_if(all.begin(), all.end(),
                                [](const TcpProxy::Connection& c) { return c.backend == 1; });
    return std::any_of(first_b, all.end(), [&](const TcpProxy::Connection& c) {
      return c.accepted - first_b->accepted > kMaxAge / 2;
    });
  };
  const bool reconnected = reached_b && WaitFor(b_reconnected, kBalanceWindow);
  const CallTally tally = StopCallers();
  const std::vector<int64_t> connections = proxy_->ConnectionsPerBackend();
  std::string timeline;
  for (const TcpProxy::Connection& c : proxy_->Connections()) {
    timeline +=
        absl::StrFormat(" %s at %+.2f s", c.backend == 0 ? "A" : "B", Seconds(c.accepted - added));
  }
  std::printf(
      "max age 1 s: B's first call %.2f s after it was added; connections A %lld, B %lld "
      "(%s); client calls %s\n",
      seconds_to_b, static_cast<long long>(connections[0]), static_cast<long long>(connections[1]),
      timeline.c_str(), Describe(tally).c_str());

  EXPECT_TRUE(reached_b) << "no call reached B within " << Seconds(kBalanceWindow) << " s";
  EXPECT_TRUE(reconnected) << "B's connection did not age within " << Seconds(kBalanceWindow)
                           << " s";
  EXPECT_EQ(tally.failed, 0) << Describe(tally);
  EXPECT_GT(tally.ok, 100);
  EXPECT_GE(connections[1], 1);
  const int64_t b_calls = CheckEveryCallLoggedOnce(tally);
  EXPECT_GT(b_calls, 0);
  EXPECT_FALSE(a_->process().exited()) << a_->Tail();
  EXPECT_FALSE(b_->process().exited()) << b_->Tail();
}

TEST_F(ScaleOutTest, WithoutAMaximumAgeTheClientNeverLeavesTheFirstReplica) {
  ASSERT_NO_FATAL_FAILURE(StartOnReplicaA({}));
  const int64_t ok_before = OkSoFar();
  ASSERT_NO_FATAL_FAILURE(AddReplicaB());
  // The window in which the test above reaches B, waited out whole: proving a negative.
  const bool reached_b =
      b_->WaitForRpc([](const RpcLine&) { return true; }, kBalanceWindow).has_value();
  const CallTally tally = StopCallers();
  const std::vector<int64_t> connections = proxy_->ConnectionsPerBackend();
  std::printf("no max age: over %.0f s after B was added, connections A %lld, B %lld; %s\n",
              Seconds(kBalanceWindow), static_cast<long long>(connections[0]),
              static_cast<long long>(connections[1]), Describe(tally).c_str());

  EXPECT_FALSE(reached_b) << "a call reached B without a maximum connection age";
  EXPECT_EQ(connections, (std::vector<int64_t>{1, 0})) << "the one connection stays on A";
  EXPECT_EQ(tally.failed, 0) << Describe(tally);
  EXPECT_GT(tally.ok, ok_before + 100) << "the client kept calling A all along";
  EXPECT_EQ(CheckEveryCallLoggedOnce(tally), 0);
}

// ---------------------------------------------------------------------------------------------
// A long call across the age: a StreamFilter (filter none: every answer is its request's
// frame, bit for bit) paced at 120 Hz, straight to one server.

struct AgedStream {
  grpc::Status status;
  int64_t sent = 0;
  int64_t answered = 0;  // Same sequence, same samples.
  int64_t wrong = 0;
  int64_t answered_at_goaway = -1;  // Answered when the client saw the GOAWAY; -1: never.
  bool summary = false;
  int64_t summary_frames = -1;
};

// Streams until `frames_after_goaway` frames have been answered after the client saw its
// connection's GOAWAY (a channel that was READY leaving READY), then half-closes; with -1,
// until the server ends the stream. 20 s at most either way.
AgedStream RunStreamAcrossTheAge(const std::shared_ptr<grpc::Channel>& channel,
                                 int64_t frames_after_goaway) {
  constexpr int kChannels = 8;
  AgedStream out;
  auto stub = v1::Smoothd::NewStub(channel);
  grpc::ClientContext context;
  const Clock::time_point begin = Clock::now();
  const Clock::time_point give_up = begin + 20s;
  context.set_deadline(std::chrono::system_clock::now() + 30s);
  auto stream = stub->StreamFilter(&context);
  v1::StreamFilterRequest request;
  v1::StreamConfig* config = request.mutable_config();
  for (int c = 0; c < kChannels; ++c) {
    v1::Channel* ch = config->add_channels();
    ch->set_name(absl::StrFormat("marker%d.X", c));
    ch->set_kind(v1::CHANNEL_KIND_POSITION);
  }
  config->set_frame_rate(120.0);
  config->mutable_filter()->mutable_none();
  bool open = stream->Write(request);
  v1::StreamFilterResponse response;
  while (open && Clock::now() < give_up) {
    if (frames_after_goaway >= 0 && out.answered_at_goaway >= 0 &&
        out.answered - out.answered_at_goaway >= frames_after_goaway) {
      break;
    }
    std::this_thread::sleep_until(begin + out.sent * std::chrono::microseconds(8333));
    const uint64_t sequence = static_cast<uint64_t>(out.sent) + 1;
    request.Clear();
    v1::StreamFrames* frames = request.mutable_frames();
    frames->set_sequence(sequence);
    for (int c = 0; c < kChannels; ++c) {
      frames->add_samples(std::sin(0.05 * static_cast<double>(sequence) + c));
    }
    const v1::StreamFrames sent = *frames;
    if (!stream->Write(request)) break;
    ++out.sent;
    if (!stream->Read(&response)) break;
    const bool right =
        response.has_frames() && response.frames().sequence() == sequence &&
        response.frames().frame_count() == 1 &&
        std::equal(sent.samples().begin(), sent.samples().end(),
                   response.frames().samples().begin(), response.frames().samples().end());
    if (right) {
      ++out.answered;
    } else {
      ++out.wrong;
    }
    if (out.answered_at_goaway < 0 && channel->GetState(false) != GRPC_CHANNEL_READY) {
      out.answered_at_goaway = out.answered;
    }
  }
  stream->WritesDone();
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      out.summary = true;
      out.summary_frames = response.summary().frames();
    } else {
      ++out.wrong;
    }
  }
  out.status = stream->Finish();
  return out;
}

// The StreamFilter line of the server's log (written once the call is over).
std::optional<RpcLine> StreamLine(SmoothdChild& server) {
  return server.WaitForRpc([](const RpcLine& l) { return l.method == "StreamFilter"; }, 5000ms);
}

TEST(ConnectionAgeGraceTest, AStreamUnderWayWhenItsConnectionAgesRunsToItsEndWithAnUnlimitedGrace) {
  auto server = SmoothdChild::Start({kAgeFlag, "--max_connection_age_grace=inf"});
  ASSERT_NE(server, nullptr);
  // 240 frames after the GOAWAY: 2 s, eight times the short grace of the test below.
  const AgedStream s = RunStreamAcrossTheAge(server->NewChannel(), 240);
  std::printf("grace inf: GOAWAY seen after %lld frames; then %lld more; status %s\n",
              static_cast<long long>(s.answered_at_goaway),
              static_cast<long long>(s.answered - s.answered_at_goaway),
              CodeName(s.status.error_code()).c_str());
  ASSERT_GE(s.answered_at_goaway, 1) << "the stream was not under way when the GOAWAY came";
  EXPECT_TRUE(s.status.ok()) << CodeName(s.status.error_code()) << ": " << s.status.error_message();
  EXPECT_EQ(s.wrong, 0);
  EXPECT_EQ(s.answered, s.sent);
  EXPECT_EQ(s.answered - s.answered_at_goaway, 240);
  EXPECT_TRUE(s.summary);
  EXPECT_EQ(s.summary_frames, s.sent);
  const std::optional<RpcLine> line = StreamLine(*server);
  ASSERT_TRUE(line.has_value()) << server->Tail();
  EXPECT_EQ(line->status, "OK");
  EXPECT_EQ(line->frames, s.sent);
}

TEST(ConnectionAgeGraceTest, AStreamStillUnderWayWhenAShortGraceRunsOutIsEndedUnavailable) {
  auto server = SmoothdChild::Start({kAgeFlag, "--max_connection_age_grace=250ms"});
  ASSERT_NE(server, nullptr);
  const AgedStream s = RunStreamAcrossTheAge(server->NewChannel(), -1);
  const std::optional<RpcLine> line = StreamLine(*server);
  std::printf(
      "grace 250 ms: GOAWAY seen after %lld frames; %lld more answered; client status %s "
      "(\"%s\"); server logged %s (\"%s\")\n",
      static_cast<long long>(s.answered_at_goaway),
      static_cast<long long>(s.answered - s.answered_at_goaway),
      CodeName(s.status.error_code()).c_str(), s.status.error_message().c_str(),
      line ? line->status.c_str() : "nothing", line ? line->message.c_str() : "");
  ASSERT_GE(s.answered_at_goaway, 1) << "the stream was not under way when the GOAWAY came";
  // When the grace runs out, gRPC's max-age filter closes the connection (in 1.51 through the
  // idle filter's path: the client's message is "enter idle"). A call still on it ends as a
  // call whose connection went away: UNAVAILABLE for the client, with no summary (the answers
  // that came before are right), and CANCELLED in the server's log.
  EXPECT_EQ(s.status.error_code(), grpc::StatusCode::UNAVAILABLE) << s.status.error_message();
  EXPECT_FALSE(s.summary);
  EXPECT_EQ(s.wrong, 0) << "every answer that came was right";
  ASSERT_TRUE(line.has_value()) << server->Tail();
  EXPECT_EQ(line->status, "CANCELLED") << line->message;
  EXPECT_FALSE(server->process().exited()) << server->Tail();
}

// ---------------------------------------------------------------------------------------------
// --channelz. The stub is generic (this binary links no channelz code): an empty
// GetServersRequest is zero bytes, and the response is read by field number, from
// grpc/channelz/v1/channelz.proto: GetServersResponse.server = 1; Server.ref = 1, .data = 2;
// ServerRef.server_id = 5, .name = 6; ServerData.calls_started = 2, .calls_succeeded = 3,
// .calls_failed = 4.

struct ChannelzServer {
  int64_t id = -1;
  std::string name;
  int64_t calls_started = 0;
  int64_t calls_succeeded = 0;
  int64_t calls_failed = 0;
};

std::optional<std::vector<ChannelzServer>> ParseGetServersResponse(const std::string& bytes) {
  using google::protobuf::UnknownField;
  using google::protobuf::UnknownFieldSet;
  UnknownFieldSet response;
  if (!response.ParseFromString(bytes)) return std::nullopt;
  std::vector<ChannelzServer> servers;
  for (int i = 0; i < response.field_count(); ++i) {
    const UnknownField& f = response.field(i);
    if (f.number() != 1 || f.type() != UnknownField::TYPE_LENGTH_DELIMITED) continue;
    UnknownFieldSet server;
    if (!server.ParseFromString(f.length_delimited())) return std::nullopt;
    ChannelzServer& out = servers.emplace_back();
    for (int j = 0; j < server.field_count(); ++j) {
      const UnknownField& part = server.field(j);
      if (part.type() != UnknownField::TYPE_LENGTH_DELIMITED) continue;
      UnknownFieldSet inner;
      if (!inner.ParseFromString(part.length_delimited())) return std::nullopt;
      for (int k = 0; k < inner.field_count(); ++k) {
        const UnknownField& v = inner.field(k);
        const bool varint = v.type() == UnknownField::TYPE_VARINT;
        const bool bytes_field = v.type() == UnknownField::TYPE_LENGTH_DELIMITED;
        const auto value = static_cast<int64_t>(varint ? v.varint() : 0);
        if (part.number() == 1 && v.number() == 5 && varint) out.id = value;
        if (part.number() == 1 && v.number() == 6 && bytes_field) out.name = v.length_delimited();
        if (part.number() == 2 && v.number() == 2 && varint) out.calls_started = value;
        if (part.number() == 2 && v.number() == 3 && varint) out.calls_succeeded = value;
        if (part.number() == 2 && v.number() == 4 && varint) out.calls_failed = value;
      }
    }
  }
  return servers;
}

struct GetServersResult {
  grpc::Status status;
  std::string bytes;
};

GetServersResult CallGetServers(const std::shared_ptr<grpc::Channel>& channel) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 10s);
  grpc::Slice empty("");
  const grpc::ByteBuffer request(&empty, 1);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.channelz.v1.Channelz/GetServers", grpc::StubOptions(), &request,
                 &response, [&done](const grpc::Status& status) { done.set_value(status); });
  std::future<grpc::Status> status = done.get_future();
  // The deadline above ends the call; the wait only bounds a gRPC that would not.
  if (status.wait_for(20s) != std::future_status::ready) {
    context.TryCancel();
    status.wait();
  }
  GetServersResult out{status.get(), ""};
  grpc::Slice slice;
  if (out.status.ok() && response.DumpToSingleSlice(&slice).ok()) {
    out.bytes.assign(reinterpret_cast<const char*>(slice.begin()), slice.size());
  }
  return out;
}

// Three GetCapabilities (OK) and one SmoothClip with an empty header (INVALID_ARGUMENT).
void MakeFourCalls(SmoothdChild& server, const std::shared_ptr<grpc::Channel>& channel) {
  auto stub = v1::Smoothd::NewStub(channel);
  for (int i = 0; i < 3; ++i) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::Capabilities capabilities;
    ASSERT_TRUE(stub->GetCapabilities(&context, {}, &capabilities).ok());
  }
  std::vector<v1::SmoothClipRequest> bad(1);
  bad[0].mutable_header();
  const ClipOutcome clip = RunClip(*stub, bad, 10s);
  ASSERT_EQ(clip.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
      << clip.status.error_message();
  // The counts are final once the server is done with the calls: their log lines say when.
  ASSERT_EQ(server.RpcLinesOnceThereAre(4, 5000ms).size(), 4u);
}

TEST(ChannelzTest, WithTheFlagGetServersReportsTheServerAndCountsItsCalls) {
  auto server = SmoothdChild::Start({"--channelz"});
  ASSERT_NE(server, nullptr);
  const std::shared_ptr<grpc::Channel> channel = server->NewChannel();
  ASSERT_NO_FATAL_FAILURE(MakeFourCalls(*server, channel));
  // gRPC counts a call as ended when it lets go of it, a moment after the client has its
  // status: asked again (20 ms apart, 5 s at most) until the four have ended. Each GetServers
  // is a call too: the n-th sees 4 + n started, the n - 1 before it among the succeeded.
  ChannelzServer s;
  int64_t asked = 0;
  const Clock::time_point give_up = Clock::now() + 5s;
  while (true) {
    const GetServersResult result = CallGetServers(channel);
    ++asked;
    ASSERT_TRUE(result.status.ok())
        << CodeName(result.status.error_code()) << ": " << result.status.error_message()
        << (result.status.error_code() == grpc::StatusCode::UNIMPLEMENTED
                ? " (the service is added by a ServerBuilder plugin: "
                  "InitChannelzService() must run before the ServerBuilder is constructed)"
                : "");
    const std::optional<std::vector<ChannelzServer>> servers =
        ParseGetServersResponse(result.bytes);
    ASSERT_TRUE(servers.has_value()) << "the response does not parse";
    ASSERT_EQ(servers->size(), 1u) << "one server in the process";
    s = (*servers)[0];
    if (s.calls_succeeded + s.calls_failed >= 4 + (asked - 1) || Clock::now() >= give_up) break;
    std::this_thread::sleep_for(20ms);
  }
  std::printf(
      "channelz: server id %lld \"%s\" (GetServers asked %lld times): calls started %lld, "
      "succeeded %lld, failed %lld\n",
      static_cast<long long>(s.id), s.name.c_str(), static_cast<long long>(asked),
      static_cast<long long>(s.calls_started), static_cast<long long>(s.calls_succeeded),
      static_cast<long long>(s.calls_failed));
  EXPECT_GT(s.id, 0);
  EXPECT_EQ(s.calls_started, 4 + asked);
  EXPECT_EQ(s.calls_succeeded, 3 + (asked - 1));
  EXPECT_EQ(s.calls_failed, 1);
}

TEST(ChannelzTest, WithoutTheFlagChannelzIsUnimplemented) {
  auto server = SmoothdChild::Start();
  ASSERT_NE(server, nullptr);
  const GetServersResult result = CallGetServers(server->NewChannel());
  EXPECT_EQ(result.status.error_code(), grpc::StatusCode::UNIMPLEMENTED)
      << CodeName(result.status.error_code()) << ": " << result.status.error_message();
}

}  // namespace
}  // namespace smoothd::reliability
