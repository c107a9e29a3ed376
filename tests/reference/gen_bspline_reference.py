#!/usr/bin/python3
"""Writes bspline_scipy_reference.txt: scipy's least-squares B-splines for bspline_scipy_test.cc.

Run with Debian's interpreter (it has numpy and scipy), from anywhere:

    /usr/bin/python3 tests/reference/gen_bspline_reference.py

Every fit is scipy.interpolate.make_lsq_spline on smoothd's conventions (core/spline/bspline_basis.h,
core/signal/clip.h): frame f at t_f = f / 120 s, clamped uniform knots
np.r_[[0] * p, np.linspace(0, t_end, m - p + 1), [t_end] * p] with t_end = (n - 1) / 120, a
missing sample (NaN in smoothd) given weight 0 (its value replaced by 0, as scipy's docstring
advises). Derivatives are BSpline.derivative(k), per second.

scipy solves the banded normal equations, as smoothd does, so before a fit is written it is
checked against a dense QR least-squares solve (numpy.linalg.lstsq on the design matrix, rows of
missing samples dropped): the reference is the exact solution to ~1e-12, not just "what another
normal-equation solver gets".

File format: "#" lines are comments; a case is a block of "key value value ..." lines from
"case NAME" to "end". Doubles are Python repr (shortest round-trip), NaN is "nan".
  degree p / control_points m / frames n / channels c
  input v ...                      (n * c, frame-major) for synthetic signals, or
  input_source shared PATH SEGMENT INDEX and input_sum S for the real clip (read in place
                                   from the shared folder; only scipy's outputs are stored)
  gaps CHANNEL FIRST COUNT ...     runs of missing samples of one channel (none: no line)
  coefficients v ...               (m * c, row-major: one row a control point)
  frames_evaluated f ...           a subset of frames when n is large
  values / d1 / d2 v ...           (frames_evaluated * c, frame-major); d2 only when p >= 2
  times t ... and time_values / time_d1 / time_d2   the same at random off-grid times
"""

import pathlib

import numpy as np
import scipy
from scipy.interpolate import BSpline, make_lsq_spline

FRAME_RATE = 120.0
HERE = pathlib.Path(__file__).resolve().parent
SHARED = HERE.parent.parent.parent / "shared"  # ../shared beside the source tree.
OUT = HERE / "bspline_scipy_reference.txt"

MAX_EVALUATED_FRAMES = 64
OFF_GRID_TIMES = 12
DENSE_CHECK = 1e-11  # scipy vs. QR, relative to max|y|.


def knots(p, m, n):
    t_end = (n - 1) / FRAME_RATE
    return np.r_[[0.0] * p, np.linspace(0.0, t_end, m - p + 1), [t_end] * p]


def frame_times(n):
    return np.arange(n) / FRAME_RATE


def smooth_noisy(rng, n, scale=40.0):
    """Mocap-like: a few slow sinusoids in degrees plus sensor noise, rounded to 1e-4."""
    t = frame_times(n)
    y = rng.normal(0.0, scale)
    for _ in range(4):
        y = y + rng.uniform(1, scale) * np.sin(2 * np.pi * rng.uniform(0.1, 3.0) * t
                                               + rng.uniform(0, 2 * np.pi))
    y = y + rng.normal(0.0, 0.5, n)
    return np.round(y, 4)


def random_walk(rng, n):
    return np.round(np.cumsum(rng.normal(0.0, 1.0, n)), 4)


def punch_gaps(rng, y, count, longest, edges=False):
    """NaN runs of 1..longest frames, at least 3 * longest apart; with edges, the first and the
    last frames are missing too (the clip's ends are the easiest place to break a fit)."""
    n = y.size
    y = y.copy()
    starts = []
    while len(starts) < count:
        s = int(rng.integers(1, n - longest - 1))
        if all(abs(s - o) > 3 * longest for o in starts):
            starts.append(s)
    for s in starts:
        y[s:s + int(rng.integers(1, longest + 1))] = np.nan
    if edges:
        y[:2] = np.nan
        y[-3:] = np.nan
    return y


def gap_runs(column):
    missing = np.r_[False, np.isnan(column), False]
    edges = np.flatnonzero(missing[1:] != missing[:-1])
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2])]


def fit_channel(p, m, y):
    """scipy's fit of one channel, checked against dense QR on the valid samples."""
    n = y.size
    t = knots(p, m, n)
    x = frame_times(n)
    valid = ~np.isnan(y)
    spline = make_lsq_spline(x, np.where(valid, y, 0.0), t, k=p, w=valid.astype(float))

    design = BSpline.design_matrix(x[valid], t, p).toarray()
    dense = np.linalg.lstsq(design, y[valid], rcond=None)[0]
    scale = np.max(np.abs(y[valid]))
    error = np.max(np.abs(spline.c - dense)) / scale
    assert error < DENSE_CHECK, f"scipy vs. QR {error:.3g} (p={p}, m={m}, n={n})"
    # Every knot span holds data: the fit needs no regularization in smoothd either.
    spans = np.searchsorted(t[p:m + 1], x[valid], side="right")
    assert np.all(np.isin(np.arange(1, m - p + 1), spans)), "a knot span has no data"
    return spline, error


def evaluated_frames(n, rng):
    if n <= MAX_EVALUATED_FRAMES:
        return np.arange(n)
    inner = rng.choice(np.arange(3, n - 3), MAX_EVALUATED_FRAMES - 6, replace=False)
    return np.unique(np.r_[0, 1, 2, inner, n - 3, n - 2, n - 1])


def fmt(values):
    return " ".join(repr(float(v)) if not np.isnan(v) else "nan" for v in np.ravel(values))


def write_case(out, rng, name, p, m, y, source=None):
    """y: n x c. source: (path, segment, index) of a shared clip, else the input is written."""
    y = np.asarray(y, dtype=float).reshape(y.shape[0], -1)
    n, c = y.shape
    splines, errors = zip(*(fit_channel(p, m, y[:, j]) for j in range(c)))

    # A derivative of order p is piecewise constant: at a frame on an interior knot the span
    # chosen (left or right) would decide the value. Keep every frame off the knots.
    t = knots(p, m, n)
    interior = t[p + 1:m]
    nearest = np.min(np.abs(frame_times(n)[:, None] - interior[None, :])) if interior.size else 1
    assert p > 2 or nearest > 1e-6, f"{name}: a frame lies on a knot"

    frames = evaluated_frames(n, rng)
    times = np.sort(rng.uniform(0.0, (n - 1) / FRAME_RATE, OFF_GRID_TIMES))

    lines = [f"case {name}", f"degree {p}", f"control_points {m}", f"frames {n}", f"channels {c}"]
    if source is None:
        lines.append("input " + fmt(y))
    else:
        lines.append("input_source shared " + " ".join(str(s) for s in source))
        lines.append("input_sum " + repr(float(np.sum(y))))
    for j in range(c):
        runs = gap_runs(y[:, j])
        if runs:
            lines.append(f"gaps {j} " + " ".join(f"{a} {b}" for a, b in runs))
    lines.append("coefficients " + fmt(np.stack([s.c for s in splines], axis=1)))
    lines.append("frames_evaluated " + " ".join(str(int(f)) for f in frames))
    lines.append("times " + fmt(times))
    for order, key in ((0, "values"), (1, "d1"), (2, "d2")):
        if order > p:
            continue
        curves = [s if order == 0 else s.derivative(order) for s in splines]
        lines.append(key + " " + fmt(np.stack([s(frame_times(n)[frames]) for s in curves], 1)))
        lines.append("time_" + key + " " + fmt(np.stack([s(times) for s in curves], 1)))
    lines.append("end")
    out.write("\n".join(lines) + "\n")
    print(f"{name:28s} p={p} m={m:4d} n={n:5d} c={c}  scipy vs. QR {max(errors):.2e}")


def main():
    rng = np.random.default_rng(20240611)
    amc = SHARED / "data/cmu/11_01.amc"
    rz = np.array([float(line.split()[6]) for line in amc.read_text().splitlines()
                   if line.startswith("root ")])
    assert rz.size == 597, rz.size

    with OUT.open("w") as out:
        out.write(f"# Generated by tests/reference/gen_bspline_reference.py with scipy "
                  f"{scipy.__version__}, numpy {np.__version__}: "
                  f"scipy.interpolate.make_lsq_spline and BSpline.derivative.\n"
                  f"frame_rate {FRAME_RATE!r}\n")
        # Degrees 1-5 on random signals; m - p and n - 1 coprime keeps frames off the knots.
        write_case(out, rng, "random_p1_n50_m10", 1, 10, smooth_noisy(rng, 50))
        write_case(out, rng, "random_p2_n200_m41", 2, 41, smooth_noisy(rng, 200))
        write_case(out, rng, "random_p3_n50_m4", 3, 4, smooth_noisy(rng, 50))  # one span
        write_case(out, rng, "random_p3_n200_m60", 3, 60, random_walk(rng, 200))
        write_case(out, rng, "random_p4_n597_m150", 4, 150, smooth_noisy(rng, 597))
        write_case(out, rng, "random_p5_n200_m40", 5, 40, random_walk(rng, 200))
        write_case(out, rng, "random_p5_n2000_m400", 5, 400, smooth_noisy(rng, 2000))
        write_case(out, rng, "random_p1_n2000_m400", 1, 400, random_walk(rng, 2000))
        # Missing samples: weight 0 in scipy. Gaps of at most 5 frames, spans of ~10-20 frames.
        write_case(out, rng, "gaps_p3_n2000_m100", 3, 100,
                   punch_gaps(rng, smooth_noisy(rng, 2000), 25, 5, edges=True))
        write_case(out, rng, "gaps_p1_n200_m21", 1, 21,
                   punch_gaps(rng, random_walk(rng, 200), 6, 3, edges=True))
        write_case(out, rng, "gaps_p5_n597_m60", 5, 60,
                   punch_gaps(rng, smooth_noisy(rng, 597), 12, 4))
        # The paper's channel 3 (CMU 11_01, root RZ), read in place by the test.
        source = ("data/cmu/11_01.amc", "root", 5)
        write_case(out, rng, "cmu_11_01_rz_p1_m200", 1, 200, rz, source)
        write_case(out, rng, "cmu_11_01_rz_p2_m99", 2, 99, rz, source)
        write_case(out, rng, "cmu_11_01_rz_p3_m60", 3, 60, rz, source)
        write_case(out, rng, "cmu_11_01_rz_p5_m150", 5, 150, rz, source)
        # Several channels in one fit: two share a gap pattern, one has its own. scipy's
        # make_lsq_spline takes one weight vector for all columns, so each is fitted alone.
        full = [smooth_noisy(rng, 597), random_walk(rng, 597)]
        pattern = punch_gaps(rng, np.zeros(597), 10, 4)
        other = punch_gaps(rng, np.zeros(597), 8, 3, edges=True)
        channels = np.stack([full[0], smooth_noisy(rng, 597) + pattern, full[1],
                             random_walk(rng, 597) + pattern, smooth_noisy(rng, 597) + other], 1)
        write_case(out, rng, "multi_p3_n597_m80_c5", 3, 80, channels)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
