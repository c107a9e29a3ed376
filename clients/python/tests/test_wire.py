"""The sample encodings: f64 raw bytes, f32 raw bytes, the repeated doubles, and the fallback
for a server without raw samples."""

import numpy as np
import pytest

import smoothd
from clips import RATE, noisy_clip
from conftest import require_raw
from smoothd.wires import negotiate, round_to_float32

FILTER = smoothd.BSpline(control_points=60)


def _clip():
    y = noisy_clip(1000, 5) * 1e3  # Values where float32 rounding is visible (ulp ~ 6e-5).
    y[200:230, 2] = np.nan  # A gap: NaN travels in every encoding.
    return y


def _without_raw(server):
    """A client that believes the server lists no raw encodings (a server built before them)."""
    client = smoothd.Client(server.address, timeout=60)
    del client._fetch_capabilities().sample_encodings[:]
    return client


def test_the_server_reads_and_writes_both_raw_encodings(client):
    require_raw(client, "SAMPLE_ENCODING_FLOAT64_LE")
    require_raw(client, "SAMPLE_ENCODING_FLOAT32_LE")
    y = _clip()
    f64 = client.smooth(y, RATE, FILTER, wire="f64")
    f32 = client.smooth(y, RATE, FILTER, wire="f32")
    assert (f64.encoding, f32.encoding) == ("FLOAT64_LE", "FLOAT32_LE")
    # 8 and 4 bytes a value (smoothd.proto, SampleEncoding), plus a little framing.
    values = y.size
    assert 8 * values <= f64.stats.bytes_sent < 8 * values * 1.01
    assert 4 * values <= f32.stats.bytes_sent < 4 * values * 1.01
    assert 4 * values <= f32.stats.bytes_received < 4 * values * 1.05


def test_f64_is_bit_for_bit_the_repeated_double_wire(client):
    require_raw(client, "SAMPLE_ENCODING_FLOAT64_LE")
    y = _clip()
    f64 = client.smooth(y, RATE, FILTER, derivatives=2, wire="f64")
    double = client.smooth(y, RATE, FILTER, derivatives=2, wire="double")
    assert (f64.encoding, double.encoding) == ("FLOAT64_LE", "REPEATED_DOUBLE")
    # Both carry IEEE binary64: the same values, NaN where they are NaN.
    for a, b in ((f64.samples, double.samples), (f64.velocity, double.velocity),
                 (f64.acceleration, double.acceleration)):
        assert a.tobytes() == b.tobytes()
    assert f64.summary == double.summary


def test_f32_is_the_f64_result_of_the_rounded_input_rounded(client, server):
    require_raw(client, "SAMPLE_ENCODING_FLOAT32_LE")
    y = _clip()
    f32 = client.smooth(y, RATE, FILTER, wire="f32")
    assert f32.encoding == "FLOAT32_LE"
    # smoothd.proto, FLOAT32_LE: widened to double on arrival, outputs rounded to float.
    expected = round_to_float32(client.smooth(round_to_float32(y), RATE, FILTER).samples)
    assert f32.samples.dtype == np.float64
    assert f32.samples.tobytes() == expected.tobytes()
    assert np.max(np.abs(f32.samples - client.smooth(y, RATE, FILTER).samples)) > 0  # Rounded.
    # Without raw samples on the server, the client rounds both ways itself: the same numbers.
    with _without_raw(server) as old:
        emulated = old.smooth(y, RATE, FILTER, wire="f32")
    assert emulated.encoding == "REPEATED_DOUBLE"
    assert emulated.samples.tobytes() == f32.samples.tobytes()


def test_a_server_without_raw_samples_gets_the_repeated_doubles(server, client):
    assert negotiate("f64", []) == (smoothd.WIRES["double"], False)
    assert negotiate("f32", []) == (smoothd.WIRES["double"], True)
    y = _clip()
    with _without_raw(server) as old:
        result = old.smooth(y, RATE, FILTER, wire="f64")
        streamed = old.stream(5, RATE, smoothd.Kalman(), wire="f64")
        out = streamed.push(y[:3])
        streamed.close()
    assert result.encoding == "REPEATED_DOUBLE"
    assert result.samples.tobytes() == client.smooth(y, RATE, FILTER).samples.tobytes()
    with client.stream(5, RATE, smoothd.Kalman()) as current:
        assert current.push(y[:3]).tobytes() == out.tobytes()


@pytest.mark.parametrize("wire", ["f32", "double"])
def test_streams_in_every_encoding_match_f64(client, wire):
    y = _clip()[:200]
    y[10, 1] = np.nan
    with client.stream(5, RATE, smoothd.OneEuro(), wire="f64") as exact:
        reference = np.concatenate([exact.push(y[i:i + 7]) for i in range(0, 200, 7)])
    source = round_to_float32(y) if wire == "f32" else y
    if wire == "f32":
        with client.stream(5, RATE, smoothd.OneEuro(), wire="f64") as exact:
            rounded = np.concatenate([exact.push(source[i:i + 7]) for i in range(0, 200, 7)])
        reference = round_to_float32(rounded)
    with client.stream(5, RATE, smoothd.OneEuro(), wire=wire) as other:
        got = np.concatenate([other.push(y[i:i + 7]) for i in range(0, 200, 7)])
        encoding = other.encoding
    assert got.tobytes() == reference.tobytes()
    if wire == "f32":  # Raw when the server has it; else rounded by the client (same values).
        expected = ("FLOAT32_LE" if "SAMPLE_ENCODING_FLOAT32_LE"
                    in client.capabilities().sample_encodings else "REPEATED_DOUBLE")
        assert encoding == expected
