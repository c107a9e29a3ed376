// The channel to smoothd, and one SmoothClip call over a whole in-memory clip.
#ifndef SMOOTHD_CLIENT_CONNECTION_H_
#define SMOOTHD_CLIENT_CONNECTION_H_

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "client/args.h"
#include "client/retry.h"
#include "grpcpp/grpcpp.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::client {

constexpr char kDefaultServer[] = "127.0.0.1:50051";

// --server, else $SMOOTHD_SERVER, else 127.0.0.1:50051.
std::string ServerAddress(const std::string& flag_value);

// One channel to `address`: a gRPC target ("127.0.0.1:50051", "dns:///smoothd:50051") or a
// comma-separated list of host:port ("127.0.0.1:50051,127.0.0.1:50052", with or without a
// leading "ipv4:"). Calls are spread over every resolved address (round_robin) and retried on
// UNAVAILABLE by gRPC's retry policy.
std::shared_ptr<grpc::Channel> Connect(const std::string& address);

// The gRPC target Connect() dials for `address`.
std::string Target(const std::string& address);

// A context whose deadline is `timeout` from now (none when timeout is zero or infinite).
std::unique_ptr<grpc::ClientContext> MakeContext(absl::Duration timeout);
// A context whose deadline is `deadline` (none when it is absl::InfiniteFuture()).
std::unique_ptr<grpc::ClientContext> MakeContext(absl::Time deadline);

// A channel with its security: TLS (server verified against a CA, optionally a client
// certificate for mutual TLS) and a bearer token sent with every call.
struct Connection {
  std::string address;
  std::shared_ptr<grpc::Channel> channel;
  std::string token;  // Sent as "authorization: Bearer <token>"; never printed.

  // MakeContext(timeout) or MakeContext(deadline) carrying the token.
  std::unique_ptr<grpc::ClientContext> Context(absl::Duration timeout) const;
  std::unique_ptr<grpc::ClientContext> Context(absl::Time deadline) const;
};

// From the flags of ConnectionFlags(): --server, --tls-ca, --tls-cert, --tls-key,
// --token-file. Errors name the flag and the file.
absl::StatusOr<Connection> ConnectFromFlags(const Args& args);

// A grpc::Status as an absl::Status, with the server's message.
absl::Status FromGrpc(const grpc::Status& status, const std::string& what);

struct ClipResult {
  std::vector<double> samples;       // frames x channels, frame-major.
  std::vector<double> velocity;      // Empty unless asked for.
  std::vector<double> acceleration;  // Empty unless asked for.
  v1::ClipSummary summary;
  std::string peer;  // The server that answered ("ipv4:127.0.0.1:50051").
};

// How a clip's samples travel.
struct WireOptions {
  // The requests' encoding, and the responses' (raw float64 by default: no per-value
  // conversion on either side).
  v1::SampleEncoding encoding = v1::SAMPLE_ENCODING_FLOAT64_LE;
  // Each request carries about this many bytes of samples (whole frames, at least one), so
  // that a clip of any width stays under the message limits.
  int64_t chunk_bytes = int64_t{1} << 20;
};

// Sends the header and the frames (frame-major, whole frames) in chunks of about
// `wire.chunk_bytes`, and assembles the response. The header's channels define the frame
// width. `progress`, when given, is told the frames sent and then received, out of 2 x frames
// (again from 0 on a retry). A failed attempt is made again, from the header, as `retry` says
// (client/retry.h; by default never), all attempts within `timeout`: the server refuses a call
// before it answers anything, and an attempt's partial answer is dropped.
absl::StatusOr<ClipResult> SmoothClip(const Connection& connection, const v1::ClipHeader& header,
                                      absl::Span<const double> samples, absl::Duration timeout,
                                      const WireOptions& wire = {},
                                      const std::function<void(int64_t)>& progress = nullptr,
                                      const RetryPolicy& retry = {});
// The same over a bare stub, without a token.
absl::StatusOr<ClipResult> SmoothClip(v1::Smoothd::Stub& stub, const v1::ClipHeader& header,
                                      absl::Span<const double> samples, absl::Duration timeout,
                                      const WireOptions& wire = {},
                                      const std::function<void(int64_t)>& progress = nullptr,
                                      const RetryPolicy& retry = {});

}  // namespace smoothd::client

#endif  // SMOOTHD_CLIENT_CONNECTION_H_
