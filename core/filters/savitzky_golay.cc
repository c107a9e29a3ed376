#include "core/filters/savitzky_golay.h"

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "Eigen/Dense"
#include "absl/strings/str_format.h"
#include "core/signal/gaps.h"

namespace smoothd {
namespace {

// The least-squares polynomial of a window, as a linear map of its samples. Abscissae are the
// sample offsets from the center scaled to u = (j - h) / s in [-1, 1], s = max(h, 1), and the
// polynomial is written in Legendre polynomials P_m(u): on equispaced points of [-1, 1] their
// columns are nearly orthogonal (the condition number of V[j][m] = P_m(u_j) is at most 41 up
// to degree 10 for any window; the monomials u^m reach ~3000), and Householder QR,
// c = R^-1 Q^T x, keeps the error proportional to that. The derivative-th derivative per second at
// sample t is (frame_rate / s)^derivative sum_m P_m^(derivative)(u_t) c_m. The same function of the
// window's samples as scipy's savgol_coeffs and polyfit, which fit monomials on the raw integers.
class WindowFit {
 public:
  WindowFit(int window, int polyorder, int derivative, double frame_rate)
      : half_(window / 2),
        scale_(half_ > 0 ? static_cast<double>(half_) : 1.0),
        polyorder_(polyorder),
        derivative_(derivative),
        per_second_(std::pow(frame_rate / scale_, derivative)) {
    Eigen::MatrixXd v(window, polyorder + 1);
    for (int j = 0; j < window; ++j) v.row(j) = Legendre((j - half_) / scale_, 0);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(v);
    const Eigen::MatrixXd thin_q =
        qr.householderQ() * Eigen::MatrixXd::Identity(window, polyorder + 1);
    pinv_ = qr.matrixQR()
                .topLeftCorner(polyorder + 1, polyorder + 1)
                .triangularView<Eigen::Upper>()
                .solve(thin_q.transpose());
  }

  // The row that turns the fit's coefficients into the output at sample t of the window.
  Eigen::VectorXd Evaluation(int t) const {
    return per_second_ * Legendre((t - half_) / scale_, derivative_).transpose();
  }

  // The sample weights of the output at sample t: pinv^T g(u_t).
  Eigen::VectorXd Weights(int t) const { return pinv_.transpose() * Evaluation(t); }

  // The polynomial coefficients of every channel fitted to `window` frames starting at `rows`:
  // (polyorder + 1) x channels.
  Eigen::MatrixXd Fit(const double* rows, int64_t channels) const {
    return pinv_ * Eigen::Map<const FrameMatrix>(rows, pinv_.cols(), channels);
  }

  int half() const { return half_; }

 private:
  // P_0^(k)(u) .. P_polyorder^(k)(u), the k-th derivatives: Bonnet's recurrence
  // (m + 1) P_{m+1} = (2m + 1) u P_m - m P_{m-1} for k = 0, then
  // P_{m+1}^(k) = P_{m-1}^(k) + (2m + 1) P_m^(k-1) (from P'_{m+1} - P'_{m-1} = (2m + 1) P_m).
  Eigen::RowVectorXd Legendre(double u, int k) const {
    const int n = polyorder_ + 1;
    Eigen::RowVectorXd lower(n), p(n);
    p(0) = 1.0;
    if (n > 1) p(1) = u;
    for (int m = 1; m + 1 < n; ++m) p(m + 1) = ((2 * m + 1) * u * p(m) - m * p(m - 1)) / (m + 1);
    for (int order = 1; order <= k; ++order) {
      lower.swap(p);
      p(0) = 0.0;
      for (int m = 0; m + 1 < n; ++m) p(m + 1) = (m >= 1 ? p(m - 1) : 0.0) + (2 * m + 1) * lower(m);
    }
    return p;
  }

  int half_;
  double scale_;
  int polyorder_;
  int derivative_;
  double per_second_;
  Eigen::MatrixXd pinv_;  // (polyorder + 1) x window.
};

// A copy of the clip with its gaps filled linearly, or nothing when it has none. One pass over
// the frames finds the channels with gaps, so that a clip without is not copied at all.
std::optional<FrameMatrix> FilledIfGaps(const ClipView& clip) {
  std::vector<char> has_gap(static_cast<size_t>(clip.channels), 0);
  bool any = false;
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double* r = clip.samples.data() + f * clip.channels;
    double probe = 0.0;  // NaN if any sample of the frame is.
    for (int64_t c = 0; c < clip.channels; ++c) probe += r[c] * 0.0;
    if (!std::isnan(probe)) continue;
    any = true;
    for (int64_t c = 0; c < clip.channels; ++c) has_gap[static_cast<size_t>(c)] |= std::isnan(r[c]);
  }
  if (!any) return std::nullopt;
  FrameMatrix out = clip.matrix();
  for (int64_t c = 0; c < clip.channels; ++c) {
    if (has_gap[static_cast<size_t>(c)]) FillGapsLinear(out.data() + c, clip.frames, clip.channels);
  }
  return out;
}

absl::Status ValidateDerivative(const SavitzkyGolayParams& params, int derivative) {
  if (derivative < 0 || derivative > params.polyorder) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "savitzky_golay.derivative = %d: must be between 0 and polyorder = %d (a polynomial's "
        "higher derivatives are 0)",
        derivative, params.polyorder));
  }
  return absl::OkStatus();
}

}  // namespace

const ParamTable<SavitzkyGolayParams>& SavitzkyGolayParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<SavitzkyGolayParams>(
        "savitzky_golay",
        "Savitzky-Golay, scipy.signal.savgol_filter(mode='interp'); gaps interpolated.");
    t->Add(
        "window", [](auto& p) -> auto& { return p.window; },
        ParamSpec()
            .Range(AtLeast(1))
            .Doc("Samples in the window, centered on the output sample.")
            .Limits("odd; above polyorder; at most the clip's frames"));
    t->Add(
        "polyorder", [](auto& p) -> auto& { return p.polyorder; },
        ParamSpec()
            .Range(Between(0, SavitzkyGolayParams::kMaxPolyorder))
            .Doc("The local polynomial's degree.")
            .Limits("below window"));
    return t;
  }();
  return *table;
}

absl::Status ValidateSavitzkyGolayParams(const SavitzkyGolayParams& params, int64_t frames) {
  if (absl::Status s = SavitzkyGolayParamTable().Check(params); !s.ok()) return s;
  if (params.window % 2 == 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "savitzky_golay.window = %d: must be odd (2h + 1 samples centered on the output sample)",
        params.window));
  }
  if (params.polyorder >= params.window) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "savitzky_golay.polyorder = %d: must be below window = %d (more coefficients than "
        "samples leave the fit undetermined)",
        params.polyorder, params.window));
  }
  if (params.window > frames) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "savitzky_golay.window = %d: exceeds the clip's %d frames", params.window, frames));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<double>> SavitzkyGolayCoefficients(const SavitzkyGolayParams& params,
                                                              int derivative, double frame_rate,
                                                              int position) {
  if (absl::Status s = ValidateSavitzkyGolayParams(params, std::numeric_limits<int64_t>::max());
      !s.ok()) {
    return s;
  }
  if (absl::Status s = ValidateDerivative(params, derivative); !s.ok()) return s;
  if (absl::Status s = ValidateClipShape(1, 1, frame_rate); !s.ok()) return s;
  if (position < 0 || position >= params.window) {
    return absl::InvalidArgumentError(
        absl::StrFormat("savitzky_golay position = %d: must be a sample of the window, 0 to %d",
                        position, params.window - 1));
  }
  const Eigen::VectorXd w =
      WindowFit(params.window, params.polyorder, derivative, frame_rate).Weights(position);
  return std::vector<double>(w.data(), w.data() + w.size());
}

absl::StatusOr<FrameMatrix> FilterSavitzkyGolay(const ClipView& clip,
                                                const SavitzkyGolayParams& params, int derivative) {
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  if (absl::Status s = ValidateSavitzkyGolayParams(params, clip.frames); !s.ok()) return s;
  if (absl::Status s = ValidateDerivative(params, derivative); !s.ok()) return s;
  const std::optional<FrameMatrix> filled = FilledIfGaps(clip);
  const double* in = filled ? filled->data() : clip.samples.data();
  const int64_t frames = clip.frames, channels = clip.channels;
  const int window = params.window;
  const WindowFit fit(window, params.polyorder, derivative, clip.frame_rate);
  const int half = fit.half();
  FrameMatrix out(frames, channels);

  // Where the window fits: the centered weights, a frame's channels together.
  const Eigen::VectorXd w = fit.Weights(half);
  for (int64_t f = half; f < frames - half; ++f) {
    double* o = out.data() + f * channels;
    const double* first = in + (f - half) * channels;
    for (int64_t c = 0; c < channels; ++c) o[c] = 0.0;
    for (int j = 0; j < window; ++j) {
      const double wj = w(j);
      const double* r = first + j * channels;
      for (int64_t c = 0; c < channels; ++c) o[c] += wj * r[c];
    }
  }
  // mode='interp': the polynomial of the first (last) window samples, at the half frames
  // nearest each end.
  auto edge = [&](int64_t start, int t_first) {
    const Eigen::MatrixXd coefficients = fit.Fit(in + start * channels, channels);
    for (int t = t_first; t < t_first + half; ++t) {
      const Eigen::RowVectorXd row = fit.Evaluation(t).transpose() * coefficients;
      for (int64_t c = 0; c < channels; ++c) out(start + t, c) = row(c);
    }
  };
  edge(0, 0);
  edge(frames - window, window - half);
  return out;
}

}  // namespace smoothd
