"""Independent references for the smoothctl tests: readers of the files smoothctl writes, and
the numbers written out from their definitions with numpy/scipy (nothing here calls smoothd's
code).

- B-spline: scipy.interpolate.make_lsq_spline, knots clamped and uniform in time, sample f at
  t = f / rate (the contract: smoothd.proto, message BSpline).
- Moving averages: the textbook definitions with windows truncated at the edges (MATLAB's
  movmean, pandas' rolling(min_periods=1); core/moving_average.h, kTextbook).
- Kalman: the textbook scalar recursion of the paper's Eqs. 6-8 with process noise q.
- SM1, SM2: the paper's Eqs. 9 and 11.
"""

import re

import numpy as np
from scipy.interpolate import make_lsq_spline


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
