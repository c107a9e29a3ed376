// SmoothClip's whole lifecycle on arbitrary requests: ClipSession::OnRequest for each, then
// Finish with a sender that checks the response stream's shape and may hang up early.
//
// Input: one control byte (low nibble: how many responses the client takes before it goes
// away, 0 = all of them), then SmoothClipRequest messages, each preceded by its length as a
// varint (protobuf's length-delimited framing; tests/fuzz/make_seeds.py writes the seeds).
// A record that does not parse is skipped, as a transport would never deliver it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "proto/wire_samples.h"
#include "server/clip_session.h"
#include "server/limits.h"
#include "smoothd/v1/smoothd.pb.h"
#include "tests/fuzz/fuzz_session_util.h"
#include "tests/fuzz/fuzz_util.h"

namespace smoothd::fuzz {
namespace {

void Run(const uint8_t* data, size_t size) {
  if (size == 0) return;
  const int budget = data[0] & 0x0f;
  server::ClipSession session(FuzzLimits());
  for (absl::string_view record : DelimitedRecords(data + 1, size - 1, 64)) {
    v1::SmoothClipRequest request;
    if (!request.ParseFromArray(record.data(), static_cast<int>(record.size()))) continue;
    const absl::Status s = session.OnRequest(request);
    if (!s.ok()) {  // The service ends the call on the first error.
      SMOOTHD_FUZZ_CHECK(ClientErrorCode(s.code(), true), s.ToString());
      SMOOTHD_FUZZ_CHECK(!s.message().empty(), "an error names its field");
      return;
    }
  }

  int sent = 0;
  bool hung_up = false, summary_seen = false;
  int64_t next_frame = 0;
  const int64_t channels = session.channels();
  const absl::Status s = session.Finish([&](const v1::SmoothClipResponse& response) {
    SMOOTHD_FUZZ_CHECK(!hung_up, "send called after it returned false");
    SMOOTHD_FUZZ_CHECK(!summary_seen, "a response after the summary");
    if (response.has_frames()) {
      const v1::ClipFrames& f = response.frames();
      SMOOTHD_FUZZ_CHECK(f.first_frame() == next_frame,
                         absl::StrCat(f.first_frame(), " != ", next_frame));
      SMOOTHD_FUZZ_CHECK(f.frame_count() > 0, absl::StrCat(f.frame_count()));
      // Each array in one encoding, readable back (raw or repeated, as the client asked).
      const auto samples = wire::WireSamples::Read(f.samples(), f.raw_samples(),
                                                   f.raw_samples().empty() ? 0 : f.raw_encoding(),
                                                   [] { return std::string("samples"); });
      SMOOTHD_FUZZ_CHECK(samples.ok(), samples.status().ToString());
      const int64_t values = static_cast<int64_t>(samples->values().size());
      SMOOTHD_FUZZ_CHECK(values == f.frame_count() * channels,
                         absl::StrCat(values, " samples, ", f.frame_count(), " x ", channels));
      for (const auto& [doubles, raw] : {std::pair{&f.velocity(), &f.raw_velocity()},
                                         std::pair{&f.acceleration(), &f.raw_acceleration()}}) {
        const auto d = wire::WireSamples::Read(*doubles, *raw, raw->empty() ? 0 : f.raw_encoding(),
                                               [] { return std::string("derivative"); });
        SMOOTHD_FUZZ_CHECK(d.ok(), d.status().ToString());
        SMOOTHD_FUZZ_CHECK(
            d->values().empty() || static_cast<int64_t>(d->values().size()) == values, "");
      }
      next_frame += f.frame_count();
    } else {
      SMOOTHD_FUZZ_CHECK(response.has_summary(), "a response is frames or the summary");
      const v1::ClipSummary& summary = response.summary();
      SMOOTHD_FUZZ_CHECK(summary.frames() == next_frame,
                         absl::StrCat(summary.frames(), " != ", next_frame, " frames sent"));
      SMOOTHD_FUZZ_CHECK(summary.channels() == channels, "");
      SMOOTHD_FUZZ_CHECK(summary.results_size() == channels, "");
      for (const v1::ChannelResult& r : summary.results()) {
        SMOOTHD_FUZZ_CHECK(!r.filter().empty(), r.name());
        SMOOTHD_FUZZ_CHECK(
            r.metrics().valid_samples() >= 0 && r.metrics().valid_samples() <= summary.frames(),
            r.name());
      }
      summary_seen = true;
    }
    ++sent;
    if (budget != 0 && sent >= budget) hung_up = true;
    return !hung_up;
  });
  if (s.ok()) {
    SMOOTHD_FUZZ_CHECK(summary_seen, "OK without a summary");
    SMOOTHD_FUZZ_CHECK(next_frame == session.frames(),
                       absl::StrCat(next_frame, " frames sent of ", session.frames()));
  } else {
    // Known finding: a denormal header.frame_rate passes validation, the clip's duration
    // overflows to +Inf and the fit reports INTERNAL "penalized normal matrix ... singular".
    const bool known = !Strict() && s.code() == absl::StatusCode::kInternal &&
                       absl::StrContains(s.message(), "is singular");
    SMOOTHD_FUZZ_CHECK(known || ClientErrorCode(s.code(), true), s.ToString());
    SMOOTHD_FUZZ_CHECK(!hung_up || s.code() == absl::StatusCode::kCancelled || summary_seen,
                       s.ToString());
  }
}

}  // namespace
}  // namespace smoothd::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  smoothd::fuzz::Run(data, size);
  return 0;
}
