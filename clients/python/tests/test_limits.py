"""Chunking by bytes: clips past the server's message limit, frames past 1 MiB."""

import grpc
import numpy as np
import pytest

import smoothd
from clips import RATE, noisy_clip
from smoothd.clip import CHUNK_BYTES

SMALL_LIMIT = 64 << 10  # --max_message_bytes of the small server: 64 KiB.


@pytest.fixture(scope="module")
def small(servers):
    return servers("--max_message_bytes=%d" % SMALL_LIMIT)


@pytest.mark.parametrize("wire", ["f64", "f32", "double"])
def test_a_clip_many_times_the_message_limit_is_chunked_under_it(small, client, wire):
    y = noisy_clip(3000, 40)  # 960 kB of doubles: 15 x the limit.
    with smoothd.Client(small.address, timeout=60) as limited:
        assert limited.capabilities().limits.max_message_bytes == SMALL_LIMIT
        result = limited.smooth(y, RATE, smoothd.BSpline(control_points=100), wire=wire)
    reference = client.smooth(y, RATE, smoothd.BSpline(control_points=100), wire=wire)
    # smoothd.proto: the result does not depend on the chunking.
    assert result.samples.tobytes() == reference.samples.tobytes()
    assert result.summary == reference.summary


def test_one_frame_past_the_limit_is_refused_before_sending(small):
    with smoothd.Client(small.address, timeout=60) as limited:
        with pytest.raises(smoothd.Error) as raised:
            limited.smooth(np.zeros((2, 9000)), RATE, smoothd.NoFilter())  # 72 kB a frame.
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert "max_message_bytes = %d" % SMALL_LIMIT in raised.value.message


def test_frames_wider_than_a_chunk_go_one_a_request(servers):
    width = 140000  # 1.12 MB a frame on the f64 wire: more than CHUNK_BYTES.
    assert width * 8 > CHUNK_BYTES
    wide = servers("--max_channels=%d" % width)
    y = np.random.default_rng(5).standard_normal((6, width))
    y[2, 7] = np.nan
    with smoothd.Client(wide.address, timeout=60) as client:
        result = client.smooth(y, RATE, smoothd.NoFilter())
    # NoFilter returns the input unchanged (smoothd.proto), NaN and all.
    assert result.samples.tobytes() == y.tobytes()
    assert result.stats.bytes_sent > y.nbytes
