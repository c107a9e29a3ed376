"""Synthetic clips the tests share, with what makes them: seeded noise on smooth signals."""

import numpy as np

RATE = 120.0


def noisy_clip(frames: int = 600, channels: int = 3, seed: int = 20240611) -> np.ndarray:
    """(frames, channels): sines of 0.5..2 Hz with offsets, plus 0.05 of Gaussian noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / RATE
    columns = [c + np.sin(2 * np.pi * (0.5 + 0.37 * c) * t + c) for c in range(channels)]
    return np.column_stack(columns) + 0.05 * rng.standard_normal((frames, channels))


def bspline_knots(frames: int, control_points: int, degree: int = 3) -> np.ndarray:
    """The knots of the contract's B-spline (tests/e2e/python_client_test.py): clamped,
    m - p + 1 uniform breakpoints over [0, T], T = (n - 1) / rate, samples at f / rate."""
    span = (frames - 1) / RATE
    return np.r_[[0.0] * degree, np.linspace(0.0, span, control_points - degree + 1),
                 [span] * degree]


def times(frames: int) -> np.ndarray:
    return np.arange(frames) / RATE


def sm1(y) -> float:
    return float(np.sum(np.abs(np.diff(y))))  # The paper's Eq. 9.
