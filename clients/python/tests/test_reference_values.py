"""Client.smooth's numbers against scipy, computed here on the same data."""

import numpy as np
import pytest

import smoothd
from clips import RATE, bspline_knots, noisy_clip, sm1, times
from conftest import require


def rel_err(actual, reference) -> float:
    """max |actual - reference| over the reference's scale (max |reference|)."""
    return float(np.max(np.abs(actual - reference)) / np.max(np.abs(reference)))


@pytest.mark.parametrize("declare_frame_count", [True, False])
def test_bspline_and_its_derivatives_match_make_lsq_spline(client, declare_frame_count):
    interpolate = require("scipy.interpolate")
    y = noisy_clip(600, 3)
    m = 40
    result = client.smooth(y, RATE, smoothd.BSpline(control_points=m), derivatives=2,
                           declare_frame_count=declare_frame_count)
    spline = interpolate.make_lsq_spline(times(600), y, bspline_knots(600, m), k=3)
    # scipy's curve and its first two derivatives (per second), to 1e-9 of their scale (the
    # contract's agreement; observed ~1e-13).
    assert rel_err(result.samples, spline(times(600))) < 1e-9
    assert rel_err(result.velocity, spline.derivative(1)(times(600))) < 1e-9
    assert rel_err(result.acceleration, spline.derivative(2)(times(600))) < 1e-9
    assert result.samples.dtype == np.float64 and result.samples.shape == y.shape
    for c, channel in enumerate(result.channels):
        assert channel.name == "c%d" % c  # The default names.
        assert channel.filter == "bspline" and channel.control_points == m
        # Eq. 9 by numpy on the input and on the output the server returned.
        assert channel.metrics.sm1_before == pytest.approx(sm1(y[:, c]), rel=1e-12)
        assert channel.metrics.sm1_after == pytest.approx(sm1(result.samples[:, c]), rel=1e-9)
        # smoothd.proto: max_abs_deviation is absent when the B-spline was fitted as the
        # frames arrived (frame_count declared).
        assert (channel.metrics.max_abs_deviation is None) == declare_frame_count
    assert result.frames == 600


def test_butterworth_matches_filtfilt_of_butter_with_odd_padding(client):
    signal = require("scipy.signal")
    y = noisy_clip(500, 2)
    result = client.smooth(y, RATE, smoothd.Butterworth(order=3, cutoff_hz=8.0))
    # smoothd.proto: filtfilt(butter(order, cutoff)), odd padding of 3 (order + 1) samples,
    # which is filtfilt's default padlen = 3 max(len(a), len(b)).
    b, a = signal.butter(3, 8.0 / (RATE / 2))
    expected = signal.filtfilt(b, a, y, axis=0, padtype="odd", padlen=3 * (3 + 1))
    assert rel_err(result.samples, expected) < 1e-9


def test_butterworth_on_a_clip_shorter_than_the_padding_pads_frames_minus_one(client):
    signal = require("scipy.signal")
    y = noisy_clip(9, 1)  # Fewer frames than 3 (2 + 1) = 9 + 1.
    result = client.smooth(y, RATE, smoothd.Butterworth())  # Defaults: order 2, 6 Hz.
    b, a = signal.butter(2, 6.0 / (RATE / 2))
    expected = signal.filtfilt(b, a, y, axis=0, padlen=len(y) - 1)  # The proto's rule.
    assert rel_err(result.samples, expected) < 1e-9


def test_savitzky_golay_matches_savgol_filter_interp(client):
    signal = require("scipy.signal")
    y = noisy_clip(400, 3)
    result = client.smooth(y, RATE, smoothd.SavitzkyGolay(window=15, polyorder=4))
    expected = signal.savgol_filter(y, 15, 4, axis=0, mode="interp")
    assert rel_err(result.samples, expected) < 1e-9


def test_running_median_is_median_filter_nearest_bit_for_bit(client):
    ndimage = require("scipy.ndimage")
    y = noisy_clip(300, 2)
    y[[10, 11, 150], 0] += 25.0  # Marker spikes, which a window of 7 removes.
    result = client.smooth(y, RATE, smoothd.RunningMedian(window=7))
    expected = np.column_stack([ndimage.median_filter(y[:, c], size=7, mode="nearest")
                                for c in range(2)])
    # A median is one of its samples: equal bit for bit (README, running median).
    np.testing.assert_array_equal(result.samples, expected)
    assert np.max(np.abs(result.samples[:, 0] - y[:, 0])) > 24.0  # The spikes are gone.
