"""Independent references for the smoothctl tests: readers of the files smoothctl writes, and
the numbers written out from their definitions with numpy/scipy (nothing here calls smoothd's
code).

- B-spline: scipy.interpolate.make_lsq_spline, knots clamped and uniform in time, sample f at
  t = f / rate (the contract: smoothd.proto, message BSpline).
- Moving averages: the textbook definitions with windows truncated at the edges (MATLAB's
  movmean, pandas' rolling(min_periods=1); core/filters/moving_average.h, kTextbook).
- Kalman: the textbook scalar recursion of the paper's Eqs. 6-8 with process noise q.
- SM1, SM2: the paper's Eqs. 9 and 11.
- The filters beyond the paper, from the definitions smoothd.proto gives them: Butterworth as
  scipy.signal.filtfilt(butter(order, cutoff / nyquist)), Savitzky-Golay as savgol_filter(mode=
  'interp'), the Whittaker smoother and the P-spline as their penalized normal equations solved
  densely, the constant-velocity RTS smoother as scipy's make_smoothing_spline (the natural cubic
  smoothing spline it equals, lam = R / q: Wahba 1978), GCV as n RSS / (n - tr H)^2.
"""

import re

import numpy as np
from scipy import ndimage, signal
from scipy.interpolate import BSpline, make_lsq_spline, make_smoothing_spline


# ----------------------------------------------------------------------------------------------
# Numbers

def sm1(y):
    return float(np.sum(np.abs(np.diff(y))))  # Eq. 9.


def sm2(y):
    return float(np.sum(np.diff(y, 2) ** 2))  # Eq. 11.


def pct(before, after):
    return 100.0 * (before - after) / before  # Eqs. 10 and 12.


def lsq_spline(y, control_points, rate, degree=3):
    """The least-squares B-spline of y (frames, or frames x channels) sampled at f / rate.

    Knots: degree + 1 at each end and uniform between, m + p + 1 in all; for p = 3 that is
    np.r_[[0] * 3, np.linspace(0, T, m - 2), [T] * 3] with T = (n - 1) / rate.
    """
    y = np.asarray(y, dtype=float)
    n = y.shape[0]
    end = (n - 1) / rate
    t = np.arange(n) / rate
    knots = np.r_[[0.0] * degree, np.linspace(0.0, end, control_points - degree + 1),
                  [end] * degree]
    return make_lsq_spline(t, y, knots, k=degree), t


def trailing_mean(y, window):
    """out[f] = mean(y[f - window + 1 .. f]), fewer samples at the start."""
    y = np.asarray(y, dtype=float)
    return np.array([y[max(0, f - window + 1):f + 1].mean(axis=0) for f in range(len(y))])


def centered_mean(y, window):
    """out[f] = mean(y[f - h .. f + h]), window = 2h + 1, truncated at both ends."""
    y = np.asarray(y, dtype=float)
    h = window // 2
    return np.array([y[max(0, f - h):f + h + 1].mean(axis=0) for f in range(len(y))])


def kalman_textbook(y, measurement_error, process_noise=1e-4):
    """The scalar Kalman filter of each column of y, written out from the paper's Eqs. 6-8:
    KG = E / (E + Emea); EST += KG (m - EST); E = (1 - KG) E + q; E0 = Emea, EST0 = y[0]."""
    y = np.asarray(y, dtype=float)
    est = y[0].copy()
    error = measurement_error
    out = np.empty_like(y)
    for f in range(len(y)):
        gain = error / (error + measurement_error)  # Eq. 6.
        est = est + gain * (y[f] - est)  # Eq. 7.
        error = (1.0 - gain) * error + process_noise  # Eq. 8, with q.
        out[f] = est
    return out


def butterworth(y, cutoff_hz, rate, order=2):
    """scipy.signal.filtfilt(butter(order, cutoff / (rate / 2))), odd padding of 3 (order + 1)
    samples: scipy's own default padlen, 3 max(len(a), len(b))."""
    b, a = signal.butter(order, cutoff_hz / (rate / 2.0))
    return signal.filtfilt(b, a, np.asarray(y, dtype=float), axis=0)


def savitzky_golay(y, window, polyorder):
    return signal.savgol_filter(np.asarray(y, dtype=float), window, polyorder, mode="interp",
                                axis=0)


def running_median(y, window):
    """scipy.ndimage.median_filter per column, mode "nearest"; with NaN, numpy.nanmedian over
    the same (clamped) windows, NaN where a window has no sample."""
    y = np.asarray(y, dtype=float)
    if not np.isnan(y).any():
        return np.column_stack([ndimage.median_filter(y[:, c], size=window, mode="nearest")
                                for c in range(y.shape[1])])
    n, h = y.shape[0], window // 2
    out = np.full_like(y, np.nan)
    for f in range(n):
        w = y[np.clip(np.arange(f - h, f + h + 1), 0, n - 1)]
        for c in range(y.shape[1]):
            valid = w[~np.isnan(w[:, c]), c]
            if valid.size:
                out[f, c] = np.median(valid)
    return out


def difference_matrix(n, order):
    """D_d: (n - d) x n, rows the d-th differences (binomial coefficients with signs)."""
    return np.diff(np.eye(n), order, axis=0)


def gcv(y, fitted, trace):
    """n RSS / (n - tr H)^2 (Craven & Wahba 1979) over the valid samples."""
    valid = ~np.isnan(y)
    n = np.count_nonzero(valid)
    rss = float(np.sum((y[valid] - fitted[valid]) ** 2))
    return n * rss / (n - trace) ** 2


def whittaker(y, lam, order=2):
    """z minimizing sum w (y - z)^2 + lam |D_d z|^2, w = 0 at NaN: (W + lam D'D) z = W y, solved
    densely. Returns (z, h) with h the diagonal of the hat matrix H = (W + lam D'D)^-1 W (its
    sum is tr H, the effective degrees of freedom)."""
    y = np.asarray(y, dtype=float)
    w = (~np.isnan(y)).astype(float)
    d = difference_matrix(len(y), order)
    a = np.diag(w) + lam * d.T @ d
    z = np.linalg.solve(a, w * np.nan_to_num(y))
    h = np.diag(np.linalg.solve(a, np.diag(w))).copy()
    return z, h


def loo(y, fitted, leverage):
    """Exact leave-one-out CV of a linear smoother: mean(((y - yhat) / (1 - h))^2), valid samples."""
    valid = ~np.isnan(y)
    return float(np.mean(((y[valid] - fitted[valid]) / (1.0 - leverage[valid])) ** 2))


def pspline_knots(n, rate, control_points, degree=3):
    """Eilers & Marx's knots: equally spaced, continuing `degree` spans past either end of
    [0, (n - 1) / rate], m - degree spans inside."""
    end = (n - 1) / rate
    spans = control_points - degree
    h = end / spans
    return np.linspace(-degree * h, end + degree * h, spans + 2 * degree + 1)


def pspline(y, rate, control_points, lam, degree=3, penalty_order=2):
    """The P-spline (B'WB + lam D'D) c = B'W y on Eilers & Marx's basis, w = 0 at NaN: the
    fitted curve (a scipy BSpline in t = f / rate) and tr H = tr((B'WB + lam D'D)^-1 B'WB)."""
    y = np.asarray(y, dtype=float)
    w = (~np.isnan(y)).astype(float)
    knots = pspline_knots(len(y), rate, control_points, degree)
    b = BSpline.design_matrix(np.arange(len(y)) / rate, knots, degree).toarray()
    d = difference_matrix(control_points, penalty_order)
    btwb = b.T @ (w[:, None] * b)
    a = btwb + lam * d.T @ d
    c = np.linalg.solve(a, b.T @ (w * np.nan_to_num(y)))
    trace = float(np.trace(np.linalg.solve(a, btwb)))
    return BSpline(knots, c, degree), trace


def rts_constant_velocity(y, rate, measurement_noise, process_noise):
    """The RTS smoother of the constant-velocity model with a diffuse prior: the natural cubic
    smoothing spline minimizing sum (y - g)^2 + (R / q) int g''^2 (Wahba 1978), R = sigma^2."""
    t = np.arange(len(y)) / rate
    lam = measurement_noise ** 2 / process_noise
    return make_smoothing_spline(t, np.asarray(y, dtype=float), lam=lam)(t)


def one_euro(y, rate, min_cutoff, beta, d_cutoff):
    """The 1-euro filter at a fixed rate, as its authors' reference code (casiez/OneEuroFilter,
    python/): low-passes that return their first input, the speed from the previous output."""
    def alpha(cutoff):
        return 1.0 / (1.0 + rate / (2.0 * np.pi * cutoff))
    out = np.empty(len(y))
    x_hat, edx = None, 0.0
    for i, x in enumerate(np.asarray(y, dtype=float)):
        if x_hat is None:
            x_hat = x
        else:
            edx += alpha(d_cutoff) * ((x - x_hat) * rate - edx)
            x_hat += alpha(min_cutoff + beta * abs(edx)) * (x - x_hat)
        out[i] = x_hat
    return out


def wrap_difference(a, b):
    """a - b as an angle in degrees, in [-180, 180)."""
    return np.mod(np.asarray(a) - np.asarray(b) + 180.0, 360.0) - 180.0


def rel_err(actual, reference):
    """max |actual - reference| relative to the reference's scale, column by column."""
    actual, reference = np.asarray(actual, float), np.asarray(reference, float)
    scale = np.maximum(np.max(np.abs(reference), axis=0), 1e-300)
    return float(np.max(np.max(np.abs(actual - reference), axis=0) / scale))


class Mt19937_64:
    """std::mt19937_64, as the C++ standard specifies it ([rand.predef]: the 10000th output of a
    default-seeded engine, seed 5489, is 9981545732273789042)."""

    N, M = 312, 156
    MASK = (1 << 64) - 1

    def __init__(self, seed):
        self.mt = [seed & self.MASK]
        for i in range(1, self.N):
            prev = self.mt[-1]
            self.mt.append((6364136223846793005 * (prev ^ (prev >> 62)) + i) & self.MASK)
        self.index = self.N

    def __call__(self):
        if self.index >= self.N:
            mt = self.mt
            for i in range(self.N):
                x = (mt[i] & 0xFFFFFFFF80000000) | (mt[(i + 1) % self.N] & 0x7FFFFFFF)
                mt[i] = mt[(i + self.M) % self.N] ^ (x >> 1) ^ (0xB5026F5AA96619E9 if x & 1 else 0)
            self.index = 0
        y = self.mt[self.index]
        self.index += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        y ^= y >> 43
        return y & self.MASK


# ----------------------------------------------------------------------------------------------
# Files

def read_asf_dofs(path):
    """(root order, {bone: [dof, ...]}) from an ASF skeleton."""
    root, bones, name = [], {}, None
    with open(path, newline="") as f:
        for line in f.read().splitlines():
            words = line.split()
            if not words:
                continue
            if words[0] == "order" and not root:
                root = words[1:]
            elif words[0] == "name":
                name = words[1]
            elif words[0] == "dof" and name is not None:
                bones[name] = words[1:]
    return root, bones


class Amc:
    """An AMC file: the header lines, then per frame its number line and segment lines; channel
    names "segment.dof" from the ASF; values as text (tokens) and as numbers."""

    def __init__(self, path, asf_path):
        root, bones = read_asf_dofs(asf_path)
        with open(path, newline="") as f:
            self.text = f.read()
        self.header, self.frame_lines, self.segments, rows = [], [], [], []
        for line in self.text.splitlines():
            words = line.split()
            if len(words) == 1 and words[0].isdigit():
                self.frame_lines.append(line)
                rows.append([])
                continue
            if not rows:
                self.header.append(line)
                continue
            if len(self.frame_lines) == 1:
                self.segments.append(words[0])
            rows[-1].extend(words[1:])
        self.names = []
        for segment in self.segments:
            dofs = root if segment == "root" else bones.get(segment, [])
            self.names.extend("%s.%s" % (segment, dof) for dof in dofs)
        self.tokens = rows
        self.values = np.array([[float(v) for v in row] for row in rows])

    def column(self, name):
        return self.values[:, self.names.index(name)]


class Bvh:
    """A BVH file: the hierarchy text, channel names "JOINT.CHANNEL", the motion values."""

    def __init__(self, path):
        with open(path, newline="") as f:
            lines = f.read().splitlines()
        motion = next(i for i, l in enumerate(lines) if l.strip() == "MOTION")
        self.hierarchy = lines[:motion + 1]
        self.names, joint = [], None
        for line in self.hierarchy:
            words = line.split()
            if words and words[0] in ("ROOT", "JOINT"):
                joint = words[1]
            elif words and words[0] == "End":
                joint = None
            elif words and words[0] == "CHANNELS" and joint is not None:
                self.names.extend("%s.%s" % (joint, c) for c in words[2:])
        self.frames_line = lines[motion + 1]
        self.frame_time = float(lines[motion + 2].split(":")[1])
        self.tokens = [l.split() for l in lines[motion + 3:] if l.strip()]
        self.values = np.array([[float(v) for v in row] for row in self.tokens])

    def column(self, name):
        return self.values[:, self.names.index(name)]


class Csv:
    """A CSV clip: header, optional time column, values (an empty cell is NaN)."""

    def __init__(self, path):
        with open(path, newline="") as f:
            lines = [l for l in f.read().splitlines() if l.strip()]
        self.header = [c.strip() for c in lines[0].split(",")]
        cells = ",".join(lines[1:]).split(",")
        table = np.array([c if c.strip() else "nan" for c in cells], dtype=float)
        table = table.reshape(len(lines) - 1, len(self.header))
        if self.header[0] == "time":
            self.times, self.values, self.names = table[:, 0], table[:, 1:], self.header[1:]
        else:
            self.times, self.values, self.names = None, table, self.header

    def column(self, name):
        return self.values[:, self.names.index(name)]


def write_csv(path, names, values, rate=None, decimals=9):
    """A CSV clip of values rounded to `decimals` (a time column in seconds when rate is
    given); returns the values as written, to the last bit that matters (1 ulp)."""
    values = np.round(np.asarray(values, dtype=float), decimals)
    table, fmt, header = values, ["%%.%df" % decimals] * values.shape[1], list(names)
    if rate:
        table = np.column_stack([np.arange(len(values)) / rate, values])
        fmt, header = ["%.17g"] + fmt, ["time"] + header
    np.savetxt(path, table, fmt=fmt, delimiter=",", header=",".join(header), comments="")
    return values


# ----------------------------------------------------------------------------------------------
# smoothctl's text tables (client/table.h: columns two spaces apart, cells without double
# spaces, a rule of dashes under the header)

def parse_tables(text):
    """{title: (header, [row, ...])} for every table printed after a title line."""
    lines = text.splitlines()
    tables = {}
    for i in range(1, len(lines) - 1):
        if lines[i + 1].startswith("---") and set(lines[i + 1]) == {"-"}:
            title = lines[i - 1].strip()
            header = re.split(r"\s{2,}", lines[i].strip())
            rows = []
            for line in lines[i + 2:]:
                if not line.strip():
                    break
                rows.append(re.split(r"\s{2,}", line.strip()))
            tables[title] = (header, rows)
    return tables


def table_rows(table):
    """A parsed table as {first cell: {column: cell}}."""
    header, rows = table
    return {row[0]: dict(zip(header, row)) for row in rows}
