#include "tests/reliability/load_clients.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/filters/kalman.h"

namespace smoothd::reliability {
namespace {

using Clock = std::chrono::steady_clock;

// splitmix64: a deterministic jitter, cheap enough to compute per sample on the fly.
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Slow sinusoids in degrees plus +-0.5 of jitter, like joint angles (bench/load.cc's signal).
double Sample(uint32_t seed, int64_t frame, int channel) {
  const uint64_t bits = Mix((uint64_t{seed} << 48) ^ (static_cast<uint64_t>(frame) << 12) ^
                            static_cast<uint64_t>(channel));
  const double jitter = static_cast<double>(bits >> 11) * 0x1.0p-53 - 0.5;
  return 40.0 * std::sin(0.01 * static_cast<double>(frame) * (1.0 + 0.1 * channel) + seed) + jitter;
}

void Hash(uint64_t& h, const google::protobuf::RepeatedField<double>& values) {
  for (double v : values) {
    uint64_t bits = std::bit_cast<uint64_t>(v);
    for (int b = 0; b < 8; ++b, bits >>= 8) {
      h = (h ^ (bits & 0xff)) * 0x100000001b3ULL;
    }
  }
}

// 44 joints of 3 rotations, as a BVH skeleton's channels.
std::string ChannelName(int c) {
  static constexpr const char* kAxes[] = {".X", ".Y", ".Z"};
  return absl::StrCat("joint", c / 3, kAxes[c % 3]);
}

}  // namespace

std::string CodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {"OK",
                                           "CANCELLED",
                                           "UNKNOWN",
                                           "INVALID_ARGUMENT",
                                           "DEADLINE_EXCEEDED",
                                           "NOT_FOUND",
                                           "ALREADY_EXISTS",
                                           "PERMISSION_DENIED",
                                           "RESOURCE_EXHAUSTED",
                                           "FAILED_PRECONDITION",
                                           "ABORTED",
                                           "OUT_OF_RANGE",
                                           "UNIMPLEMENTED",
                                           "INTERNAL",
                                           "UNAVAILABLE",
                                           "DATA_LOSS",
                                           "UNAUTHENTICATED"};
  const int c = static_cast<int>(code);
  return c >= 0 && c <= 16 ? kNames[c] : absl::StrCat("CODE_", c);
}

StreamOutcome RunKalmanStream(v1::Smoothd::Stub& stub, const StreamLoad& load,
                              const std::atomic<bool>& stop) {
  StreamOutcome out;
  std::vector<ScalarKalman> reference;
  for (int c = 0; c < load.channels; ++c) reference.push_back(*ScalarKalman::Create({}));

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + load.deadline);
  auto stream = stub.StreamFilter(&context);
  v1::StreamFilterRequest request;
  v1::StreamConfig* config = request.mutable_config();
  for (int c = 0; c < load.channels; ++c) {
    v1::Channel* channel = config->add_channels();
    channel->set_name(ChannelName(c));
    channel->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
  }
  config->set_frame_rate(load.rate_hz > 0 ? load.rate_hz : 120.0);
  config->mutable_filter()->mutable_kalman();  // Every parameter at its default.
  bool open = stream->Write(request);

  v1::StreamFilterResponse response;
  const Clock::time_point begin = Clock::now();
  std::vector<double> expected(static_cast<size_t>(load.channels));
  while (open && !stop.load()) {
    if (load.rate_hz > 0) {
      std::this_thread::sleep_until(
          begin + std::chrono::nanoseconds(
                      static_cast<int64_t>(1e9 * static_cast<double>(out.sent) / load.rate_hz)));
    }
    const uint64_t sequence = static_cast<uint64_t>(out.sent) + 1;
    request.Clear();
    v1::StreamFrames* frames = request.mutable_frames();
    frames->set_sequence(sequence);
    frames->set_timestamp(static_cast<double>(out.sent) / 120.0);
    frames->mutable_samples()->Resize(load.channels, 0.0);
    for (int c = 0; c < load.channels; ++c) {
      const double x = Sample(load.seed, out.sent, c);
      frames->set_samples(c, x);
      expected[static_cast<size_t>(c)] = reference[static_cast<size_t>(c)].Filter(x);
    }
    if (!stream->Write(request)) break;
    ++out.sent;
    if (!stream->Read(&response)) break;
    const v1::StreamFrames& got = response.frames();
    bool right = response.has_frames() && got.sequence() == sequence && got.frame_count() == 1 &&
                 got.samples_size() == load.channels;
    for (int c = 0; right && c < load.channels; ++c) {
      right = std::bit_cast<uint64_t>(got.samples(c)) ==
              std::bit_cast<uint64_t>(expected[static_cast<size_t>(c)]);
    }
    if (right) {
      ++out.answered;
    } else if (out.wrong++ == 0) {
      out.first_wrong = absl::StrFormat("request %d: got %s", sequence,
                                        response.ShortDebugString().substr(0, 200));
    }
  }
  // Half-close (a no-op on a broken stream) and read what is left: the summary, normally.
  stream->WritesDone();
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      out.summary = true;
      out.summary_frames = response.summary().frames();
      out.summary_requests = response.summary().requests();
    } else if (out.wrong++ == 0) {
      out.first_wrong =
          "a frames response after the last request: " + response.ShortDebugString().substr(0, 200);
    }
  }
  out.status = stream->Finish();
  return out;
}

std::vector<v1::SmoothClipRequest> ClipRequests(const ClipLoad& load) {
  std::vector<v1::SmoothClipRequest> requests(1);
  v1::ClipHeader* header = requests[0].mutable_header();
  for (int c = 0; c < load.channels; ++c) {
    v1::Channel* channel = header->add_channels();
    channel->set_name(ChannelName(c));
    channel->set_kind(v1::CHANNEL_KIND_ROTATION_DEGREES);
  }
  header->set_frame_rate(120.0);
  if (load.declare_frame_count) header->set_frame_count(load.frames);
  header->mutable_filter()->mutable_bspline()->set_control_points_per_second(
      load.control_points_per_second);
  header->mutable_filter()->mutable_bspline()->set_derivatives(load.derivatives);
  for (int64_t first = 0; first < load.frames; first += load.chunk_frames) {
    const int64_t count = std::min(load.chunk_frames, load.frames - first);
    auto* samples = requests.emplace_back().mutable_frames()->mutable_samples();
    samples->Reserve(static_cast<int>(count * load.channels));
    for (int64_t f = first; f < first + count; ++f) {
      for (int c = 0; c < load.channels; ++c) samples->Add(Sample(load.seed, f, c));
    }
  }
  return requests;
}

ClipOutcome RunClip(v1::Smoothd::Stub& stub, const std::vector<v1::SmoothClipRequest>& requests,
                    std::chrono::milliseconds deadline) {
  ClipOutcome out;
  out.hash = 0xcbf29ce484222325ULL;
  const int64_t channels = requests[0].header().channels_size();
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + deadline);
  auto stream = stub.SmoothClip(&context);
  for (const v1::SmoothClipRequest& request : requests) {
    if (!stream->Write(request)) break;  // The server has ended the call: Finish says why.
  }
  stream->WritesDone();
  v1::SmoothClipResponse response;
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      if (out.summary) out.contiguous = false;  // A second summary.
      out.summary = true;
      out.summary_frames = response.summary().frames();
      out.summary_channels = response.summary().results_size();
      continue;
    }
    const v1::ClipFrames& chunk = response.frames();
    if (out.summary || chunk.first_frame() != out.frames_back ||
        chunk.samples_size() != chunk.frame_count() * channels) {
      out.contiguous = false;
    }
    out.frames_back += chunk.frame_count();
    Hash(out.hash, chunk.samples());
  }
  out.status = stream->Finish();
  return out;
}

ClipLoopOutcome RunClipLoop(v1::Smoothd::Stub& stub, const ClipLoad& load,
                            const std::vector<v1::SmoothClipRequest>& requests,
                            uint64_t reference_hash, const std::atomic<bool>& stop,
                            bool stop_on_failure) {
  ClipLoopOutcome out;
  while (!stop.load()) {
    const ClipOutcome call = RunClip(stub, requests, std::chrono::seconds(60));
    ++out.calls;
    if (!call.status.ok()) {
      ++out.failures[CodeName(call.status.error_code())];
      if (out.first_failure.empty()) {
        out.first_failure = CodeName(call.status.error_code()) + ": " + call.status.error_message();
        out.first_failure_at = Clock::now();
      }
      if (stop_on_failure) break;
    } else if (!call.Complete(load)) {
      ++out.truncated;
      if (out.first_failure.empty()) {
        out.first_failure = absl::StrFormat(
            "OK but incomplete: %d frames back of %d, contiguous %d, summary %d (%d frames, %d "
            "channels)",
            call.frames_back, load.frames, call.contiguous, call.summary, call.summary_frames,
            call.summary_channels);
      }
    } else if (call.hash != reference_hash) {
      ++out.mismatched;
    } else {
      ++out.complete;
    }
  }
  return out;
}

}  // namespace smoothd::reliability
