"""Errors: the server's status and message as smoothd.Error; local mistakes before sending."""

import grpc
import numpy as np
import pytest

import smoothd
from clips import RATE, noisy_clip


def test_an_out_of_range_parameter_is_invalid_argument_naming_the_field(client):
    y = noisy_clip(100, 2)
    with pytest.raises(smoothd.Error) as raised:
        client.smooth(y, RATE, smoothd.Kalman(measurement_error=0.0))
    # smoothd.proto, message Kalman: measurement_error > 0.
    assert raised.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "kalman.measurement_error = 0" in raised.value.message
    # The range stated is the one GetCapabilities reports.
    info = client.capabilities().filter("kalman").parameter("measurement_error")
    assert info.min == 0 and info.min_exclusive
    assert isinstance(raised.value, Exception)


def test_control_points_beyond_the_frames_name_the_field(client):
    with pytest.raises(smoothd.Error) as raised:
        client.smooth(noisy_clip(50, 1), RATE, smoothd.BSpline(control_points=51))
    assert raised.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "bspline.control_points = 51" in raised.value.message


def test_a_stream_refuses_an_offline_filter(client):
    with pytest.raises(smoothd.Error) as raised:
        with client.stream(2, RATE, smoothd.BSpline(control_points=4)) as stream:
            stream.push(np.zeros(2))
    assert raised.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert "bspline" in raised.value.message


def test_infinite_samples_are_refused_by_the_server(client):
    y = noisy_clip(50, 2)
    y[7, 1] = np.inf  # smoothd.proto: +-Inf is rejected (NaN marks a missing sample).
    with pytest.raises(smoothd.Error) as raised:
        client.smooth(y, RATE, smoothd.NoFilter())
    assert raised.value.code == grpc.StatusCode.INVALID_ARGUMENT


def test_arguments_the_client_cannot_send_raise_before_any_call(client):
    y = noisy_clip(50, 2)
    with pytest.raises(ValueError, match="wire"):
        client.smooth(y, RATE, smoothd.NoFilter(), wire="f16")
    with pytest.raises(ValueError, match="channels: 3 names for 2 channels"):
        client.smooth(y, RATE, smoothd.NoFilter(), channels=["a", "b", "c"])
    with pytest.raises(ValueError, match="derivatives = 1"):
        client.smooth(y, RATE, smoothd.Kalman(), derivatives=1)
    with pytest.raises(ValueError, match="kinds\\[1\\]"):
        client.smooth(y, RATE, smoothd.NoFilter(), kinds=["position", "angle"])
    with client.stream(2, RATE, smoothd.Kalman()) as stream:
        with pytest.raises(ValueError, match="expected \\(2,\\)"):
            stream.push(np.zeros(3))


def test_an_unreachable_server_is_unavailable_after_the_retries():
    # Port 1 on loopback: nothing listens there (connection refused at once).
    with smoothd.Client("127.0.0.1:1", timeout=10, retries=1) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.health()
    assert raised.value.code == grpc.StatusCode.UNAVAILABLE
