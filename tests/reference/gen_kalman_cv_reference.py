#!/usr/bin/python3
"""Writes kalman_cv_reference.txt: scipy's numbers for tests/core/filters/kalman_cv_test.cc.

Run with Debian's interpreter (it has numpy and scipy), from anywhere:

    /usr/bin/python3 tests/reference/gen_kalman_cv_reference.py

Two kinds of case, on smoothd's conventions (core/filters/kalman_cv.h, core/signal/clip.h: frame f at
t_f = f / frame_rate, NaN = missing sample, R = measurement_noise^2, q = process_noise):

* Smoothing splines. The RTS smoother of the constant-velocity model with a diffuse prior is the
  natural cubic smoothing spline minimizing sum (y_i - g(t_i))^2 / R + (1 / q) integral g''^2,
  i.e. sum (y_i - g(t_i))^2 + lam integral g''^2 with lam = R / q, which is the objective of
  scipy.interpolate.make_smoothing_spline(t, y, lam=lam) (its docstring). The fit uses the valid
  samples only; position = g(t_f) and velocity = g'(t_f) (per second) at every frame. Outside
  [first, last valid time] a natural spline is linear (g'' = 0 at its end knots), which scipy's
  BSpline does not extrapolate, so there g is continued as its tangent line at the end.
  Before a spline is written it is checked against the dense Reinsch solve of the same objective
  (Green & Silverman 1994, Sec. 2.3: g = (I + lam Q R^-1 Q')^-1 y, on the valid samples), which
  pins scipy's lam convention, and its end second derivatives are checked to be ~0.

* Steady-state gains. scipy.linalg.solve_discrete_are(F', H', Q, R) gives the predicted
  covariance P of the filter's Riccati recursion; gain = P H' / (H P H' + R) and
  filtered_covariance = (I - K H) P.

File format: "#" lines are comments; a case is a block of "key value value ..." lines from
"case NAME" to "end". Doubles are Python repr (shortest round-trip), NaN is "nan".
  frame_rate / measurement_noise / process_noise / lam / frames
  input v ...                          (frames values) for synthetic signals, or
  input_source shared PATH SEGMENT INDEX and input_sum S for the real clip (read in place
                                       from the shared folder; only scipy's outputs are stored)
  position / velocity v ...            (frames values)
  pct_sm1 v                            Eq. 10 of the paper for the spline, when given
  predicted_covariance p00 p01 p11 / gain k0 k1 / filtered_covariance p00 p01 p11
"""

import os
import pathlib

import numpy as np
import scipy
from scipy.interpolate import make_smoothing_spline
from scipy.linalg import solve_discrete_are

HERE = pathlib.Path(__file__).resolve().parent
# $SMOOTHD_SHARED, else ../shared beside the source tree (tests/support/shared_data.h).
SHARED = pathlib.Path(os.environ.get("SMOOTHD_SHARED") or HERE.parent.parent.parent / "shared")
OUT = HERE / "kalman_cv_reference.txt"

DEFAULT_SIGMA = 0.2   # core/filters/kalman_cv.h, ConstantVelocityParams.
DEFAULT_Q = 5e5
REINSCH_CHECK = 1e-9  # scipy vs. the dense Reinsch solve, relative to max|y|.


def mocap_like(rng, n, rate, noise):
    """A few slow sinusoids in degrees plus sensor noise, rounded to 1e-4."""
    t = np.arange(n) / rate
    y = rng.normal(0.0, 30.0) + np.zeros(n)
    for _ in range(4):
        y = y + rng.uniform(1, 40) * np.sin(2 * np.pi * rng.uniform(0.1, 3.0) * t
                                            + rng.uniform(0, 2 * np.pi))
    return np.round(y + rng.normal(0.0, noise, n), 4)


def reinsch(t, y, lam):
    """The natural cubic smoothing spline's values at t, by the dense Reinsch formula."""
    n = t.size
    h = np.diff(t)
    q = np.zeros((n, n - 2))
    r = np.zeros((n - 2, n - 2))
    for j in range(1, n - 1):
        q[j - 1, j - 1] = 1 / h[j - 1]
        q[j, j - 1] = -1 / h[j - 1] - 1 / h[j]
        q[j + 1, j - 1] = 1 / h[j]
        r[j - 1, j - 1] = (h[j - 1] + h[j]) / 3
        if j < n - 2:
            r[j - 1, j] = r[j, j - 1] = h[j] / 6
    k = q @ np.linalg.solve(r, q.T)
    return np.linalg.solve(np.eye(n) + lam * k, y)


def smoothing_spline(y, rate, sigma, q):
    """Position and velocity at every frame of the spline through y's valid samples."""
    lam = sigma * sigma / q
    t_all = np.arange(y.size) / rate
    valid = ~np.isnan(y)
    t, yv = t_all[valid], y[valid]
    spline = make_smoothing_spline(t, yv, lam=lam)
    scale = np.abs(yv).max()
    gap = np.abs(spline(t) - reinsch(t, yv, lam)).max() / scale
    assert gap < REINSCH_CHECK, f"scipy vs Reinsch: {gap}"
    d1, d2 = spline.derivative(1), spline.derivative(2)
    assert abs(d2(t[0])) < 1e-6 * scale * rate**2 and abs(d2(t[-1])) < 1e-6 * scale * rate**2
    pos, vel = spline(t_all), d1(t_all)
    for end, mask in ((t[0], t_all < t[0]), (t[-1], t_all > t[-1])):
        pos[mask] = spline(end) + d1(end) * (t_all[mask] - end)
        vel[mask] = d1(end)
    return lam, pos, vel, gap


def sm1(y):
    return np.abs(np.diff(y)).sum()


def fmt(values):
    return " ".join("nan" if np.isnan(v) else repr(float(v)) for v in values)


def spline_case(out, name, y, rate, sigma, q, shared=None, pct=False):
    lam, pos, vel, gap = smoothing_spline(y, rate, sigma, q)
    out.append(f"# {name}: scipy vs dense Reinsch {gap:.1e} of max|y|")
    out.append(f"case {name}")
    out.append(f"frame_rate {rate!r}")
    out.append(f"measurement_noise {sigma!r}")
    out.append(f"process_noise {q!r}")
    out.append(f"lam {lam!r}")
    out.append(f"frames {y.size}")
    if shared is None:
        out.append(f"input {fmt(y)}")
    else:
        out.append("input_source shared " + " ".join(str(s) for s in shared))
        out.append(f"input_sum {float(np.nansum(y))!r}")
    out.append(f"position {fmt(pos)}")
    out.append(f"velocity {fmt(vel)}")
    if pct:
        out.append(f"pct_sm1 {100 * (sm1(y) - sm1(pos)) / sm1(y)!r}")
    out.append("end")


def riccati_case(out, name, rate, sigma, q):
    dt = 1.0 / rate
    f = np.array([[1.0, dt], [0.0, 1.0]])
    h = np.array([[1.0, 0.0]])
    qm = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    r = np.array([[sigma * sigma]])
    p = solve_discrete_are(f.T, h.T, qm, r)
    # The fixed point of the predicted-covariance recursion, checked rather than trusted.
    k = p @ h.T / (h @ p @ h.T + r)
    filtered = (np.eye(2) - k @ h) @ p
    again = f @ filtered @ f.T + qm
    assert np.abs(again - p).max() < 1e-12 * np.abs(p).max()
    out.append(f"case {name}")
    out.append(f"frame_rate {rate!r}")
    out.append(f"measurement_noise {sigma!r}")
    out.append(f"process_noise {q!r}")
    out.append(f"predicted_covariance {fmt([p[0, 0], p[0, 1], p[1, 1]])}")
    out.append(f"gain {fmt(k[:, 0])}")
    out.append(f"filtered_covariance {fmt([filtered[0, 0], filtered[0, 1], filtered[1, 1]])}")
    out.append("end")


def read_amc_channel(path, segment, index):
    values = []
    for line in path.read_text().splitlines():
        words = line.split()
        if words and words[0] == segment:
            values.append(float(words[1 + index]))
    return np.array(values)


def main():
    rng = np.random.default_rng(20261214)
    out = [f"# Generated by tests/reference/gen_kalman_cv_reference.py with scipy "
           f"{scipy.__version__}, numpy {np.__version__}: make_smoothing_spline, "
           f"solve_discrete_are."]

    spline_case(out, "synthetic_n600_default", mocap_like(rng, 600, 120.0, 0.2), 120.0,
                DEFAULT_SIGMA, DEFAULT_Q)
    spline_case(out, "synthetic_n300_stiff", mocap_like(rng, 300, 120.0, 1.0), 120.0, 1.0, 1e3)
    spline_case(out, "synthetic_n300_loose", mocap_like(rng, 300, 120.0, 0.01), 120.0, 0.01, 1e7)
    spline_case(out, "synthetic_n200_30hz", mocap_like(rng, 200, 30.0, 0.5), 30.0, 0.5, 1e4)

    # Missing samples: a leading run, gaps of 1, 5 and 30 frames, a trailing run.
    y = mocap_like(rng, 400, 120.0, 0.2)
    for first, count in ((0, 7), (50, 1), (120, 5), (200, 30), (389, 11)):
        y[first:first + count] = np.nan
    spline_case(out, "gaps_n400_default", y, 120.0, DEFAULT_SIGMA, DEFAULT_Q)

    amc = SHARED / "data/cmu/11_01.amc"
    y = read_amc_channel(amc, "root", 5)  # The paper's channel 3 (tests/support/amc.h).
    assert y.size == 597
    spline_case(out, "cmu_11_01_rz_default", y, 120.0, DEFAULT_SIGMA, DEFAULT_Q,
                shared=("data/cmu/11_01.amc", "root", 5), pct=True)

    riccati_case(out, "riccati_default", 120.0, DEFAULT_SIGMA, DEFAULT_Q)
    riccati_case(out, "riccati_stiff", 120.0, 1.0, 1e3)
    riccati_case(out, "riccati_30hz", 30.0, 0.5, 1e4)

    OUT.write_text("\n".join(out) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
