#include "core/filters/butterworth.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/signal/gaps.h"

namespace smoothd {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// numpy's complex division (Smith's method), which scipy's bilinear transform runs through;
// std::complex's operator/ scales differently and can round differently.
Complex NumpyDivide(Complex n, Complex d) {
  if (std::abs(d.real()) >= std::abs(d.imag())) {
    const double ratio = d.imag() / d.real();
    const double scale = 1.0 / (d.real() + d.imag() * ratio);
    return {(n.real() + n.imag() * ratio) * scale, (n.imag() - n.real() * ratio) * scale};
  }
  const double ratio = d.real() / d.imag();
  const double scale = 1.0 / (d.imag() + d.real() * ratio);
  return {(n.real() * ratio + n.imag()) * scale, (n.imag() * ratio - n.real()) * scale};
}

// The plain product numpy computes (no C99 Annex G recovery of Inf/NaN: none arises here).
Complex Multiply(Complex x, Complex y) {
  return {x.real() * y.real() - x.imag() * y.imag(), x.real() * y.imag() + x.imag() * y.real()};
}

// min(t, 1 / t)^order, t = tan(pi cutoff / frame_rate): see ButterworthParams::kMaxDigitsLost.
double Conditioning(int order, double cutoff_hz, double frame_rate) {
  const double t = std::tan(kPi * cutoff_hz / frame_rate);
  return std::pow(std::min(t, 1.0 / t), order);
}

// One sample of scipy's lfilter (direct form II transposed; DOUBLE_filt in
// scipy/signal/_lfilter.c.in) on every channel of a frame: the same operations in the same order
// per channel, so that the rounding is scipy's. `z` holds `order` rows of `channels` states;
// x and y are rows of the frame-major clip and must not alias.
void Step(const TransferFunction& tf, const double* x, double* y, double* z, int64_t channels) {
  const size_t order = tf.a.size() - 1;
  const double* b = tf.b.data();
  const double* a = tf.a.data();
  for (int64_t c = 0; c < channels; ++c) y[c] = z[c] + b[0] * x[c];
  for (size_t k = 0; k + 1 < order; ++k) {
    double* zk = z + static_cast<int64_t>(k) * channels;
    const double* next = zk + channels;
    for (int64_t c = 0; c < channels; ++c) zk[c] = next[c] + x[c] * b[k + 1] - y[c] * a[k + 1];
  }
  double* last = z + static_cast<int64_t>(order - 1) * channels;
  for (int64_t c = 0; c < channels; ++c) last[c] = x[c] * b[order] - y[c] * a[order];
}

// lfilter_zi(b, a): the state of a unit step's steady state, in closed form. scipy solves
// (I - companion(a)^T) zi = b[1:] - a[1:] b[0] with LAPACK; the solution is
// zi[k] = sum_{j > k} (b[j] - a[j] G), G = sum(b) / sum(a) the DC gain. Its sums of the
// coefficients round exactly or nearly (partial sums of binomial-like terms), where LAPACK's
// pivoted solve of that near-singular system is off by up to ~1e-10 at the ends of the accepted
// cutoff range: most of what separates smoothd's output from scipy's there is scipy's zi.
std::vector<double> SteadyState(const TransferFunction& tf) {
  double sum_b = 0.0, sum_a = 0.0;
  for (double v : tf.b) sum_b += v;
  for (double v : tf.a) sum_a += v;
  const double gain = sum_b / sum_a;
  const size_t order = tf.a.size() - 1;
  std::vector<double> zi(order);
  double acc = 0.0;
  for (size_t k = order; k-- > 0;) {
    acc += tf.b[k + 1] - tf.a[k + 1] * gain;
    zi[k] = acc;
  }
  return zi;
}

void StartFrom(const std::vector<double>& zi, const double* row, int64_t channels, double* z) {
  for (size_t k = 0; k < zi.size(); ++k) {
    double* zk = z + static_cast<int64_t>(k) * channels;
    for (int64_t c = 0; c < channels; ++c) zk[c] = zi[k] * row[c];
  }
}

// filtfilt over every channel of the frame-major `samples`, in place. Only what the output
// needs is kept: the left extension is generated on the fly and its outputs dropped (the
// backward pass never reaches them in the kept part), the right extension lives in a padlen x
// channels buffer.
void FiltFiltInPlace(const TransferFunction& tf, int64_t padlen, double* samples, int64_t frames,
                     int64_t channels) {
  const size_t width = static_cast<size_t>(channels);
  const int64_t order = static_cast<int64_t>(tf.a.size()) - 1;
  const std::vector<double> zi = SteadyState(tf);
  std::vector<double> z(static_cast<size_t>(order) * width), in(width), scratch(width);
  auto row = [&](int64_t f) { return samples + f * channels; };
  const double* first = row(0);
  const double* last = row(frames - 1);

  // odd_ext: 2 x[0] - x[padlen - i] on the left, 2 x[n - 1] - x[n - 2 - j] on the right (the
  // right one before the forward pass overwrites those frames).
  std::vector<double> right(static_cast<size_t>(padlen) * width);
  for (int64_t j = 0; j < padlen; ++j) {
    const double* mirrored = row(frames - 2 - j);
    for (int64_t c = 0; c < channels; ++c) right[j * channels + c] = 2.0 * last[c] - mirrored[c];
  }
  auto left = [&](int64_t i, double* out) {
    const double* mirrored = row(padlen - i);
    for (int64_t c = 0; c < channels; ++c) out[c] = 2.0 * first[c] - mirrored[c];
  };

  // Forward, from zi scaled by the first padded sample.
  if (padlen > 0) {
    left(0, in.data());
    StartFrom(zi, in.data(), channels, z.data());
  } else {
    StartFrom(zi, first, channels, z.data());
  }
  for (int64_t i = 0; i < padlen; ++i) {
    left(i, in.data());
    Step(tf, in.data(), scratch.data(), z.data(), channels);
  }
  auto step_in_place = [&](double* r) {
    std::copy(r, r + channels, in.begin());
    Step(tf, in.data(), r, z.data(), channels);
  };
  for (int64_t f = 0; f < frames; ++f) step_in_place(row(f));
  for (int64_t j = 0; j < padlen; ++j) step_in_place(right.data() + j * channels);

  // Backward, from zi scaled by the last forward output, over the right extension (outputs
  // dropped) and then the clip.
  StartFrom(zi, padlen > 0 ? right.data() + (padlen - 1) * channels : row(frames - 1), channels,
            z.data());
  for (int64_t j = padlen; j-- > 0;) {
    Step(tf, right.data() + j * channels, scratch.data(), z.data(), channels);
  }
  for (int64_t f = frames; f-- > 0;) step_in_place(row(f));
}

// A copy of the clip with the gaps of the channels that have any filled linearly. One pass
// over the frames finds them, so that a clip without gaps is not walked channel by channel.
FrameMatrix FilledCopy(const ClipView& clip) {
  FrameMatrix out = clip.matrix();
  std::vector<char> has_gap(static_cast<size_t>(clip.channels), 0);
  for (int64_t f = 0; f < clip.frames; ++f) {
    const double* r = out.data() + f * clip.channels;
    double probe = 0.0;  // NaN if any sample of the frame is.
    for (int64_t c = 0; c < clip.channels; ++c) probe += r[c] * 0.0;
    if (!std::isnan(probe)) continue;
    for (int64_t c = 0; c < clip.channels; ++c) has_gap[static_cast<size_t>(c)] |= std::isnan(r[c]);
  }
  for (int64_t c = 0; c < clip.channels; ++c) {
    if (has_gap[static_cast<size_t>(c)]) FillGapsLinear(out.data() + c, clip.frames, clip.channels);
  }
  return out;
}

}  // namespace

const ParamTable<ButterworthParams>& ButterworthParamTable() {
  static const auto* const table = [] {
    auto* t = new ParamTable<ButterworthParams>(
        "butterworth",
        "Zero-phase Butterworth low-pass, scipy.signal.filtfilt(butter(order, cutoff)): odd "
        "padding of 3 (order + 1) samples (frames - 1 on shorter clips); gaps interpolated.");
    t->Add(
        "order", [](auto& p) -> auto& { return p.order; },
        ParamSpec()
            .Range(Between(1, ButterworthParams::kMaxOrder))
            .Doc("Of the designed filter; forward-backward doubles it."));
    t->Add(
        "cutoff_hz", [](auto& p) -> auto& { return p.cutoff_hz; },
        ParamSpec()
            .Range(Above(0.0))
            .Doc("Hz: the -3 dB frequency of the design.")
            .Limits(absl::StrCat(
                "below half the frame rate, and where the design keeps its precision (at most ",
                ButterworthParams::kMaxDigitsLost,
                " digits lost: at 120 frames per second, order 2 from 0.038 Hz, order 4 from "
                "1.21 Hz)")));
    return t;
  }();
  return *table;
}

absl::Status ValidateButterworthParams(const ButterworthParams& params, double frame_rate) {
  if (absl::Status s = ButterworthParamTable().Check(params); !s.ok()) return s;
  if (absl::Status s = ValidateClipShape(1, 1, frame_rate); !s.ok()) return s;
  if (!(params.cutoff_hz < frame_rate / 2.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "butterworth.cutoff_hz = %g: must be below the Nyquist frequency, %g Hz at %g frames "
        "per second",
        params.cutoff_hz, frame_rate / 2.0, frame_rate));
  }
  return absl::OkStatus();
}

CutoffRange ButterworthCutoffRange(int order, double frame_rate) {
  const double t = std::pow(10.0, -static_cast<double>(ButterworthParams::kMaxDigitsLost) / order);
  const double lowest = frame_rate * std::atan(t) / kPi;
  return {lowest, frame_rate / 2.0 - lowest};
}

absl::StatusOr<TransferFunction> ButterworthLowPass(int order, double cutoff_hz,
                                                    double frame_rate) {
  if (absl::Status s = ValidateButterworthParams({order, cutoff_hz}, frame_rate); !s.ok()) {
    return s;
  }
  if (Conditioning(order, cutoff_hz, frame_rate) <
      std::pow(10.0, -ButterworthParams::kMaxDigitsLost)) {
    const CutoffRange range = ButterworthCutoffRange(order, frame_rate);
    return absl::InvalidArgumentError(absl::StrFormat(
        "butterworth.cutoff_hz = %g: order %d at %g frames per second needs %.4g Hz <= "
        "cutoff_hz <= %.4g Hz (beyond, its transfer function (b, a) loses more than %d of "
        "double's 16 digits); use a lower order",
        cutoff_hz, order, frame_rate, range.lowest_hz, range.highest_hz,
        ButterworthParams::kMaxDigitsLost));
  }
  // scipy.signal.iirfilter: Wn in half-cycles per sample, the analog design at fs = 2.
  const double wn = cutoff_hz / (frame_rate / 2.0);
  const double warped = 4.0 * std::tan(kPi * wn / 2.0);
  // buttap, lp2lp_zpk, bilinear_zpk: each analog pole p = -exp(i pi m / (2 order)) * warped
  // (the middle one, m = 0, exactly real) maps to (4 + p) / (4 - p); the gain is
  // warped^order * Re(1 / prod(4 - p)), and the order zeros at infinity go to z = -1.
  std::vector<Complex> poles;
  Complex product = 1.0;
  for (int m = 1 - order; m < order; m += 2) {
    const double theta = (kPi * m) * (1.0 / (2.0 * order));  // numpy's (0 + i pi m) / (2 N).
    const Complex p = Multiply({warped, 0.0}, {-std::cos(theta), -std::sin(theta)});
    const Complex minus = {4.0 - p.real(), -p.imag()};
    poles.push_back(NumpyDivide({4.0 + p.real(), p.imag()}, minus));
    product = Multiply(product, minus);
  }
  const double gain = std::pow(warped, order) * NumpyDivide(1.0, product).real();

  // zpk2tf: a = poly(poles) (np.poly: one convolution with [1, -p] a pole; the poles come in
  // conjugate pairs, so its imaginary part is rounding and is dropped, as numpy does);
  // b = gain * poly(-1, ..., -1) = gain * binomial(order, k).
  std::vector<Complex> a(1, 1.0);
  for (const Complex& p : poles) {
    a.push_back(0.0);
    for (size_t i = a.size() - 1; i > 0; --i) a[i] += Multiply(a[i - 1], -p);
  }
  TransferFunction tf;
  double binomial = 1.0;
  for (int k = 0; k <= order; ++k) {
    tf.b.push_back(gain * binomial);
    tf.a.push_back(a[static_cast<size_t>(k)].real());
    binomial = binomial * (order - k) / (k + 1);  // Exact: small integers.
  }
  return tf;
}

int64_t ButterworthPadLength(int order, int64_t frames) {
  const int64_t padlen = 3 * (static_cast<int64_t>(order) + 1);
  return frames <= padlen ? std::max<int64_t>(frames - 1, 0) : padlen;
}

absl::StatusOr<FrameMatrix> FilterButterworth(const ClipView& clip,
                                              const ButterworthParams& params) {
  if (absl::Status s = ValidateClip(clip); !s.ok()) return s;
  absl::StatusOr<TransferFunction> tf =
      ButterworthLowPass(params.order, params.cutoff_hz, clip.frame_rate);
  if (!tf.ok()) return tf.status();
  FrameMatrix out = FilledCopy(clip);
  if (clip.frames == 1) return out;  // scipy would give x * G, G = 1 up to rounding.
  FiltFiltInPlace(*tf, ButterworthPadLength(params.order, clip.frames), out.data(), clip.frames,
                  clip.channels);
  return out;
}

}  // namespace smoothd
