#include "server/stream_state.h"

#include "google/protobuf/io/coded_stream.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"

namespace smoothd::server {
namespace {

void SaveSeries(const SmoothnessSeries& s, internal::SeriesState& out) {
  out.set_sm1(s.sm1);
  out.set_sm2(s.sm2);
  out.set_prev(s.prev);
  out.set_prev2(s.prev2);
}

SmoothnessSeries LoadSeries(const internal::SeriesState& in) {
  SmoothnessSeries out;
  out.sm1 = in.sm1();
  out.sm2 = in.sm2();
  out.prev = in.prev();
  out.prev2 = in.prev2();
  return out;
}

}  // namespace

uint64_t ConfigFingerprint(const v1::StreamConfig& config) {
  v1::StreamConfig plain = config;
  plain.clear_resume_every();
  plain.clear_resume_token();
  plain.clear_response_encoding();  // How the frames travel is not the stream's state.
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream out(&bytes);
    google::protobuf::io::CodedOutputStream coded(&out);
    coded.SetSerializationDeterministic(true);
    plain.SerializeToCodedStream(&coded);
  }
  uint64_t hash = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

void SaveMetrics(const MetricsAccumulator::State& state, internal::MetricsState& out) {
  SaveSeries(state.before, *out.mutable_before());
  SaveSeries(state.after, *out.mutable_after());
  out.set_sum_sq_dev(state.sum_sq_dev);
  out.set_max_abs_dev(state.max_abs_dev);
  out.set_valid(state.valid);
}

MetricsAccumulator::State LoadMetrics(const internal::MetricsState& in) {
  return {LoadSeries(in.before()), LoadSeries(in.after()), in.sum_sq_dev(), in.max_abs_dev(),
          in.valid()};
}

void SaveAngles(const AngleUnwrapper::State& state, internal::AngleState& out) {
  out.set_started(state.started);
  out.set_previous(state.previous);
  out.set_turns(state.turns);
  out.set_minimum(state.minimum);
  out.set_maximum(state.maximum);
}

AngleUnwrapper::State LoadAngles(const internal::AngleState& in) {
  return {in.started(), in.previous(), in.turns(), in.minimum(), in.maximum()};
}

void SaveGaps(const StreamGaps& gaps, internal::GapLog& out) {
  for (const v1::Gap& gap : gaps.listed) {
    internal::GapState* g = out.add_listed();
    g->set_first_frame(gap.first_frame());
    g->set_frame_count(gap.frame_count());
    g->set_filled(gap.filled());
  }
  out.set_not_listed(gaps.not_listed);
  out.set_open(gaps.open);
}

absl::StatusOr<StreamGaps> LoadGaps(const internal::GapLog& in, int64_t frames) {
  if (static_cast<size_t>(in.listed_size()) > StreamGaps::kMaxListed || in.not_listed() < 0 ||
      (in.not_listed() > 0 && static_cast<size_t>(in.listed_size()) < StreamGaps::kMaxListed)) {
    return absl::InvalidArgumentError("a channel's gap list is not one a stream keeps");
  }
  StreamGaps gaps;
  for (const internal::GapState& g : in.listed()) {
    if (g.first_frame() < 0 || g.frame_count() < 1 || g.first_frame() + g.frame_count() > frames) {
      return absl::InvalidArgumentError("a channel's gap lies outside the frames");
    }
    v1::Gap& gap = gaps.listed.emplace_back();
    gap.set_first_frame(g.first_frame());
    gap.set_frame_count(g.frame_count());
    gap.set_filled(g.filled());
  }
  gaps.not_listed = in.not_listed();
  gaps.open = in.open();
  return gaps;
}

}  // namespace smoothd::server
