// StreamFilter's whole lifecycle on arbitrary requests: StreamSession::OnRequest for each
// (checking every answer against its request), then Finish.
//
// Input: StreamFilterRequest messages, each preceded by its length as a varint (protobuf's
// length-delimited framing; tests/fuzz/make_seeds.py writes the seeds). A record that does not
// parse is skipped.
#include <cstddef>
#include <cstdint>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "proto/wire_samples.h"
#include "server/limits.h"
#include "server/stream_session.h"
#include "smoothd/v1/smoothd.pb.h"
#include "tests/fuzz/fuzz_session_util.h"
#include "tests/fuzz/fuzz_util.h"

namespace smoothd::fuzz {
namespace {

void Run(const uint8_t* data, size_t size) {
  server::StreamSession session(FuzzLimits());
  v1::StreamFilterResponse response;  // Reused, as the service does.
  int64_t requests = 0, frames = 0;
  bool configured = false;
  for (absl::string_view record : DelimitedRecords(data, size, 256)) {
    v1::StreamFilterRequest request;
    if (!request.ParseFromArray(record.data(), static_cast<int>(record.size()))) continue;
    bool answered = true;
    const absl::Status s = session.OnRequest(request, response, answered);
    if (!s.ok()) {
      SMOOTHD_FUZZ_CHECK(ClientErrorCode(s.code(), false), s.ToString());
      SMOOTHD_FUZZ_CHECK(!s.message().empty(), "an error names its field");
      SMOOTHD_FUZZ_CHECK(!answered, "answered a refused request");
      return;
    }
    if (request.has_config()) {
      SMOOTHD_FUZZ_CHECK(!answered, "the configuration has no answer");
      configured = true;
      continue;
    }
    SMOOTHD_FUZZ_CHECK(configured && answered, "frames accepted but not answered");
    const v1::StreamFrames& in = request.frames();
    const v1::StreamFrames& out = response.frames();
    SMOOTHD_FUZZ_CHECK(out.sequence() == in.sequence(), "sequence echoed");
    SMOOTHD_FUZZ_CHECK(out.timestamp() == in.timestamp() ||
                           (in.timestamp() != in.timestamp() && out.timestamp() != out.timestamp()),
                       "timestamp echoed");
    SMOOTHD_FUZZ_CHECK(out.frame_count() >= 1, absl::StrCat(out.frame_count()));
    const auto in_values = wire::WireSamples::Read(
        in.samples(), in.raw_samples(), in.raw_encoding(), [] { return std::string("in"); });
    const auto out_values = wire::WireSamples::Read(
        out.samples(), out.raw_samples(), out.raw_samples().empty() ? 0 : out.raw_encoding(),
        [] { return std::string("out"); });
    SMOOTHD_FUZZ_CHECK(in_values.ok() && out_values.ok(), "answered frames read back");
    const size_t count = out_values->values().size();
    SMOOTHD_FUZZ_CHECK(count == in_values->values().size(),
                       absl::StrCat(count, " != ", in_values->values().size()));
    SMOOTHD_FUZZ_CHECK(static_cast<int64_t>(count) == out.frame_count() * session.channels(), "");
    ++requests;
    frames += out.frame_count();
  }
  const absl::StatusOr<v1::StreamSummary> summary = session.Finish();
  if (!configured) {
    SMOOTHD_FUZZ_CHECK(!summary.ok(), "a summary without a configuration");
    return;
  }
  SMOOTHD_FUZZ_CHECK(summary.ok(), summary.status().ToString());
  SMOOTHD_FUZZ_CHECK(summary->frames() == frames, absl::StrCat(summary->frames(), " != ", frames));
  SMOOTHD_FUZZ_CHECK(summary->requests() == requests, "");
  SMOOTHD_FUZZ_CHECK(summary->results_size() == session.channels(), "");
  for (const v1::ChannelResult& r : summary->results()) {
    SMOOTHD_FUZZ_CHECK(r.metrics().valid_samples() >= 0 && r.metrics().valid_samples() <= frames,
                       r.name());
  }
}

}  // namespace
}  // namespace smoothd::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  smoothd::fuzz::Run(data, size);
  return 0;
}
