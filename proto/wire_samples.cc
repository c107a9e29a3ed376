#include "proto/wire_samples.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_format.h"

namespace smoothd::wire {

// The raw encodings are little-endian; so is every machine smoothd is built for (x86-64,
// arm64), where they are the host's own doubles and floats, copied without a swap.
static_assert(std::endian::native == std::endian::little,
              "raw samples are read and written as the host's own doubles and floats");
static_assert(sizeof(double) == 8 && sizeof(float) == 4);

int64_t ValueBytes(v1::SampleEncoding encoding) {
  return encoding == v1::SAMPLE_ENCODING_FLOAT32_LE ? 4 : 8;
}

std::vector<v1::SampleEncoding> SupportedEncodings() {
  return {v1::SAMPLE_ENCODING_REPEATED_DOUBLE, v1::SAMPLE_ENCODING_FLOAT64_LE,
          v1::SAMPLE_ENCODING_FLOAT32_LE};
}

namespace {

std::string EncodingName(int encoding) {
  return v1::SampleEncoding_IsValid(encoding)
             ? v1::SampleEncoding_Name(static_cast<v1::SampleEncoding>(encoding))
             : absl::StrFormat("%d", encoding);
}

}  // namespace

absl::Status CheckResponseEncoding(int encoding, absl::string_view field) {
  if (v1::SampleEncoding_IsValid(encoding)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrFormat(
      "%s = %d: unknown; one of SAMPLE_ENCODING_UNSPECIFIED (as the frames came), "
      "SAMPLE_ENCODING_REPEATED_DOUBLE, SAMPLE_ENCODING_FLOAT64_LE, SAMPLE_ENCODING_FLOAT32_LE",
      field, encoding));
}

absl::StatusOr<WireSamples> WireSamples::Read(
    const google::protobuf::RepeatedField<double>& doubles, const std::string& raw,
    int raw_encoding, absl::FunctionRef<std::string()> message, std::vector<double>* scratch) {
  WireSamples samples;
  const bool raw_encoding_set = raw_encoding != v1::SAMPLE_ENCODING_UNSPECIFIED;
  if (raw.empty() && !raw_encoding_set) {
    if (!doubles.empty()) samples.encoding_ = v1::SAMPLE_ENCODING_REPEATED_DOUBLE;
    samples.values_ = absl::MakeConstSpan(doubles.data(), doubles.size());
    return samples;
  }
  if (raw_encoding != v1::SAMPLE_ENCODING_FLOAT64_LE &&
      raw_encoding != v1::SAMPLE_ENCODING_FLOAT32_LE) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.raw_encoding = %s: raw_samples are SAMPLE_ENCODING_FLOAT64_LE or "
                        "SAMPLE_ENCODING_FLOAT32_LE%s",
                        message(), EncodingName(raw_encoding),
                        v1::SampleEncoding_IsValid(raw_encoding) ? "" : " (an unknown encoding)"));
  }
  if (!doubles.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s: both samples (%d values) and raw_samples (%d bytes) are set; a message carries "
        "its samples in one of them",
        message(), doubles.size(), raw.size()));
  }
  const auto encoding = static_cast<v1::SampleEncoding>(raw_encoding);
  const int64_t size = ValueBytes(encoding);
  const int64_t bytes = static_cast<int64_t>(raw.size());
  if (bytes % size != 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s.raw_samples: %d bytes are not a whole number of %d-byte %s values",
                        message(), bytes, size, EncodingName(encoding)));
  }
  samples.encoding_ = encoding;
  std::vector<double>& decoded = scratch != nullptr ? *scratch : samples.decoded_;
  decoded.resize(static_cast<size_t>(bytes / size));
  if (encoding == v1::SAMPLE_ENCODING_FLOAT64_LE) {
    // memcpy, not a cast: the string's bytes need not be aligned for doubles.
    std::memcpy(decoded.data(), raw.data(), raw.size());
  } else {
    const char* in = raw.data();
    for (double& v : decoded) {
      float f;
      std::memcpy(&f, in, sizeof f);
      in += sizeof f;
      v = f;
    }
  }
  samples.values_ = decoded;
  return samples;
}

void WriteSamples(absl::Span<const double> values, v1::SampleEncoding encoding, SampleFields out) {
  if (encoding != v1::SAMPLE_ENCODING_FLOAT64_LE && encoding != v1::SAMPLE_ENCODING_FLOAT32_LE) {
    out.raw->clear();
    out.doubles->Resize(static_cast<int>(values.size()), 0.0);
    if (!values.empty()) {
      std::memcpy(out.doubles->mutable_data(), values.data(), values.size() * sizeof(double));
    }
    return;
  }
  out.doubles->Clear();
  if (encoding == v1::SAMPLE_ENCODING_FLOAT64_LE) {
    out.raw->resize(values.size() * sizeof(double));
    if (!values.empty()) std::memcpy(out.raw->data(), values.data(), out.raw->size());
    return;
  }
  out.raw->resize(values.size() * sizeof(float));
  char* dst = out.raw->data();
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  for (double v : values) {
    // Rounded to the nearest float; beyond float's largest value, +-Inf (the cast alone is
    // undefined there).
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const float f = std::isnan(v) || std::fabs(v) <= kFloatMax ? static_cast<float>(v)
                    : v > 0                                    ? kInf
                                                               : -kInf;
    std::memcpy(dst, &f, sizeof f);
    dst += sizeof f;
  }
}

}  // namespace smoothd::wire
