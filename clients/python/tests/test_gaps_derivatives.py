"""Missing samples (NaN) filled, and the derivatives a B-spline returns."""

import numpy as np
import pytest

import smoothd
from clips import RATE, bspline_knots, noisy_clip, times
from conftest import require


def test_a_bspline_fills_short_gaps_as_make_lsq_spline_with_zero_weights(client):
    interpolate = require("scipy.interpolate")
    y = noisy_clip(600, 2)
    y[100:106, 0] = np.nan  # Shorter than a knot span (600 / 36 frames): plain least squares.
    y[400:403, 1] = np.nan
    m = 40
    result = client.smooth(y, RATE, smoothd.BSpline(control_points=m), derivatives=1)
    for c in range(2):
        valid = ~np.isnan(y[:, c])
        # README: gaps that leave every knot span a sample keep the plain least-squares fit,
        # scipy's make_lsq_spline with zero weights (here: the valid samples alone).
        spline = interpolate.make_lsq_spline(times(600)[valid], y[valid, c],
                                             bspline_knots(600, m), k=3)
        expected = spline(times(600))
        assert np.max(np.abs(result.samples[:, c] - expected)) < 1e-9 * np.max(np.abs(expected))
        assert np.max(np.abs(result.velocity[:, c] - spline.derivative()(times(600)))) < 1e-7
    assert np.all(np.isfinite(result.samples))  # Filled.
    first = result.channels[0]
    assert [(g.first_frame, g.frame_count, g.filled) for g in first.gaps] == [(100, 6, True)]
    assert first.gap_fill == "spline" and not first.regularized
    assert first.metrics.valid_samples == 594


def test_a_long_gap_is_regularized_and_filled_close_to_the_line(client):
    t = times(600)
    y = np.column_stack([2.0 + 0.5 * t])  # A straight line, which the gap penalty leaves exact.
    y[200:300] = np.nan  # 100 frames: empties knot spans of m = 100 (6 frames a span).
    result = client.smooth(y, RATE, smoothd.BSpline(control_points=100))
    assert result.channels[0].regularized
    # README: both penalties vanish on straight lines, which gaps leave exact.
    np.testing.assert_allclose(result.samples[:, 0], 2.0 + 0.5 * t, atol=1e-6)


def test_filters_that_interpolate_report_it_and_return_finite_values(client):
    y = noisy_clip(300, 1)
    y[50:60] = np.nan
    for f, fill in [(smoothd.Butterworth(), "interpolation"),
                    (smoothd.SavitzkyGolay(), "interpolation"), (smoothd.Whittaker(), "penalty"),
                    (smoothd.ConstantVelocityKalman(), "smoother")]:
        result = client.smooth(y, RATE, f)
        assert result.channels[0].gap_fill == fill
        assert np.all(np.isfinite(result.samples)), fill


def test_derivatives_of_a_straight_line_are_its_slope_and_zero(client):
    t = times(240)
    y = np.column_stack([1.0 + 3.0 * t, -2.0 * t])  # Slopes 3 and -2 per second.
    for f in (smoothd.BSpline(control_points=20), smoothd.PSpline(lambda_=1.0)):
        result = client.smooth(y, RATE, f, derivatives=2)
        # An exact line is in every spline space: velocity its slope, acceleration 0.
        np.testing.assert_allclose(result.velocity, np.broadcast_to([3.0, -2.0], y.shape),
                                   atol=1e-6)
        np.testing.assert_allclose(result.acceleration, 0.0, atol=1e-4)
    assert client.smooth(y, RATE, smoothd.BSpline(control_points=20)).velocity is None


def test_one_channel_as_a_1d_array_comes_back_1d(client):
    y = noisy_clip(200, 1)[:, 0]
    result = client.smooth(y, RATE, smoothd.BSpline(control_points=10), derivatives=1)
    assert result.samples.shape == (200,) and result.velocity.shape == (200,)


@pytest.mark.parametrize("raw_rotations, unwrapped", [(False, True), (True, False)])
def test_rotation_channels_are_unwrapped_unless_asked_not_to(client, raw_rotations, unwrapped):
    t = times(240)
    yaw = (170.0 + 40.0 * t + 180.0) % 360.0 - 180.0  # Turns through +-180 degrees.
    result = client.smooth(yaw, RATE, smoothd.BSpline(control_points=30),
                           kinds=["rotation_degrees"], raw_rotations=raw_rotations)
    assert result.channels[0].unwrapped == unwrapped
    if unwrapped:  # The turn smoothed as the turn it is: within a degree of the input.
        error = (result.samples - yaw + 180.0) % 360.0 - 180.0
        assert np.max(np.abs(error)) < 1.0
