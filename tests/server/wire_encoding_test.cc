// Samples as raw little-endian bytes (SampleEncoding) beside the repeated double fields: the
// same results in every encoding, answered in the one asked for, and bad raw fields refused
// naming the field. The expected numbers come from identities: float64 bytes are the repeated
// doubles' own values; float32 is the float64 result of the float32-rounded input, rounded.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/server/test_server.h"

namespace smoothd::server::testing {
namespace {

std::string F64Bytes(absl::Span<const double> values) {
  std::string bytes(values.size() * 8, '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

std::string F32Bytes(absl::Span<const double> values) {
  std::string bytes;
  for (double v : values) {
    const float f = static_cast<float>(v);
    bytes.append(reinterpret_cast<const char*>(&f), 4);
  }
  return bytes;
}

std::vector<double> FromF64(const std::string& bytes) {
  std::vector<double> out(bytes.size() / 8);
  std::memcpy(out.data(), bytes.data(), out.size() * 8);
  return out;
}

std::vector<double> FromF32(const std::string& bytes) {
  std::vector<double> out;
  for (size_t i = 0; i + 4 <= bytes.size(); i += 4) {
    float f;
    std::memcpy(&f, bytes.data() + i, 4);
    out.push_back(f);
  }
  return out;
}

std::vector<double> RoundedToFloat(absl::Span<const double> values) {
  std::vector<double> out;
  for (double v : values) out.push_back(static_cast<float>(v));
  return out;
}

v1::SmoothClipRequest RawFrames(const std::string& bytes, v1::SampleEncoding encoding) {
  v1::SmoothClipRequest request;
  request.mutable_frames()->set_raw_samples(bytes);
  request.mutable_frames()->set_raw_encoding(encoding);
  return request;
}

// The clip in raw chunks of `frames_per_chunk` frames.
std::vector<v1::SmoothClipRequest> RawClipRequests(const v1::ClipHeader& header,
                                                   absl::Span<const double> samples,
                                                   int64_t frames_per_chunk,
                                                   v1::SampleEncoding encoding) {
  std::vector<v1::SmoothClipRequest> requests = {HeaderRequest(header)};
  const size_t step = static_cast<size_t>(frames_per_chunk * header.channels_size());
  for (size_t first = 0; first < samples.size(); first += step) {
    const absl::Span<const double> part = samples.subspan(first, step);
    requests.push_back(RawFrames(
        encoding == v1::SAMPLE_ENCODING_FLOAT32_LE ? F32Bytes(part) : F64Bytes(part), encoding));
  }
  return requests;
}

// The output of a call answered in raw bytes, with every chunk checked to be raw only.
std::vector<double> RawOutput(const ClipCall& call, v1::SampleEncoding encoding,
                              const std::string& (v1::ClipFrames::*field)() const = nullptr) {
  std::vector<double> out;
  for (const v1::ClipFrames& chunk : call.chunks()) {
    EXPECT_EQ(chunk.raw_encoding(), encoding);
    EXPECT_EQ(chunk.samples_size(), 0) << "a raw response leaves the repeated field empty";
    const std::string& bytes = field == nullptr ? chunk.raw_samples() : (chunk.*field)();
    const std::vector<double> part =
        encoding == v1::SAMPLE_ENCODING_FLOAT32_LE ? FromF32(bytes) : FromF64(bytes);
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

class WireEncodingTest : public ::testing::Test {
 protected:
  TestServer server_;
  const FrameMatrix clip_ = NoisyClip(600, 4);
};

TEST_F(WireEncodingTest, Float64BytesGiveTheRepeatedDoublesResultBitForBit) {
  v1::ClipHeader header = SimpleHeader(4, BSplineSpec(40, 2));
  const ClipCall doubles = RunClip(server_.stub(), header, clip_, 128);
  ASSERT_TRUE(doubles.status.ok()) << StatusText(doubles.status);
  const ClipCall raw = RunClipRequests(
      server_.stub(), RawClipRequests(header, Samples(clip_), 128, v1::SAMPLE_ENCODING_FLOAT64_LE));
  ASSERT_TRUE(raw.status.ok()) << StatusText(raw.status);
  // Answered as the frames came (response_encoding unset): raw float64.
  EXPECT_TRUE(BitwiseEqual(RawOutput(raw, v1::SAMPLE_ENCODING_FLOAT64_LE), doubles.samples()));
  EXPECT_TRUE(
      BitwiseEqual(RawOutput(raw, v1::SAMPLE_ENCODING_FLOAT64_LE, &v1::ClipFrames::raw_velocity),
                   doubles.velocity()));
  EXPECT_TRUE(BitwiseEqual(
      RawOutput(raw, v1::SAMPLE_ENCODING_FLOAT64_LE, &v1::ClipFrames::raw_acceleration),
      doubles.acceleration()));
  EXPECT_EQ(raw.summary().DebugString(), doubles.summary().DebugString());
}

TEST_F(WireEncodingTest, Float32IsTheFloat64ResultOfTheRoundedInputRounded) {
  const v1::ClipHeader header = SimpleHeader(4, KalmanSpec());
  const std::vector<double> rounded = RoundedToFloat(Samples(clip_));
  const ClipCall reference = RunClip(server_.stub(), header, rounded, 100);
  ASSERT_TRUE(reference.status.ok()) << StatusText(reference.status);
  const ClipCall f32 = RunClipRequests(
      server_.stub(), RawClipRequests(header, Samples(clip_), 100, v1::SAMPLE_ENCODING_FLOAT32_LE));
  ASSERT_TRUE(f32.status.ok()) << StatusText(f32.status);
  EXPECT_TRUE(BitwiseEqual(RawOutput(f32, v1::SAMPLE_ENCODING_FLOAT32_LE),
                           RoundedToFloat(reference.samples())));
  // Computed in double: the metrics are those of the widened input, not of a float filter.
  EXPECT_EQ(f32.summary().DebugString(), reference.summary().DebugString());
}

TEST_F(WireEncodingTest, TheResponseEncodingIsTheOneAskedFor) {
  v1::ClipHeader header = SimpleHeader(4, NoneSpec());
  const std::vector<double> samples(Samples(clip_).begin(), Samples(clip_).end());
  for (const v1::SampleEncoding asked :
       {v1::SAMPLE_ENCODING_REPEATED_DOUBLE, v1::SAMPLE_ENCODING_FLOAT32_LE}) {
    header.set_response_encoding(asked);
    const ClipCall call = RunClipRequests(
        server_.stub(), RawClipRequests(header, samples, 50, v1::SAMPLE_ENCODING_FLOAT64_LE));
    ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
    if (asked == v1::SAMPLE_ENCODING_REPEATED_DOUBLE) {
      EXPECT_TRUE(BitwiseEqual(call.samples(), samples));  // `none` returns its input.
      for (const v1::ClipFrames& chunk : call.chunks()) EXPECT_TRUE(chunk.raw_samples().empty());
    } else {
      EXPECT_TRUE(BitwiseEqual(RawOutput(call, asked), RoundedToFloat(samples)));
    }
  }
  // Repeated doubles in, float64 bytes out.
  header.set_response_encoding(v1::SAMPLE_ENCODING_FLOAT64_LE);
  const ClipCall call = RunClip(server_.stub(), header, clip_, 50);
  ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
  EXPECT_TRUE(BitwiseEqual(RawOutput(call, v1::SAMPLE_ENCODING_FLOAT64_LE), samples));
}

TEST_F(WireEncodingTest, NanMarksAGapInRawSamplesAndInfIsRefusedAsInTheRepeatedField) {
  std::vector<double> samples(Samples(clip_).begin(), Samples(clip_).end());
  for (int f = 100; f < 110; ++f) samples[static_cast<size_t>(f * 4 + 1)] = NAN;
  const v1::ClipHeader header = SimpleHeader(4, BSplineSpec(40));
  const ClipCall doubles = RunClip(server_.stub(), header, samples, 64);
  const ClipCall f32 = RunClipRequests(
      server_.stub(), RawClipRequests(header, samples, 64, v1::SAMPLE_ENCODING_FLOAT32_LE));
  ASSERT_TRUE(doubles.status.ok() && f32.status.ok()) << StatusText(f32.status);
  ASSERT_EQ(f32.summary().results(1).gaps_size(), 1);
  EXPECT_EQ(f32.summary().results(1).gaps(0).frame_count(), 10);
  EXPECT_TRUE(std::isfinite(RawOutput(f32, v1::SAMPLE_ENCODING_FLOAT32_LE)[105 * 4 + 1]))
      << "the B-spline fills the gap";

  samples[7 * 4 + 2] = -INFINITY;
  const ClipCall inf = RunClipRequests(
      server_.stub(), RawClipRequests(header, samples, 64, v1::SAMPLE_ENCODING_FLOAT32_LE));
  EXPECT_EQ(inf.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(inf.status.error_message(),
            "frames (chunk 1): sample of frame 7, channel \"c2\" is -Inf: samples must be finite "
            "(NaN marks a missing sample)");
}

TEST_F(WireEncodingTest, BadRawFieldsAreRefusedNamingTheField) {
  const v1::ClipHeader header = SimpleHeader(3, NoneSpec());
  const std::string two_frames = F64Bytes(std::vector<double>(6, 1.0));
  struct Case {
    v1::SmoothClipRequest frames;
    std::string message;
  };
  v1::SmoothClipRequest mixed = RawFrames(two_frames, v1::SAMPLE_ENCODING_FLOAT64_LE);
  mixed.mutable_frames()->add_samples(1.0);
  std::vector<Case> cases = {
      {RawFrames(two_frames.substr(0, 13), v1::SAMPLE_ENCODING_FLOAT64_LE),
       "frames (chunk 1).raw_samples: 13 bytes are not a whole number of 8-byte "
       "SAMPLE_ENCODING_FLOAT64_LE values"},
      {RawFrames(two_frames.substr(0, 40), v1::SAMPLE_ENCODING_FLOAT64_LE),
       "frames (chunk 1): 5 samples are not a whole number of 3-channel frames"},
      {RawFrames(two_frames, v1::SAMPLE_ENCODING_UNSPECIFIED),
       "frames (chunk 1).raw_encoding = SAMPLE_ENCODING_UNSPECIFIED: raw_samples are "
       "SAMPLE_ENCODING_FLOAT64_LE or SAMPLE_ENCODING_FLOAT32_LE"},
      {RawFrames(two_frames, static_cast<v1::SampleEncoding>(7)),
       "frames (chunk 1).raw_encoding = 7: raw_samples are SAMPLE_ENCODING_FLOAT64_LE or "
       "SAMPLE_ENCODING_FLOAT32_LE (an unknown encoding)"},
      {mixed,
       "frames (chunk 1): both samples (1 values) and raw_samples (48 bytes) are set; a message "
       "carries its samples in one of them"},
  };
  for (const Case& c : cases) {
    const ClipCall call = RunClipRequests(server_.stub(), {HeaderRequest(header), c.frames});
    EXPECT_EQ(call.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.message;
    EXPECT_EQ(call.status.error_message(), c.message);
  }
  v1::ClipHeader unknown = header;
  unknown.set_response_encoding(static_cast<v1::SampleEncoding>(9));
  const ClipCall call = RunClipRequests(server_.stub(), {HeaderRequest(unknown)});
  EXPECT_EQ(call.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(call.status.error_message(),
            "header.response_encoding = 9: unknown; one of SAMPLE_ENCODING_UNSPECIFIED (as the "
            "frames came), SAMPLE_ENCODING_REPEATED_DOUBLE, SAMPLE_ENCODING_FLOAT64_LE, "
            "SAMPLE_ENCODING_FLOAT32_LE");
}

TEST_F(WireEncodingTest, ResponseChunksStayUnderTheMessageLimitWhateverTheWidth) {
  // 256 channels (the default max_channels) with velocity and acceleration: 6 KiB a frame in
  // float64, so a chunk holds 170 frames of the 1 MiB budget; float32 holds 341.
  const FrameMatrix wide = NoisyClip(400, 256);
  v1::ClipHeader header = SimpleHeader(256, BSplineSpec(20, 2));
  for (const auto& [encoding, frames_per_chunk] :
       {std::pair{v1::SAMPLE_ENCODING_FLOAT64_LE, 170}, {v1::SAMPLE_ENCODING_FLOAT32_LE, 341}}) {
    header.set_response_encoding(encoding);
    const ClipCall call = RunClip(server_.stub(), header, wide, 50);
    ASSERT_TRUE(call.status.ok()) << StatusText(call.status);
    const std::vector<v1::ClipFrames> chunks = call.chunks();
    ASSERT_FALSE(chunks.empty());
    EXPECT_EQ(chunks[0].frame_count(), frames_per_chunk);
    for (const v1::ClipFrames& chunk : chunks) {
      EXPECT_LE(chunk.ByteSizeLong(), size_t{1} << 20);
    }
  }
}

TEST_F(WireEncodingTest, StreamsAnswerEachRequestInItsEncodingOrTheConfiguredOne) {
  v1::StreamConfig config;
  for (int c = 0; c < 2; ++c) {
    *config.add_channels() = MakeChannel(absl::StrCat("c", c), v1::CHANNEL_KIND_OTHER);
  }
  config.set_frame_rate(120);
  *config.mutable_filter() = KalmanSpec();
  const std::vector<double> samples = {0.5, -1.25, 0.625, -1.0, 0.75, -0.875};

  // The reference: repeated doubles in and out.
  std::vector<v1::StreamFilterRequest> requests = {ConfigRequest(config)};
  for (uint64_t s = 0; s < 3; ++s) {
    requests.push_back(StreamFramesRequest(s, absl::MakeConstSpan(samples).subspan(2 * s, 2)));
  }
  const StreamRun reference = RunStreamRequests(server_.stub(), requests);
  ASSERT_TRUE(reference.status.ok()) << StatusText(reference.status);
  std::vector<double> want;
  for (int s = 0; s < 3; ++s) {
    const auto& out = reference.responses[static_cast<size_t>(s)].frames().samples();
    want.insert(want.end(), out.begin(), out.end());
  }

  // Request 0 repeated, 1 float64 bytes, 2 float32 bytes (the values are exact in float).
  for (uint64_t s = 1; s < 3; ++s) {
    v1::StreamFrames* f = requests[s + 1].mutable_frames();
    const absl::Span<const double> part = absl::MakeConstSpan(samples).subspan(2 * s, 2);
    f->clear_samples();
    f->set_raw_encoding(s == 1 ? v1::SAMPLE_ENCODING_FLOAT64_LE : v1::SAMPLE_ENCODING_FLOAT32_LE);
    f->set_raw_samples(s == 1 ? F64Bytes(part) : F32Bytes(part));
  }
  const StreamRun mixed = RunStreamRequests(server_.stub(), requests);
  ASSERT_TRUE(mixed.status.ok()) << StatusText(mixed.status);
  ASSERT_EQ(mixed.responses.size(), 4u);
  const v1::StreamFrames& r0 = mixed.responses[0].frames();
  const v1::StreamFrames& r1 = mixed.responses[1].frames();
  const v1::StreamFrames& r2 = mixed.responses[2].frames();
  EXPECT_TRUE(BitwiseEqual(std::vector<double>(r0.samples().begin(), r0.samples().end()),
                           absl::MakeConstSpan(want).subspan(0, 2)));
  EXPECT_EQ(r1.raw_encoding(), v1::SAMPLE_ENCODING_FLOAT64_LE);
  EXPECT_TRUE(BitwiseEqual(FromF64(r1.raw_samples()), absl::MakeConstSpan(want).subspan(2, 2)));
  EXPECT_EQ(r2.raw_encoding(), v1::SAMPLE_ENCODING_FLOAT32_LE);
  EXPECT_TRUE(BitwiseEqual(FromF32(r2.raw_samples()),
                           RoundedToFloat(absl::MakeConstSpan(want).subspan(4, 2))));

  // Configured: every response in float64 bytes, whatever the request's encoding.
  requests[0].mutable_config()->set_response_encoding(v1::SAMPLE_ENCODING_FLOAT64_LE);
  const StreamRun configured = RunStreamRequests(server_.stub(), requests);
  ASSERT_TRUE(configured.status.ok()) << StatusText(configured.status);
  std::vector<double> got;
  for (int s = 0; s < 3; ++s) {
    const v1::StreamFrames& f = configured.responses[static_cast<size_t>(s)].frames();
    EXPECT_EQ(f.raw_encoding(), v1::SAMPLE_ENCODING_FLOAT64_LE);
    EXPECT_EQ(f.samples_size(), 0);
    const std::vector<double> part = FromF64(f.raw_samples());
    got.insert(got.end(), part.begin(), part.end());
  }
  EXPECT_TRUE(BitwiseEqual(got, want));

  // A raw field that is not whole frames names the request.
  std::vector<v1::StreamFilterRequest> bad = {ConfigRequest(config), requests[2]};
  bad[1].mutable_frames()->set_raw_samples(F64Bytes(std::vector<double>(3, 0.0)));
  const StreamRun refused = RunStreamRequests(server_.stub(), bad);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(refused.status.error_message(),
            "frames (sequence 1): 3 samples are not one or more whole 2-channel frames");
}

TEST_F(WireEncodingTest, CapabilitiesListTheEncodings) {
  grpc::ClientContext context;
  SetDeadline(context);
  v1::Capabilities caps;
  ASSERT_TRUE(server_.stub().GetCapabilities(&context, {}, &caps).ok());
  ASSERT_EQ(caps.sample_encodings_size(), 3);
  EXPECT_EQ(caps.sample_encodings(0), v1::SAMPLE_ENCODING_REPEATED_DOUBLE);
  EXPECT_EQ(caps.sample_encodings(1), v1::SAMPLE_ENCODING_FLOAT64_LE);
  EXPECT_EQ(caps.sample_encodings(2), v1::SAMPLE_ENCODING_FLOAT32_LE);
}

}  // namespace
}  // namespace smoothd::server::testing
