#include "proto/core_proto.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace smoothd {

void ToProto(const ChannelMetrics& m, v1::ChannelMetrics& out) {
  out.set_sm1_before(m.sm1_before);
  out.set_sm2_before(m.sm2_before);
  out.set_sm1_after(m.sm1_after);
  out.set_sm2_after(m.sm2_after);
  out.set_pct_sm1(m.pct_sm1);
  out.set_pct_sm2(m.pct_sm2);
  out.set_rms_deviation(m.rms_deviation);
  if (m.has_max_abs_deviation) out.set_max_abs_deviation(m.max_abs_deviation);
  out.set_valid_samples(m.valid_samples);
  out.set_needs_review(m.needs_review);
  out.set_differences(m.differences);
}

absl::StatusOr<RotationSpec> RotationSpecOf(const v1::RotationGroup& group, const std::string& at) {
  RotationSpec spec;
  switch (group.form()) {
    case v1::ROTATION_FORM_EULER_INTRINSIC:
      spec.form = RotationForm::kEulerIntrinsic;
      break;
    case v1::ROTATION_FORM_EULER_EXTRINSIC:
      spec.form = RotationForm::kEulerExtrinsic;
      break;
    case v1::ROTATION_FORM_QUATERNION_WXYZ:
      spec.form = RotationForm::kQuaternionWxyz;
      break;
    case v1::ROTATION_FORM_QUATERNION_XYZW:
      spec.form = RotationForm::kQuaternionXyzw;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrFormat("%s.form = %d: not a rotation form (EULER_INTRINSIC, EULER_EXTRINSIC, "
                          "QUATERNION_WXYZ or QUATERNION_XYZW)",
                          at, group.form()));
  }
  const bool euler =
      spec.form == RotationForm::kEulerIntrinsic || spec.form == RotationForm::kEulerExtrinsic;
  if (euler) {
    absl::StatusOr<std::array<int, 3>> axes =
        ParseEulerOrder(group.order(), absl::StrCat(at, ".order"));
    if (!axes.ok()) return axes.status();
    spec.axes = *axes;
  } else if (!group.order().empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s.order = \"%s\": a quaternion has no axis order (leave it empty)", at, group.order()));
  }
  switch (group.unit()) {
    case v1::ANGLE_UNIT_UNSPECIFIED:
    case v1::ANGLE_UNIT_DEGREES:
      spec.degrees = true;
      break;
    case v1::ANGLE_UNIT_RADIANS:
      spec.degrees = false;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s.unit = %d: not an angle unit (DEGREES or RADIANS)", at, group.unit()));
  }
  return spec;
}

}  // namespace smoothd
