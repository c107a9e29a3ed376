// FilterSpec.none: the input unchanged, with its metrics (metrics-only calls, the transport's
// floor).
#include "server/filters/filter.h"

namespace smoothd::server {
namespace {

const ParamTable<NoFilterParams>& NoFilterParamTable() {
  static const auto* const table =
      new ParamTable<NoFilterParams>("none", "Returns the input unchanged, with its metrics.");
  return *table;
}

// The channel's output is its input; the only state is that it is this filter.
struct PassThrough {
  struct State {};
  double Filter(double x) const { return x; }
  State state() const { return {}; }
  absl::Status Restore(const State&) { return absl::OkStatus(); }
};

struct PassThroughCodec {
  static void Save(const PassThrough::State&, internal::ChannelState& out) { out.set_none(true); }
  static std::optional<PassThrough::State> Load(const internal::ChannelState& in) {
    if (!in.has_none()) return std::nullopt;
    return PassThrough::State{};
  }
};

class NoFilter final : public TypedFilter<v1::NoFilter, NoFilterParams> {
 public:
  NoFilter() : TypedFilter(v1::FilterSpec::kNoneFieldNumber, "", NoFilterParamTable()) {}

  absl::string_view gap_fill(const ResolvedFilter&) const override { return "none"; }

  absl::StatusOr<OfflineResult> Run(const ResolvedFilter&, const ClipView& clip) const override {
    return FramesResult(FrameMatrix(clip.matrix()));
  }

  bool runs_causally(const ResolvedFilter&) const override { return true; }

  absl::StatusOr<std::unique_ptr<ChannelStream>> Stream(const ResolvedFilter&,
                                                        double /*frame_rate*/) const override {
    return MakeStream<PassThroughCodec>(absl::StatusOr<PassThrough>(PassThrough{}));
  }

 protected:
  absl::Status Validate(const NoFilterParams&) const override { return absl::OkStatus(); }
};

}  // namespace

template <>
const Filter& DescriptorOf<NoFilterParams>() {
  static const NoFilter* const filter = new NoFilter;
  return *filter;
}

}  // namespace smoothd::server
