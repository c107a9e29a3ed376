#include "client/connection.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "proto/wire_samples.h"

namespace smoothd::client {

std::string ServerAddress(const std::string& flag_value) {
  if (!flag_value.empty()) return flag_value;
  if (const char* env = std::getenv("SMOOTHD_SERVER"); env != nullptr && *env != '\0') return env;
  return kDefaultServer;
}

namespace {

// round_robin over every address the target resolves to, and gRPC's retries of the unary
// call on UNAVAILABLE (a replica going away). The streaming calls are retried whole by the
// commands instead (smoothctl batch): gRPC's replay of a client stream that died right after
// its first message was seen to deliver the header alone to another replica.
constexpr char kServiceConfig[] = R"({
  "loadBalancingConfig": [{"round_robin": {}}],
  "methodConfig": [{
    "name": [{"service": "smoothd.v1.Smoothd", "method": "GetCapabilities"},
             {"service": "grpc.health.v1.Health", "method": "Check"}],
    "retryPolicy": {
      "maxAttempts": 4,
      "initialBackoff": "0.1s",
      "maxBackoff": "1s",
      "backoffMultiplier": 2,
      "retryableStatusCodes": ["UNAVAILABLE"]
    }
  }]
})";

}  // namespace

std::string Target(const std::string& address) {
  if (address.find(',') == std::string::npos || address.find(":///") != std::string::npos ||
      address.rfind("ipv4:", 0) == 0 || address.rfind("ipv6:", 0) == 0) {
    return address;
  }
  return absl::StrCat(address[0] == '[' ? "ipv6:" : "ipv4:", address);
}

std::shared_ptr<grpc::Channel> Connect(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  args.SetServiceConfigJSON(kServiceConfig);
  return grpc::CreateCustomChannel(Target(address), grpc::InsecureChannelCredentials(), args);
}

std::unique_ptr<grpc::ClientContext> MakeContext(absl::Duration timeout) {
  auto context = std::make_unique<grpc::ClientContext>();
  if (timeout > absl::ZeroDuration() && timeout != absl::InfiniteDuration()) {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::microseconds(absl::ToInt64Microseconds(timeout)));
  }
  return context;
}

std::unique_ptr<grpc::ClientContext> MakeContext(absl::Time deadline) {
  auto context = std::make_unique<grpc::ClientContext>();
  if (deadline != absl::InfiniteFuture()) context->set_deadline(absl::ToChronoTime(deadline));
  return context;
}

absl::Status FromGrpc(const grpc::Status& status, const std::string& what) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      absl::StrCat(what, ": ", status.error_message()));
}

namespace {

absl::StatusOr<std::string> ReadFile(const std::string& path, absl::string_view flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(flag, " \"", path, "\": cannot read the file"));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::StatusOr<ClipResult> SmoothClipRetried(
    v1::Smoothd::Stub& stub,
    const std::function<std::unique_ptr<grpc::ClientContext>(absl::Time)>& make_context,
    const v1::ClipHeader& header, absl::Span<const double> samples, absl::Duration timeout,
    const WireOptions& wire, const std::function<void(int64_t)>& progress,
    const RetryPolicy& retry);

std::unique_ptr<grpc::ClientContext> WithToken(std::unique_ptr<grpc::ClientContext> context,
                                               const std::string& token) {
  if (!token.empty()) context->AddMetadata("authorization", absl::StrCat("Bearer ", token));
  return context;
}

}  // namespace

std::unique_ptr<grpc::ClientContext> Connection::Context(absl::Duration timeout) const {
  return WithToken(MakeContext(timeout), token);
}

std::unique_ptr<grpc::ClientContext> Connection::Context(absl::Time deadline) const {
  return WithToken(MakeContext(deadline), token);
}

absl::StatusOr<Connection> ConnectFromFlags(const Args& args) {
  Connection connection;
  connection.address = ServerAddress(args.Get("server"));
  if (args.Has("token-file")) {
    absl::StatusOr<std::string> token = ReadFile(args.Get("token-file"), "--token-file");
    if (!token.ok()) return token.status();
    connection.token = std::string(absl::StripAsciiWhitespace(*token));
    if (const size_t nl = connection.token.find('\n'); nl != std::string::npos) {
      connection.token = std::string(absl::StripAsciiWhitespace(connection.token.substr(0, nl)));
    }
    if (connection.token.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file \"", args.Get("token-file"), "\": holds no token"));
    }
  }
  grpc::ChannelArguments channel_args;
  channel_args.SetMaxReceiveMessageSize(64 << 20);
  channel_args.SetMaxSendMessageSize(64 << 20);
  channel_args.SetServiceConfigJSON(kServiceConfig);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (args.Has("tls-ca") || args.Has("tls-cert") || args.Has("tls-key")) {
    grpc::SslCredentialsOptions tls;
    if (args.Has("tls-ca")) {
      absl::StatusOr<std::string> ca = ReadFile(args.Get("tls-ca"), "--tls-ca");
      if (!ca.ok()) return ca.status();
      tls.pem_root_certs = *ca;
    }
    if (args.Has("tls-cert") != args.Has("tls-key")) {
      return absl::InvalidArgumentError(
          "--tls-cert and --tls-key: a client certificate needs both");
    }
    if (args.Has("tls-cert")) {
      absl::StatusOr<std::string> cert = ReadFile(args.Get("tls-cert"), "--tls-cert");
      if (!cert.ok()) return cert.status();
      absl::StatusOr<std::string> key = ReadFile(args.Get("tls-key"), "--tls-key");
      if (!key.ok()) return key.status();
      tls.pem_cert_chain = *cert;
      tls.pem_private_key = *key;
    }
    credentials = grpc::SslCredentials(tls);
  }
  connection.channel =
      grpc::CreateCustomChannel(Target(connection.address), credentials, channel_args);
  return connection;
}

absl::StatusOr<ClipResult> SmoothClip(const Connection& connection, const v1::ClipHeader& header,
                                      absl::Span<const double> samples, absl::Duration timeout,
                                      const WireOptions& wire,
                                      const std::function<void(int64_t)>& progress,
                                      const RetryPolicy& retry) {
  auto stub = v1::Smoothd::NewStub(connection.channel);
  return SmoothClipRetried(
      *stub, [&](absl::Time deadline) { return connection.Context(deadline); }, header, samples,
      timeout, wire, progress, retry);
}

absl::StatusOr<ClipResult> SmoothClip(v1::Smoothd::Stub& stub, const v1::ClipHeader& header,
                                      absl::Span<const double> samples, absl::Duration timeout,
                                      const WireOptions& wire,
                                      const std::function<void(int64_t)>& progress,
                                      const RetryPolicy& retry) {
  return SmoothClipRetried(
      stub, [](absl::Time deadline) { return MakeContext(deadline); }, header, samples, timeout,
      wire, progress, retry);
}

namespace {

// Appends a response's array, in whichever encoding it came, to `out`.
absl::Status Append(const google::protobuf::RepeatedField<double>& doubles, const std::string& raw,
                    int encoding, const char* field, std::vector<double>& out) {
  absl::StatusOr<wire::WireSamples> values = wire::WireSamples::Read(
      doubles, raw, raw.empty() ? v1::SAMPLE_ENCODING_UNSPECIFIED : encoding,
      [&] { return absl::StrCat("SmoothClip response ", field); });
  if (!values.ok()) return absl::DataLossError(values.status().message());
  out.insert(out.end(), values->values().begin(), values->values().end());
  return absl::OkStatus();
}

// One attempt: its result, and for the retries the call's own status and whether any response
// came.
struct Attempt {
  absl::StatusOr<ClipResult> result;
  grpc::Status status;
  bool answered = false;
};

Attempt SmoothClipOnce(v1::Smoothd::Stub& stub, std::unique_ptr<grpc::ClientContext> context,
                       const v1::ClipHeader& header, absl::Span<const double> samples,
                       const WireOptions& wire, const std::function<void(int64_t)>& progress) {
  Attempt attempt;
  const size_t width = static_cast<size_t>(std::max(1, header.channels_size()));
  const size_t frames = samples.size() / width;
  auto stream = stub.SmoothClip(context.get());
  v1::SmoothClipRequest request;
  *request.mutable_header() = header;
  request.mutable_header()->set_response_encoding(wire.encoding);
  bool writing = stream->Write(request);
  const int64_t frame_bytes = wire::ValueBytes(wire.encoding) * static_cast<int64_t>(width);
  const size_t step = static_cast<size_t>(std::max<int64_t>(1, wire.chunk_bytes / frame_bytes));
  for (size_t first = 0; writing && first < frames; first += step) {
    const size_t count = std::min(step, frames - first);
    request.Clear();
    v1::FrameChunk* chunk = request.mutable_frames();
    if (wire.encoding != v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
      chunk->set_raw_encoding(wire.encoding);
    }
    wire::WriteSamples(samples.subspan(first * width, count * width), wire.encoding,
                       {chunk->mutable_samples(), chunk->mutable_raw_samples()});
    writing = stream->Write(request);
    if (progress) progress(static_cast<int64_t>(first + count));
  }
  stream->WritesDone();
  ClipResult result;
  result.samples.reserve(samples.size());
  v1::SmoothClipResponse response;
  absl::Status decoded;
  while (stream->Read(&response)) {
    attempt.answered = true;
    if (response.has_summary()) {
      result.summary = response.summary();
      continue;
    }
    const v1::ClipFrames& chunk = response.frames();
    const int encoding = chunk.raw_encoding();
    if (decoded.ok()) {
      decoded = Append(chunk.samples(), chunk.raw_samples(), encoding, "samples", result.samples);
    }
    if (decoded.ok()) {
      decoded =
          Append(chunk.velocity(), chunk.raw_velocity(), encoding, "velocity", result.velocity);
    }
    if (decoded.ok()) {
      decoded = Append(chunk.acceleration(), chunk.raw_acceleration(), encoding, "acceleration",
                       result.acceleration);
    }
    if (progress) progress(static_cast<int64_t>(frames + result.samples.size() / width));
  }
  attempt.status = stream->Finish();
  if (absl::Status s = FromGrpc(attempt.status, "SmoothClip"); !s.ok()) {
    attempt.result = s;
  } else if (!decoded.ok()) {
    attempt.result = decoded;
  } else if (result.samples.size() != samples.size()) {
    attempt.result = absl::DataLossError(
        absl::StrFormat("SmoothClip: the server returned %d samples for the %d sent",
                        result.samples.size(), samples.size()));
  } else {
    result.peer = context->peer();
    attempt.result = std::move(result);
  }
  return attempt;
}

absl::StatusOr<ClipResult> SmoothClipRetried(
    v1::Smoothd::Stub& stub,
    const std::function<std::unique_ptr<grpc::ClientContext>(absl::Time)>& make_context,
    const v1::ClipHeader& header, absl::Span<const double> samples, absl::Duration timeout,
    const WireOptions& wire, const std::function<void(int64_t)>& progress,
    const RetryPolicy& retry) {
  Retrier retrier(retry, timeout);
  while (true) {
    Attempt attempt =
        SmoothClipOnce(stub, make_context(retrier.deadline()), header, samples, wire, progress);
    if (attempt.result.ok() || !retrier.Retry(attempt.status, attempt.answered)) {
      return std::move(attempt.result);
    }
  }
}

}  // namespace
}  // namespace smoothd::client
