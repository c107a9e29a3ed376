// In-process smoothd for the server tests: a real SmoothdServer on 127.0.0.1:0, a stub over a
// real channel, and helpers that run one SmoothClip or StreamFilter call and collect what came
// back. Every call carries a deadline, so no test can hang.
#ifndef SMOOTHD_TESTS_SERVER_TEST_SERVER_H_
#define SMOOTHD_TESTS_SERVER_TEST_SERVER_H_

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "core/signal/clip.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/limits.h"
#include "server/server.h"
#include "smoothd/v1/smoothd.grpc.pb.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server::testing {

inline constexpr std::chrono::seconds kCallDeadline{30};

inline void SetDeadline(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
}

// The delay of the google.rpc.RetryInfo in a status's details, in ms; -1 when there is none.
inline int64_t RetryDelayMs(const grpc::Status& status) {
  google::rpc::Status details;
  if (status.error_details().empty() || !details.ParseFromString(status.error_details())) {
    return -1;
  }
  for (const auto& any : details.details()) {
    google::rpc::RetryInfo retry;
    if (any.UnpackTo(&retry)) {
      return retry.retry_delay().seconds() * 1000 + retry.retry_delay().nanos() / 1'000'000;
    }
  }
  return -1;
}

inline std::string StatusText(const grpc::Status& status) {
  return absl::StrCat("code ", static_cast<int>(status.error_code()), ": ", status.error_message());
}

class TestServer {
 public:
  explicit TestServer(const ServerLimits& limits = {}) {
    ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.limits = limits;
    options.log_rpcs = false;
    absl::StatusOr<std::unique_ptr<SmoothdServer>> server = SmoothdServer::Start(options);
    if (!server.ok()) {
      ADD_FAILURE() << "SmoothdServer::Start: " << server.status();
      return;
    }
    server_ = *std::move(server);
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(-1);  // The client never limits what the server sends.
    args.SetMaxSendMessageSize(-1);     // Nor what a test sends: the server's limit is tested.
    channel_ =
        grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args);
    stub_ = v1::Smoothd::NewStub(channel_);
  }
  ~TestServer() {
    if (server_ != nullptr) server_->Shutdown(absl::Seconds(5));
  }
  TestServer(const TestServer&) = delete;
  TestServer& operator=(const TestServer&) = delete;

  v1::Smoothd::Stub& stub() { return *stub_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }
  SmoothdServer& server() { return *server_; }

 private:
  std::unique_ptr<SmoothdServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Smoothd::Stub> stub_;
};

// ---------------------------------------------------------------------------------------------
// SmoothClip

struct ClipCall {
  grpc::Status status;
  std::vector<v1::SmoothClipResponse> responses;

  bool has_summary() const { return !responses.empty() && responses.back().has_summary(); }
  const v1::ClipSummary& summary() const { return responses.back().summary(); }
  // The ClipFrames responses, in order.
  std::vector<v1::ClipFrames> chunks() const {
    std::vector<v1::ClipFrames> out;
    for (const auto& r : responses) {
      if (r.has_frames()) out.push_back(r.frames());
    }
    return out;
  }
  // Every chunk's samples (or velocity, acceleration) concatenated: the whole clip's output.
  std::vector<double> samples() const { return Join(&v1::ClipFrames::samples); }
  std::vector<double> velocity() const { return Join(&v1::ClipFrames::velocity); }
  std::vector<double> acceleration() const { return Join(&v1::ClipFrames::acceleration); }

 private:
  std::vector<double> Join(const google::protobuf::RepeatedField<double>& (v1::ClipFrames::*field)()
                               const) const {
    std::vector<double> out;
    for (const auto& r : responses) {
      if (!r.has_frames()) continue;
      const auto& values = (r.frames().*field)();
      out.insert(out.end(), values.begin(), values.end());
    }
    return out;
  }
};

// Sends `requests` as they are (writes after a server-side failure are ignored), half-closes,
// and reads everything until the status.
inline ClipCall RunClipRequests(v1::Smoothd::Stub& stub,
                                const std::vector<v1::SmoothClipRequest>& requests) {
  grpc::ClientContext context;
  SetDeadline(context);
  auto stream = stub.SmoothClip(&context);
  for (const v1::SmoothClipRequest& request : requests) {
    if (!stream->Write(request)) break;  // The server has ended the call.
  }
  stream->WritesDone();
  ClipCall call;
  v1::SmoothClipResponse response;
  while (stream->Read(&response)) call.responses.push_back(response);
  call.status = stream->Finish();
  return call;
}

inline v1::SmoothClipRequest HeaderRequest(const v1::ClipHeader& header) {
  v1::SmoothClipRequest request;
  *request.mutable_header() = header;
  return request;
}

inline v1::SmoothClipRequest FramesRequest(absl::Span<const double> samples) {
  v1::SmoothClipRequest request;
  request.mutable_frames()->mutable_samples()->Add(samples.begin(), samples.end());
  return request;
}

// The header, then `samples` (frame-major, header.channels_size() a frame) in chunks of
// `frames_per_chunk` frames (the last one shorter).
inline std::vector<v1::SmoothClipRequest> ClipRequests(const v1::ClipHeader& header,
                                                       absl::Span<const double> samples,
                                                       int64_t frames_per_chunk) {
  std::vector<v1::SmoothClipRequest> requests = {HeaderRequest(header)};
  // A header without channels (a bad-input case) still sends its samples, in any chunks.
  const int64_t width = std::max(header.channels_size(), 1);
  const size_t step = static_cast<size_t>(frames_per_chunk * width);
  for (size_t first = 0; first < samples.size(); first += step) {
    requests.push_back(FramesRequest(samples.subspan(first, step)));
  }
  return requests;
}

inline ClipCall RunClip(v1::Smoothd::Stub& stub, const v1::ClipHeader& header,
                        absl::Span<const double> samples, int64_t frames_per_chunk) {
  return RunClipRequests(stub, ClipRequests(header, samples, frames_per_chunk));
}

inline ClipCall RunClip(v1::Smoothd::Stub& stub, const v1::ClipHeader& header,
                        const FrameMatrix& clip, int64_t frames_per_chunk = 1000) {
  return RunClip(stub, header, absl::MakeConstSpan(clip.data(), static_cast<size_t>(clip.size())),
                 frames_per_chunk);
}

// ---------------------------------------------------------------------------------------------
// StreamFilter

// One open StreamFilter call, driven a request at a time.
class StreamCall {
 public:
  explicit StreamCall(v1::Smoothd::Stub& stub) {
    SetDeadline(context_);
    stream_ = stub.StreamFilter(&context_);
  }

  bool Write(const v1::StreamFilterRequest& request) { return stream_->Write(request); }
  bool Config(const v1::StreamConfig& config) {
    v1::StreamFilterRequest request;
    *request.mutable_config() = config;
    return Write(request);
  }
  bool Frames(uint64_t sequence, double timestamp, absl::Span<const double> samples,
              int64_t frame_count = 0) {
    v1::StreamFilterRequest request;
    v1::StreamFrames* frames = request.mutable_frames();
    frames->set_sequence(sequence);
    frames->set_timestamp(timestamp);
    frames->set_frame_count(frame_count);
    frames->mutable_samples()->Add(samples.begin(), samples.end());
    return Write(request);
  }
  bool Read(v1::StreamFilterResponse& response) { return stream_->Read(&response); }

  // Half-closes, reads what is left (the summary, normally) and returns the status.
  grpc::Status Close(std::vector<v1::StreamFilterResponse>* rest = nullptr) {
    stream_->WritesDone();
    v1::StreamFilterResponse response;
    while (stream_->Read(&response)) {
      if (rest != nullptr) rest->push_back(response);
    }
    return stream_->Finish();
  }

 private:
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::StreamFilterRequest, v1::StreamFilterResponse>>
      stream_;
};

struct StreamRun {
  grpc::Status status;
  std::vector<v1::StreamFilterResponse> responses;
};

// Writes every request, half-closes, then reads every response and the status.
inline StreamRun RunStreamRequests(v1::Smoothd::Stub& stub,
                                   const std::vector<v1::StreamFilterRequest>& requests) {
  StreamCall call(stub);
  for (const v1::StreamFilterRequest& request : requests) {
    if (!call.Write(request)) break;
  }
  StreamRun run;
  run.status = call.Close(&run.responses);
  return run;
}

inline v1::StreamFilterRequest ConfigRequest(const v1::StreamConfig& config) {
  v1::StreamFilterRequest request;
  *request.mutable_config() = config;
  return request;
}

inline v1::StreamFilterRequest StreamFramesRequest(uint64_t sequence,
                                                   absl::Span<const double> samples) {
  v1::StreamFilterRequest request;
  request.mutable_frames()->set_sequence(sequence);
  request.mutable_frames()->mutable_samples()->Add(samples.begin(), samples.end());
  return request;
}

// ---------------------------------------------------------------------------------------------
// Messages

inline v1::Channel MakeChannel(const std::string& name, v1::ChannelKind kind) {
  v1::Channel channel;
  channel.set_name(name);
  channel.set_kind(kind);
  return channel;
}

// A deterministic noisy clip: channel c is (c + 1) sin(2 pi 0.7 t + c) + 0.1 c t plus uniform
// noise of +-0.05 (seeded), t = f / frame_rate.
inline FrameMatrix NoisyClip(int64_t frames, int64_t channels, double frame_rate = 120.0,
                             uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  FrameMatrix clip(frames, channels);
  for (int64_t f = 0; f < frames; ++f) {
    const double t = FrameTime(f, frame_rate);
    for (int64_t c = 0; c < channels; ++c) {
      clip(f, c) =
          static_cast<double>(c + 1) * std::sin(2.0 * M_PI * 0.7 * t + static_cast<double>(c)) +
          0.1 * static_cast<double>(c) * t + noise(rng);
    }
  }
  return clip;
}

inline absl::Span<const double> Samples(const FrameMatrix& m) {
  return absl::MakeConstSpan(m.data(), static_cast<size_t>(m.size()));
}

// Bitwise equality of two sample arrays (so NaN equals NaN, and -0 differs from +0).
inline ::testing::AssertionResult BitwiseEqual(absl::Span<const double> got,
                                               absl::Span<const double> want) {
  if (got.size() != want.size()) {
    return ::testing::AssertionFailure()
           << "sizes differ: got " << got.size() << ", want " << want.size();
  }
  for (size_t i = 0; i < got.size(); ++i) {
    if (std::bit_cast<uint64_t>(got[i]) != std::bit_cast<uint64_t>(want[i])) {
      return ::testing::AssertionFailure()
             << "first difference at index " << i << ": got " << got[i] << ", want " << want[i];
    }
  }
  return ::testing::AssertionSuccess();
}

inline v1::FilterSpec NoneSpec() {
  v1::FilterSpec spec;
  spec.mutable_none();
  return spec;
}

inline v1::FilterSpec MovingAverageSpec(int window, v1::WindowType type,
                                        v1::Convention convention = v1::CONVENTION_UNSPECIFIED) {
  v1::FilterSpec spec;
  spec.mutable_moving_average()->set_window(window);
  spec.mutable_moving_average()->set_type(type);
  spec.mutable_moving_average()->set_convention(convention);
  return spec;
}

inline v1::FilterSpec BSplineSpec(int64_t control_points, int derivatives = 0) {
  v1::FilterSpec spec;
  spec.mutable_bspline()->set_control_points(control_points);
  spec.mutable_bspline()->set_derivatives(derivatives);
  return spec;
}

inline v1::FilterSpec BSplinePerSecondSpec(double per_second, int derivatives = 0) {
  v1::FilterSpec spec;
  spec.mutable_bspline()->set_control_points_per_second(per_second);
  spec.mutable_bspline()->set_derivatives(derivatives);
  return spec;
}

inline v1::FilterSpec KalmanSpec(v1::Convention convention = v1::CONVENTION_UNSPECIFIED) {
  v1::FilterSpec spec;
  spec.mutable_kalman()->set_convention(convention);
  return spec;
}

// A header of channels "c0", "c1", ... (kind OTHER) at 120 Hz.
inline v1::ClipHeader SimpleHeader(int64_t channels, const v1::FilterSpec& filter,
                                   int64_t frame_count = 0) {
  v1::ClipHeader header;
  for (int64_t c = 0; c < channels; ++c) {
    *header.add_channels() = MakeChannel(absl::StrCat("c", c), v1::CHANNEL_KIND_OTHER);
  }
  header.set_frame_rate(120.0);
  header.set_frame_count(frame_count);
  *header.mutable_filter() = filter;
  return header;
}

inline v1::StreamConfig SimpleConfig(int64_t channels, const v1::FilterSpec& filter) {
  v1::StreamConfig config;
  for (int64_t c = 0; c < channels; ++c) {
    *config.add_channels() = MakeChannel(absl::StrCat("c", c), v1::CHANNEL_KIND_OTHER);
  }
  config.set_frame_rate(120.0);
  *config.mutable_filter() = filter;
  return config;
}

// A well-formed SmoothClip and StreamFilter right after a rejected call: a bad request must
// not affect other calls. The expected numbers are the identity of the none filter (the
// output is the input).
inline void ExpectNextCallsSucceed(v1::Smoothd::Stub& stub) {
  const FrameMatrix clip = NoisyClip(20, 2);
  const ClipCall call = RunClip(stub, SimpleHeader(2, NoneSpec()), clip, 7);
  EXPECT_TRUE(call.status.ok()) << "SmoothClip after the bad call: " << StatusText(call.status);
  EXPECT_TRUE(BitwiseEqual(call.samples(), Samples(clip)));
  EXPECT_TRUE(call.has_summary());

  StreamCall stream(stub);
  stream.Config(SimpleConfig(2, NoneSpec()));
  stream.Frames(1, 0.0, Samples(clip).subspan(0, 4));
  v1::StreamFilterResponse response;
  ASSERT_TRUE(stream.Read(response)) << "StreamFilter after the bad call: no response";
  EXPECT_TRUE(BitwiseEqual(response.frames().samples(), Samples(clip).subspan(0, 4)));
  const grpc::Status status = stream.Close();
  EXPECT_TRUE(status.ok()) << "StreamFilter after the bad call: " << StatusText(status);
}

}  // namespace smoothd::server::testing

#endif  // SMOOTHD_TESTS_SERVER_TEST_SERVER_H_
