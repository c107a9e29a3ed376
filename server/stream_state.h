// StreamFilter resume tokens: a stream's state as opaque bytes (smoothd.internal.StreamState)
// and back, with the checks that a token fits the stream that presents it.
#ifndef SMOOTHD_SERVER_STREAM_STATE_H_
#define SMOOTHD_SERVER_STREAM_STATE_H_

#include <cstdint>
#include <string>

#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::server {

constexpr uint32_t kStreamStateVersion = 1;

// FNV-1a (64 bits) of the config's serialization with its resume fields cleared: equal configs
// give equal fingerprints on every replica and every run.
uint64_t ConfigFingerprint(const v1::StreamConfig& config);

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_STREAM_STATE_H_
