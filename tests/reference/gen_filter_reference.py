#!/usr/bin/python3
"""Writes filters_scipy_reference.txt: scipy's Butterworth and Savitzky-Golay numbers for
tests/core/filters/butterworth_test.cc and tests/core/filters/savitzky_golay_test.cc.

Run with Debian's interpreter (it has numpy and scipy), from anywhere:

    /usr/bin/python3 tests/reference/gen_filter_reference.py

Butterworth: (b, a) = scipy.signal.butter(order, cutoff_hz / (frame_rate / 2)) and every channel
scipy.signal.filtfilt(b, a, x, axis=0) with its defaults (padtype='odd', padlen = 3 (order + 1)),
or padlen = frames - 1 on a clip of no more frames than that (smoothd's edge rule). A missing
sample (NaN) is filled first as smoothd does (core/signal/gaps.h): np.interp over the valid samples,
which is linear between them and constant beyond the first and last. Each case's comment gives
scipy's own precision: its distance to the same filtfilt of the same (b, a) in 50-digit decimal
arithmetic (odd extension, lfilter_zi's steady state solved exactly, both passes), so what is
left is the double rounding of the (b, a) recursion, and of LAPACK's solve for lfilter_zi.
Designs are kept inside smoothd's accepted cutoffs (core/filters/butterworth.h:
min(t, 1/t)^order >= 1e-6, t = tan(pi cutoff / frame_rate)).

Savitzky-Golay: scipy.signal.savgol_filter(x, window, polyorder, deriv, delta=1/frame_rate,
axis=0, mode='interp'). scipy 1.10.1 fits monomials on the raw integers -h..h, which loses
digits as the window and the degree grow (scipy/scipy#20825), so every case is also computed in
exact rational arithmetic (fractions.Fraction: the least-squares weights of each window
position, applied to the binary inputs exactly, rounded once). Where scipy is within
SCIPY_EXACT of that (relative to max|output| of the channel) scipy's output is the expected
one ("source scipy"); elsewhere the exact one is ("source exact"), and the comment says how far
scipy is.

File format: "#" lines are comments; blocks of "key value value ..." lines end with "end".
Doubles are Python repr (shortest round-trip), NaN is "nan".
  signal NAME / frame_rate R / frames n / channels c, then
    input v ...                          (n * c, frame-major), or
    input_source shared PATH SEGMENT INDEX and input_sum S (a shared clip, read in place)
  case NAME / filter butterworth|savitzky_golay / group G / signal NAME, then
    butterworth: order N / cutoff_hz F / padlen P / b v ... / a v ... / output v ...
    savitzky_golay: window W / polyorder P / derivative D / source scipy|exact / output v ...
  output is n * c, frame-major.
"""

import decimal
import math
import pathlib
from decimal import Decimal
from fractions import Fraction

import numpy as np
import scipy
from scipy import signal

HERE = pathlib.Path(__file__).resolve().parent
SHARED = HERE.parent.parent.parent / "shared"  # ../shared beside the source tree.
OUT = HERE / "filters_scipy_reference.txt"

MAX_DIGITS_LOST = 6  # ButterworthParams::kMaxDigitsLost.
SCIPY_EXACT = 1e-11  # scipy vs. exact, relative to max|output|: above, the exact is expected.


def fmt(values):
    return " ".join(repr(float(v)) if not np.isnan(v) else "nan" for v in np.ravel(values))


def random_walk(rng, n, step=1.0):
    return np.round(np.cumsum(rng.normal(0.0, step, n)), 4)


def sine_noise(rng, n, rate, amplitude=50.0, offset=40.0):
    t = np.arange(n) / rate
    return np.round(offset + amplitude * np.sin(2 * np.pi * rng.uniform(0.5, 2.0) * t
                                                 + rng.uniform(0, 2 * np.pi))
                    + rng.normal(0.0, 1.0, n), 4)


def marker_mm(rng, n, rate):
    """A marker coordinate in mm: far from 0 (1.5 m), slow movement, 0.5 mm of noise."""
    t = np.arange(n) / rate
    y = 1500.0 + 80.0 * np.sin(2 * np.pi * 0.8 * t) + 25.0 * np.sin(2 * np.pi * 2.3 * t + 1.0)
    return np.round(y + rng.normal(0.0, 0.5, n), 4)


def punch_gaps(y, runs):
    y = y.copy()
    for first, count in runs:
        y[first:first + count] = np.nan
    return y


def filled(y):
    """smoothd's FillGapsLinear on every column."""
    y = np.array(y, dtype=float)
    frames = np.arange(y.shape[0])
    for j in range(y.shape[1]):
        valid = ~np.isnan(y[:, j])
        y[:, j] = np.interp(frames, frames[valid], y[valid, j])
    return y


def filtfilt_decimal(b, a, x, padlen):
    """scipy's filtfilt of one channel in 50-digit arithmetic, from the double b, a and x."""
    with decimal.localcontext() as context:
        context.prec = 50
        b = [Decimal(float(v)) for v in b]
        a = [Decimal(float(v)) for v in a]
        x = [Decimal(float(v)) for v in x]
        n = len(a) - 1
        gain = sum(b) / sum(a)
        zi = [sum(b[j] - a[j] * gain for j in range(k + 1, n + 1)) for k in range(n)]
        ext = ([2 * x[0] - x[padlen - i] for i in range(padlen)] + x
               + [2 * x[-1] - x[-2 - j] for j in range(padlen)])

        def lfilter(signal_in):
            z = [zk * signal_in[0] for zk in zi]
            out = []
            for v in signal_in:
                y = z[0] + b[0] * v
                for k in range(n - 1):
                    z[k] = z[k + 1] + b[k + 1] * v - a[k + 1] * y
                z[n - 1] = b[n] * v - a[n] * y
                out.append(y)
            return out

        forward = lfilter(ext)
        backward = lfilter(forward[::-1])[::-1]
        return np.array([float(v) for v in backward[padlen:len(backward) - padlen]])


class Writer:
    def __init__(self, out):
        self.out = out
        self.signals = {}

    def signal(self, name, rate, y, source=None):
        y = np.asarray(y, dtype=float).reshape(len(y), -1)
        self.signals[name] = (rate, y)
        lines = [f"signal {name}", f"frame_rate {rate!r}", f"frames {y.shape[0]}",
                 f"channels {y.shape[1]}"]
        if source is None:
            lines.append("input " + fmt(y))
        else:
            lines.append("input_source shared " + " ".join(str(s) for s in source))
            lines.append("input_sum " + repr(float(np.sum(y))))
        self.out.write("\n".join(lines + ["end"]) + "\n")

    def butterworth(self, name, group, signal_name, order, cutoff_hz):
        rate, y = self.signals[signal_name]
        lowest = rate * math.atan(10.0 ** (-MAX_DIGITS_LOST / order)) / math.pi
        assert lowest <= cutoff_hz <= rate / 2 - lowest, f"{name}: refused by smoothd"
        n = y.shape[0]
        padlen = 3 * (order + 1) if n > 3 * (order + 1) else n - 1
        b, a = signal.butter(order, cutoff_hz / (rate / 2))
        x = filled(y)
        if padlen == 3 * (order + 1):
            out = signal.filtfilt(b, a, x, axis=0)  # scipy's defaults, untouched.
        else:
            out = signal.filtfilt(b, a, x, axis=0, padlen=padlen)
        exact = np.stack([filtfilt_decimal(b, a, x[:, j], padlen) for j in range(x.shape[1])], 1)
        scale = np.max(np.abs(x), axis=0)
        vs_exact = float(np.max(np.max(np.abs(out - exact), axis=0) / scale))
        lines = [f"case {name}", "filter butterworth", f"group {group}", f"signal {signal_name}",
                 f"# scipy filtfilt vs. 50-digit filtfilt: {vs_exact:.1e} of max|x|",
                 f"order {order}", f"cutoff_hz {cutoff_hz!r}", f"padlen {padlen}",
                 "b " + fmt(b), "a " + fmt(a), "output " + fmt(out), "end"]
        self.out.write("\n".join(lines) + "\n")
        print(f"{name:34s} n={n:4d} padlen={padlen:2d}  scipy vs. exact {vs_exact:.1e}")

    def savitzky_golay(self, name, group, signal_name, window, polyorder, derivative):
        rate, y = self.signals[signal_name]
        x = filled(y)
        scipy_out = signal.savgol_filter(x, window, polyorder, deriv=derivative,
                                         delta=1.0 / rate, axis=0, mode="interp")
        exact = exact_savgol(x, window, polyorder, derivative, rate)
        scale = np.max(np.abs(exact), axis=0)
        error = float(np.max(np.max(np.abs(scipy_out - exact), axis=0) / scale))
        source = "scipy" if error <= SCIPY_EXACT else "exact"
        lines = [f"case {name}", "filter savitzky_golay", f"group {group}",
                 f"signal {signal_name}",
                 f"# scipy {scipy.__version__} savgol_filter vs. exact rational: {error:.1e} of "
                 f"max|output|",
                 f"window {window}", f"polyorder {polyorder}", f"derivative {derivative}",
                 f"source {source}", "output " + fmt(scipy_out if source == "scipy" else exact),
                 "end"]
        self.out.write("\n".join(lines) + "\n")
        print(f"{name:34s} n={y.shape[0]:4d}  scipy vs. exact {error:.1e} -> {source}")


def exact_weights(window, polyorder, derivative, rate):
    """For each window position t, the weights w[t][j] (Fractions) of samples j = 0..window-1
    giving the derivative-th derivative per second at t of the least-squares polynomial of
    degree polyorder on abscissae j (solved exactly through the normal equations)."""
    h = window // 2
    xs = [Fraction(j - h) for j in range(window)]
    n = polyorder + 1
    powers = [[x ** m for m in range(2 * n - 1)] for x in xs]
    sums = [sum(p[m] for p in powers) for m in range(2 * n - 1)]
    # The inverse of the normal matrix M[i][k] = sum_j x_j^(i + k), by Gauss-Jordan.
    aug = [[sums[i + k] for k in range(n)] + [Fraction(int(i == k)) for k in range(n)]
           for i in range(n)]
    for col in range(n):
        pivot = next(r for r in range(col, n) if aug[r][col] != 0)
        aug[col], aug[pivot] = aug[pivot], aug[col]
        inv = 1 / aug[col][col]
        aug[col] = [v * inv for v in aug[col]]
        for r in range(n):
            if r != col and aug[r][col] != 0:
                f = aug[r][col]
                aug[r] = [v - f * w for v, w in zip(aug[r], aug[col])]
    inverse = [row[n:] for row in aug]
    per_second = Fraction(rate) ** derivative  # 1 / delta^derivative, delta = 1 / rate.
    weights = []
    for t in range(window):
        u = Fraction(t - h)
        g = [Fraction(math.perm(m, derivative)) * u ** (m - derivative) if m >= derivative
             else Fraction(0) for m in range(n)]
        z = [sum(inverse[i][k] * g[k] for k in range(n)) for i in range(n)]
        weights.append([per_second * sum(z[m] * powers[j][m] for m in range(n))
                        for j in range(window)])
    return weights


def exact_savgol(x, window, polyorder, derivative, rate):
    n, c = x.shape
    h = window // 2
    w = exact_weights(window, polyorder, derivative, rate)
    xf = [[Fraction(float(v)) for v in row] for row in x]
    out = np.empty_like(x)
    for f in range(n):
        if f < h:
            start, t = 0, f
        elif f >= n - h:
            start, t = n - window, f - (n - window)
        else:
            start, t = f - h, h
        for j in range(c):
            out[f, j] = float(sum(w[t][k] * xf[start + k][j] for k in range(window)))
    return out


def main():
    rng = np.random.default_rng(20261215)
    amc = SHARED / "data/cmu/11_01.amc"
    rz = np.array([float(line.split()[6]) for line in amc.read_text().splitlines()
                   if line.startswith("root ")])
    assert rz.size == 597, rz.size

    with OUT.open("w") as out:
        out.write(f"# Generated by tests/reference/gen_filter_reference.py with scipy "
                  f"{scipy.__version__}, numpy {np.__version__}: scipy.signal.butter, filtfilt "
                  f"and savgol_filter (see the script's docstring).\n")
        w = Writer(out)
        # Three channels at 120 Hz: a random walk, a sine with noise, a marker in mm (a large
        # offset: the (b, a) form's rounding scales with max|x|).
        n = 100
        w.signal("mix_120hz", 120.0, np.stack([random_walk(rng, n), sine_noise(rng, n, 120.0),
                                               marker_mm(rng, n, 120.0)], 1))
        w.signal("mix_1000hz", 1000.0, np.stack([marker_mm(rng, 250, 1000.0),
                                                 random_walk(rng, 250, 0.2)], 1))
        w.signal("cmu_11_01_rz", 120.0, rz, ("data/cmu/11_01.amc", "root", 5))
        gaps = np.stack([punch_gaps(sine_noise(rng, 200, 120.0), [(0, 2), (40, 3), (101, 5),
                                                                  (150, 1), (196, 4)]),
                         punch_gaps(marker_mm(rng, 200, 120.0), [(20, 6), (77, 2), (130, 9)])], 1)
        w.signal("gaps_120hz", 120.0, gaps)
        for frames in (2, 5, 9, 10, 15, 16):
            w.signal(f"short_{frames}", 120.0, sine_noise(rng, frames, 120.0))
        w.signal("sine_noise_101", 120.0, sine_noise(rng, 101, 120.0))

        # Butterworth: every order at the cutoffs of the brief (order 4 at 1 Hz is below its
        # accepted range, 1.21 Hz, and is a refusal test instead).
        for order in range(1, 5):
            for cutoff in (1.0, 6.0, 20.0, 50.0):
                if order == 4 and cutoff == 1.0:
                    continue
                w.butterworth(f"bw_o{order}_c{cutoff:g}_120hz", "orders_cutoffs", "mix_120hz",
                              order, cutoff)
        # The ends of the accepted range, where the (b, a) form is at its least precise.
        for order in range(2, 5):
            lowest = 120.0 * math.atan(10.0 ** (-MAX_DIGITS_LOST / order)) / math.pi
            w.butterworth(f"bw_o{order}_lowest_120hz", "range_ends", "mix_120hz", order,
                          lowest * 1.001)
            w.butterworth(f"bw_o{order}_highest_120hz", "range_ends", "mix_120hz", order,
                          (60.0 - lowest) * 0.9999)
        for order, cutoff in ((1, 1.0), (2, 6.0), (3, 6.0), (4, 15.0), (2, 100.0)):
            w.butterworth(f"bw_o{order}_c{cutoff:g}_1000hz", "frame_rate_1000", "mix_1000hz",
                          order, cutoff)
        for order, cutoff in ((2, 6.0), (3, 1.0), (4, 6.0)):
            w.butterworth(f"bw_o{order}_c{cutoff:g}_cmu_11_01_rz", "real_clip", "cmu_11_01_rz",
                          order, cutoff)
        w.butterworth("bw_o2_c6_gaps", "gaps", "gaps_120hz", 2, 6.0)
        # Short clips: frames <= 3 (order + 1) take padlen = frames - 1; 10 > 6 and 16 > 15
        # take scipy's default.
        for frames, order in ((2, 2), (5, 2), (9, 2), (10, 1), (15, 4), (16, 4)):
            w.butterworth(f"bw_o{order}_c6_short_{frames}", "short_clips", f"short_{frames}",
                          order, 6.0)

        # Savitzky-Golay: windows, degrees and every derivative up to 3; window 101 is the whole
        # clip (one frame of convolution, the rest fitted ends) at the highest degree, 10.
        for window, polyorder, derivatives in ((5, 2, (0, 1, 2)), (11, 3, (0, 1, 2, 3)),
                                               (21, 4, (0, 1, 2)), (31, 5, (0, 1)),
                                               (51, 6, (0, 2)), (101, 10, (0, 1)),
                                               (7, 0, (0,)), (3, 1, (0, 1)), (1, 0, (0,))):
            for d in derivatives:
                w.savitzky_golay(f"sg_w{window}_p{polyorder}_d{d}", "windows", "sine_noise_101",
                                 window, polyorder, d)
        for d in (0, 2):
            w.savitzky_golay(f"sg_w11_p3_d{d}_cmu_11_01_rz", "real_clip", "cmu_11_01_rz",
                             11, 3, d)
        w.savitzky_golay("sg_w21_p3_d1_1000hz", "frame_rate_1000", "mix_1000hz", 21, 3, 1)
        w.savitzky_golay("sg_w11_p3_d0_gaps", "gaps", "gaps_120hz", 11, 3, 0)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
