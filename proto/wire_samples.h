// Samples as they travel: a message's repeated double field, or its raw little-endian bytes
// (SampleEncoding), read into doubles and written back in the encoding the client wants. The
// one place that knows how samples are encoded; the sessions see spans of doubles.
#ifndef SMOOTHD_PROTO_WIRE_SAMPLES_H_
#define SMOOTHD_PROTO_WIRE_SAMPLES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "google/protobuf/repeated_field.h"
#include "smoothd/v1/smoothd.pb.h"

namespace smoothd::wire {

// Bytes a value takes in `encoding` (a known one).
int64_t ValueBytes(v1::SampleEncoding encoding);

// The encodings this server reads and writes (GetCapabilities).
std::vector<v1::SampleEncoding> SupportedEncodings();

// A response encoding a client asked for (`field`: "header.response_encoding"): a known value.
absl::Status CheckResponseEncoding(int encoding, absl::string_view field);

// One message's samples, as doubles.
class WireSamples {
 public:
  // From `doubles` or `raw` in `raw_encoding`, never both. `message` names the message in
  // errors ("frames (chunk 3)"); it is asked only when there is one. +-Inf is left to the caller,
  // whose message names the frame and the channel. Raw bytes are decoded into `scratch` when given
  // (a caller reading many messages reuses one buffer, and its pages), else into the WireSamples
  // itself; the values then live as long as the buffer.
  static absl::StatusOr<WireSamples> Read(const google::protobuf::RepeatedField<double>& doubles,
                                          const std::string& raw, int raw_encoding,
                                          absl::FunctionRef<std::string()> message,
                                          std::vector<double>* scratch = nullptr);

  // REPEATED_DOUBLE, FLOAT64_LE or FLOAT32_LE; UNSPECIFIED for a message without samples.
  v1::SampleEncoding encoding() const { return encoding_; }
  absl::Span<const double> values() const { return values_; }

 private:
  v1::SampleEncoding encoding_ = v1::SAMPLE_ENCODING_UNSPECIFIED;
  absl::Span<const double> values_;  // The repeated field's own, the scratch's or decoded_.
  std::vector<double> decoded_;
};

// Where a message's samples go in each encoding.
struct SampleFields {
  google::protobuf::RepeatedField<double>* doubles;
  std::string* raw;
};

// Writes `values` into the field of `encoding` (REPEATED_DOUBLE or a raw one), replacing what
// was there; the other field is cleared.
void WriteSamples(absl::Span<const double> values, v1::SampleEncoding encoding, SampleFields out);

}  // namespace smoothd::wire

#endif  // SMOOTHD_PROTO_WIRE_SAMPLES_H_
