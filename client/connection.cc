#include "client/connection.h"

#include <algorithm>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace smoothd::client {

std::string ServerAddress(const std::string& flag_value) {
  if (!flag_value.empty()) return flag_value;
  if (const char* env = std::getenv("SMOOTHD_SERVER"); env != nullptr && *env != '\0') return env;
  return kDefaultServer;
}

namespace {

// round_robin over every address the target resolves to, and transparent retries of calls
// that fail with UNAVAILABLE (a replica going away) before the server answered.
constexpr char kServiceConfig[] = R"({
  "loadBalancingConfig": [{"round_robin": {}}],
  "methodConfig": [{
    "name": [{"service": "smoothd.v1.Smoothd"}],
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

absl::Status FromGrpc(const grpc::Status& status, const std::string& what) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      absl::StrCat(what, ": ", status.error_message()));
}

absl::StatusOr<ClipResult> SmoothClip(v1::Smoothd::Stub& stub, const v1::ClipHeader& header,
                                      absl::Span<const double> samples, absl::Duration timeout,
                                      long long chunk_frames,
                                      const std::function<void(int64_t)>& progress) {
  const size_t width = static_cast<size_t>(std::max(1, header.channels_size()));
  const size_t frames = samples.size() / width;
  auto context = MakeContext(timeout);
  auto stream = stub.SmoothClip(context.get());
  v1::SmoothClipRequest request;
  *request.mutable_header() = header;
  bool writing = stream->Write(request);
  const size_t step = static_cast<size_t>(std::max(1LL, chunk_frames));
  for (size_t first = 0; writing && first < frames; first += step) {
    const size_t count = std::min(step, frames - first);
    request.Clear();
    request.mutable_frames()->mutable_samples()->Add(samples.begin() + first * width,
                                                     samples.begin() + (first + count) * width);
    writing = stream->Write(request);
    if (progress) progress(static_cast<int64_t>(first + count));
  }
  stream->WritesDone();
  ClipResult result;
  result.samples.reserve(samples.size());
  v1::SmoothClipResponse response;
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      result.summary = response.summary();
      continue;
    }
    const v1::ClipFrames& chunk = response.frames();
    result.samples.insert(result.samples.end(), chunk.samples().begin(), chunk.samples().end());
    result.velocity.insert(result.velocity.end(), chunk.velocity().begin(), chunk.velocity().end());
    result.acceleration.insert(result.acceleration.end(), chunk.acceleration().begin(),
                               chunk.acceleration().end());
    if (progress) progress(static_cast<int64_t>(frames + result.samples.size() / width));
  }
  if (absl::Status s = FromGrpc(stream->Finish(), "SmoothClip"); !s.ok()) return s;
  result.peer = context->peer();
  if (result.samples.size() != samples.size()) {
    return absl::DataLossError(absl::StrFormat(
        "SmoothClip: the server returned %d samples for the %d sent", result.samples.size(),
        samples.size()));
  }
  return result;
}

}  // namespace smoothd::client
