// Large SmoothClip calls for the overload test (overload_test.cc), each with the answer it must
// get, and a client that checks every sample of that answer as it arrives; and the retry hint
// of a refusal, read from the status details the way any client reads them.
//
// Header-only: tests/reliability/CMakeLists.txt builds the harness from a fixed list of files
// and globs only *_test.cc, so a helper of one test lives in a header that test includes.
#ifndef SMOOTHD_TESTS_RELIABILITY_OVERLOAD_CLIPS_H_
#define SMOOTHD_TESTS_RELIABILITY_OVERLOAD_CLIPS_H_

#include <algorithm>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "google/protobuf/any.pb.h"
#include "google/protobuf/duration.pb.h"
#include "google/protobuf/unknown_field_set.h"
#include "grpcpp/grpcpp.h"
#include "smoothd/v1/smoothd.grpc.pb.h"

namespace smoothd::reliability {

static_assert(std::endian::native == std::endian::little,
              "raw float64 samples are memcpy'd: SAMPLE_ENCODING_FLOAT64_LE is little-endian");

// ---------------------------------------------------------------------------------------------
// The retry hint

// RetryInfo.retry_delay, in seconds, from a status's binary details: a serialized
// google.rpc.Status (1: code, 2: message, 3: repeated Any) holding an Any of type
// type.googleapis.com/google.rpc.RetryInfo (1: google.protobuf.Duration retry_delay). Read
// with protobuf's wire-format reader from the published field numbers, not with generated
// classes: what is checked is the trailer as any client reads it. nullopt when there is no
// such detail, when the details do not parse, or when their code is not the status's own.
inline std::optional<double> RetryDelaySeconds(const grpc::Status& status) {
  google::protobuf::UnknownFieldSet rpc_status;
  if (status.error_details().empty() || !rpc_status.ParseFromString(status.error_details())) {
    return std::nullopt;
  }
  std::optional<double> delay;
  for (int i = 0; i < rpc_status.field_count(); ++i) {
    const google::protobuf::UnknownField& field = rpc_status.field(i);
    if (field.number() == 1 && field.type() == google::protobuf::UnknownField::TYPE_VARINT &&
        static_cast<int>(field.varint()) != static_cast<int>(status.error_code())) {
      return std::nullopt;
    }
    if (field.number() != 3 ||
        field.type() != google::protobuf::UnknownField::TYPE_LENGTH_DELIMITED) {
      continue;
    }
    google::protobuf::Any any;
    if (!any.ParseFromString(field.length_delimited()) ||
        any.type_url() != "type.googleapis.com/google.rpc.RetryInfo") {
      continue;
    }
    google::protobuf::UnknownFieldSet retry_info;
    if (!retry_info.ParseFromString(any.value())) return std::nullopt;
    delay = 0.0;  // retry_delay absent: retry at once.
    for (int j = 0; j < retry_info.field_count(); ++j) {
      const google::protobuf::UnknownField& info = retry_info.field(j);
      google::protobuf::Duration duration;
      if (info.number() == 1 &&
          info.type() == google::protobuf::UnknownField::TYPE_LENGTH_DELIMITED &&
          duration.ParseFromString(info.length_delimited())) {
        delay = static_cast<double>(duration.seconds()) + 1e-9 * duration.nanos();
      }
    }
  }
  return delay;
}

// ---------------------------------------------------------------------------------------------
// The clips

enum class ClipKind {
  kBSplineDeclared,  // frame_count declared: fitted as the chunks arrive.
  kBSplineBuffered,  // frame_count 0: buffered, then fitted.
  kMovingAverage,    // Centered (not causal): buffered whatever the header says; frame_count 0.
  kNone,             // Causal: answered as the frames arrive; frame_count declared.
};

inline const char* KindName(ClipKind kind) {
  switch (kind) {
    case ClipKind::kBSplineDeclared:
      return "bspline (frame_count declared)";
    case ClipKind::kBSplineBuffered:
      return "bspline (buffered)";
    case ClipKind::kMovingAverage:
      return "moving_average (buffered)";
    case ClipKind::kNone:
      return "none (frame_count declared)";
  }
  return "?";
}

// The B-spline's control points a second (the bench's and load_clients.h's choice: frames / 10
// at 120 Hz) and the centered moving average's window.
inline constexpr double kControlPointsPerSecond = 12.0;
inline constexpr int kMovingAverageWindow = 5;
// Frames a request: about 1 MiB of raw float64, as smoothctl and smoothd_load send.
inline int64_t ChunkFrames(int64_t channels) { return std::max<int64_t>(1, 131072 / channels); }

struct ClipShape {
  int64_t frames = 0;
  int64_t channels = 0;
  double frame_rate = 120.0;
};

// Marker coordinates in millimetres: a slow sinusoid per channel (0.2-1.5 Hz, 300 mm) plus a
// uniform jitter of +-0.5 mm from splitmix64, so that every clip (seed) and channel differs and
// a sample that went to the wrong call or place shows.
inline std::vector<double> MarkerSignal(const ClipShape& shape, uint32_t seed) {
  std::vector<double> samples(static_cast<size_t>(shape.frames * shape.channels));
  for (int64_t f = 0; f < shape.frames; ++f) {
    const double t = static_cast<double>(f) / shape.frame_rate;
    for (int64_t c = 0; c < shape.channels; ++c) {
      uint64_t x =
          (uint64_t{seed} << 40) ^ (static_cast<uint64_t>(f) << 12) ^ static_cast<uint64_t>(c);
      x += 0x9e3779b97f4a7c15ULL;
      x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
      x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
      x ^= x >> 31;
      const double jitter = static_cast<double>(x >> 11) * 0x1.0p-53 - 0.5;
      const double hz = 0.2 + 1.3 * static_cast<double>(c) / static_cast<double>(shape.channels);
      samples[static_cast<size_t>(f * shape.channels + c)] =
          300.0 * std::sin(2.0 * std::numbers::pi * hz * t + seed + c) + jitter;
    }
  }
  return samples;
}

inline std::string MarkerChannelName(int64_t c) {
  return absl::StrFormat("marker%02d.%c", c / 3, "XYZ"[c % 3]);
}

// The header and the chunks of one clip (raw float64), built once, sent by every call of it.
inline std::vector<v1::SmoothClipRequest> SmoothClipRequests(ClipKind kind, const ClipShape& shape,
                                                             const std::vector<double>& samples) {
  std::vector<v1::SmoothClipRequest> requests(1);
  v1::ClipHeader* header = requests[0].mutable_header();
  for (int64_t c = 0; c < shape.channels; ++c) {
    v1::Channel* channel = header->add_channels();
    channel->set_name(MarkerChannelName(c));
    channel->set_kind(v1::CHANNEL_KIND_POSITION);
  }
  header->set_frame_rate(shape.frame_rate);
  v1::FilterSpec* filter = header->mutable_filter();
  switch (kind) {
    case ClipKind::kBSplineDeclared:
    case ClipKind::kBSplineBuffered:
      filter->mutable_bspline()->set_control_points_per_second(kControlPointsPerSecond);
      break;
    case ClipKind::kMovingAverage:
      filter->mutable_moving_average()->set_window(kMovingAverageWindow);
      filter->mutable_moving_average()->set_type(v1::WINDOW_TYPE_CENTERED);
      break;
    case ClipKind::kNone:
      filter->mutable_none();
      break;
  }
  if (kind == ClipKind::kBSplineDeclared || kind == ClipKind::kNone) {
    header->set_frame_count(shape.frames);
  }
  const int64_t chunk = ChunkFrames(shape.channels);
  for (int64_t first = 0; first < shape.frames; first += chunk) {
    const int64_t count = std::min(chunk, shape.frames - first);
    v1::FrameChunk* frames = requests.emplace_back().mutable_frames();
    frames->set_raw_encoding(v1::SAMPLE_ENCODING_FLOAT64_LE);
    frames->set_raw_samples(
        std::string(reinterpret_cast<const char*>(samples.data() + first * shape.channels),
                    static_cast<size_t>(count * shape.channels) * sizeof(double)));
  }
  return requests;
}

// ---------------------------------------------------------------------------------------------
// A call, checked sample by sample

struct ClipCall {
  grpc::Status status;
  int64_t frames_back = 0;
  bool in_order = true;  // Chunks follow on (first_frame, sizes), one summary, last.
  bool summary = false;
  int64_t summary_frames = -1;
  int64_t summary_channels = -1;
  int64_t mismatches = 0;  // Output samples whose bits are not the expected ones.
  std::string first_mismatch;

  // OK, every frame back in order with the expected bits, and the summary counting them.
  bool Exact(const ClipShape& shape) const {
    return status.ok() && in_order && frames_back == shape.frames && mismatches == 0 && summary &&
           summary_frames == shape.frames && summary_channels == shape.channels;
  }
  // Refused before any of the clip was answered, with a hint to come back.
  bool RefusedWithRetryInfo() const {
    return status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
           RetryDelaySeconds(status).has_value() && frames_back == 0 && !summary;
  }
};

// Sends `requests`, then reads every response, from one thread (as smoothctl smooth does; the
// contract lets a causal clip's answer be read after the last write as well as during it).
// Reading from a second thread while writing was tried, and under this load wedged gRPC 1.51's
// synchronous client: a writer blocked in WritesDone and a reader in Read, minutes past the
// deadline and past a TryCancel, even once the server was killed. Each response's samples are
// compared, bit for bit, with `expected` (frames x channels, frame-major), when given, as they
// arrive, and appended to `received`, when given.
inline ClipCall CallSmoothClip(v1::Smoothd::Stub& stub,
                               const std::vector<v1::SmoothClipRequest>& requests,
                               const ClipShape& shape, std::chrono::seconds deadline,
                               const std::vector<double>* expected,
                               std::vector<double>* received = nullptr) {
  ClipCall out;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + deadline);
  auto stream = stub.SmoothClip(&context);
  for (const v1::SmoothClipRequest& request : requests) {
    if (!stream->Write(request)) break;  // The server ended the call: Finish says why.
  }
  stream->WritesDone();
  v1::SmoothClipResponse response;
  while (stream->Read(&response)) {
    if (response.has_summary()) {
      if (out.summary) out.in_order = false;
      out.summary = true;
      out.summary_frames = response.summary().frames();
      out.summary_channels = response.summary().results_size();
      continue;
    }
    const v1::ClipFrames& chunk = response.frames();
    const int64_t values = chunk.frame_count() * shape.channels;
    const bool raw = !chunk.raw_samples().empty();
    if (out.summary || chunk.first_frame() != out.frames_back || chunk.frame_count() <= 0 ||
        out.frames_back + chunk.frame_count() > shape.frames ||
        (raw ? chunk.raw_encoding() != v1::SAMPLE_ENCODING_FLOAT64_LE ||
                   static_cast<int64_t>(chunk.raw_samples().size()) !=
                       values * static_cast<int64_t>(sizeof(double))
             : chunk.samples_size() != values)) {
      out.in_order = false;
      break;
    }
    const double* want =
        expected != nullptr ? expected->data() + out.frames_back * shape.channels : nullptr;
    for (int64_t i = 0; i < values; ++i) {
      double got;
      if (raw) {
        std::memcpy(&got, chunk.raw_samples().data() + i * sizeof(double), sizeof(double));
      } else {
        got = chunk.samples(static_cast<int>(i));
      }
      if (received != nullptr) received->push_back(got);
      if (want != nullptr && std::bit_cast<uint64_t>(got) != std::bit_cast<uint64_t>(want[i]) &&
          out.mismatches++ == 0) {
        out.first_mismatch =
            absl::StrFormat("frame %d channel %d: %.17g, expected %.17g",
                            out.frames_back + i / shape.channels, i % shape.channels, got, want[i]);
      }
    }
    out.frames_back += chunk.frame_count();
  }
  if (!out.in_order) context.TryCancel();  // Stop reading a malformed answer; Finish says so.
  out.status = stream->Finish();
  return out;
}

// ---------------------------------------------------------------------------------------------
// Files

// A CSV clip (smoothctl's format: a time column, then a column a channel) of `samples`.
inline void WriteCsvClip(const std::string& path, const ClipShape& shape,
                         const std::vector<double>& samples) {
  std::string text = "time";
  for (int64_t c = 0; c < shape.channels; ++c) absl::StrAppend(&text, ",", MarkerChannelName(c));
  text += "\n";
  char cell[64];
  for (int64_t f = 0; f < shape.frames; ++f) {
    text += absl::StrFormat("%.6f", static_cast<double>(f) / shape.frame_rate);
    for (int64_t c = 0; c < shape.channels; ++c) {
      cell[0] = ',';
      const auto end = std::to_chars(cell + 1, cell + sizeof(cell),
                                     samples[static_cast<size_t>(f * shape.channels + c)],
                                     std::chars_format::fixed, 4);
      text.append(cell, end.ptr);
    }
    text += "\n";
  }
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace smoothd::reliability

#endif  // SMOOTHD_TESTS_RELIABILITY_OVERLOAD_CLIPS_H_
