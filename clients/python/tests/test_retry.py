"""Refusals for load: a fake smoothd in this process refuses the first calls RESOURCE_EXHAUSTED,
with or without a google.rpc.RetryInfo in the "grpc-status-details-bin" trailer (as the server's
memory budget does), then answers. The waits are read from a fake clock and sleep put in place
of smoothd._retry's, never from wall time, so every expected number is exact."""

import logging
import os
import re
import threading
from concurrent import futures

import grpc
import numpy as np
import pytest

import smoothd
from smoothd import _retry
from smoothd.v1 import smoothd_pb2 as pb
from smoothd.v1 import smoothd_pb2_grpc as pb_grpc

RATE = 120.0
BUSY = "memory budget: the call needs 48000000 bytes, 1000 are free"
TOO_LARGE = "header: 200000000 samples exceed --max_clip_samples = 100000000"
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))


# ---------------------------------------------------------------------------------------------
# The details, encoded here by hand from the protos' field numbers, independently of the
# client's decoding: google/rpc/status.proto (Status: 1 code, 2 message, 3 details),
# google/protobuf/any.proto (Any: 1 type_url, 2 value), google/rpc/error_details.proto
# (RetryInfo: 1 retry_delay; ErrorInfo: 1 reason), google/protobuf/duration.proto (1 seconds,
# 2 nanos).

def _varint(n):
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _field(number, value):
    if isinstance(value, int):
        return _varint(number << 3) + _varint(value)
    return _varint(number << 3 | 2) + _varint(len(value)) + value


def _any(type_name, value):
    return _field(1, b"type.googleapis.com/" + type_name) + _field(2, value)


def details(message, delay=None, before=None):
    """A serialized google.rpc.Status {8, message, details}: `before` (an Any) first, then a
    RetryInfo of `delay` = (seconds, nanos) when given."""
    out = _field(1, 8) + _field(2, message.encode())
    if before is not None:
        out += _field(3, before)
    if delay is not None:
        duration = _field(1, delay[0]) + _field(2, delay[1])
        out += _field(3, _any(b"google.rpc.RetryInfo", _field(1, duration)))
    return out


class _Status(grpc.Status):
    def __init__(self, code, message, trailers=()):
        self.code, self.details, self.trailing_metadata = code, message, tuple(trailers)


def refusal(message, delay=None, before=None):
    return _Status(grpc.StatusCode.RESOURCE_EXHAUSTED, message,
                   [("grpc-status-details-bin", details(message, delay, before))])


class _RpcError(grpc.RpcError):
    """What a failed call raises, for retry_delay alone."""

    def __init__(self, status):
        self._status = status

    def code(self):
        return self._status.code

    def details(self):
        return self._status.details

    def trailing_metadata(self):
        return self._status.trailing_metadata


# ---------------------------------------------------------------------------------------------
# The fake server

class FakeSmoothd(pb_grpc.SmoothdServicer):
    """Its first `refusals` SmoothClip (or StreamFilter) calls end with `refusal` (after one
    frame of answer when `answer_first`); the others echo the frames back, with a summary."""

    def __init__(self):
        self.refusals, self.refusal, self.answer_first = 0, None, False
        self.calls = 0
        self._lock = threading.Lock()

    def _refused(self):
        with self._lock:
            self.calls += 1
            return self.calls <= self.refusals

    def GetCapabilities(self, request, context):
        return pb.Capabilities(sample_encodings=[pb.SAMPLE_ENCODING_FLOAT64_LE],
                               limits=pb.Limits(max_message_bytes=16 << 20))

    def SmoothClip(self, requests, context):
        header = next(requests).header
        width = len(header.channels)
        if self._refused():
            if self.answer_first:
                yield pb.SmoothClipResponse(frames=pb.ClipFrames(
                    frame_count=1, raw_encoding=pb.SAMPLE_ENCODING_FLOAT64_LE,
                    raw_samples=bytes(8 * width)))
            context.abort_with_status(self.refusal)
        raw = b"".join(r.frames.raw_samples for r in requests)
        frames = len(raw) // 8 // width
        yield pb.SmoothClipResponse(frames=pb.ClipFrames(
            frame_count=frames, raw_encoding=pb.SAMPLE_ENCODING_FLOAT64_LE, raw_samples=raw))
        yield pb.SmoothClipResponse(summary=pb.ClipSummary(frames=frames))

    def StreamFilter(self, requests, context):
        next(requests)  # The config.
        if self._refused():
            context.abort_with_status(self.refusal)
        frames = 0
        for request in requests:
            frames += request.frames.frame_count
            yield pb.StreamFilterResponse(frames=request.frames)
        yield pb.StreamFilterResponse(summary=pb.StreamSummary(frames=frames))


@pytest.fixture
def fake():
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    servicer = FakeSmoothd()
    pb_grpc.add_SmoothdServicer_to_server(servicer, server)
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    servicer.address = "127.0.0.1:%d" % port
    yield servicer
    server.stop(None)


class FakeTime:
    """smoothd._retry's clock and sleep: time passes only when slept; every sleep kept."""

    def __init__(self):
        self.now, self.sleeps = 1000.0, []

    def sleep(self, seconds):
        self.sleeps.append(seconds)
        self.now += seconds


@pytest.fixture
def clock(monkeypatch):
    fake_time = FakeTime()
    monkeypatch.setattr(_retry, "_now", lambda: fake_time.now)
    monkeypatch.setattr(_retry, "_sleep", fake_time.sleep)
    return fake_time


def uniform(monkeypatch, *draws):
    """The jitter's draws in [0, 1), in order."""
    values = iter(draws)
    monkeypatch.setattr(_retry, "_uniform", lambda: next(values))


CLIP = np.arange(12, dtype=np.float64).reshape(6, 2)  # 6 frames x 2 channels.


# ---------------------------------------------------------------------------------------------
# The details

def test_retry_delay_reads_the_retry_info_of_a_resource_exhausted():
    # 1 s + 250,000,000 ns: google.protobuf.Duration's 1.25 s.
    assert _retry.retry_delay(_RpcError(refusal(BUSY, (1, 250000000)))) == 1.25
    reason = _any(b"google.rpc.ErrorInfo", _field(1, b"MEMORY_BUDGET"))
    assert _retry.retry_delay(_RpcError(refusal(BUSY, (2, 0), before=reason))) == 2.0


def test_the_transports_refusal_of_a_new_stream_is_retried_after_a_second():
    # gRPC reports the server transport's RST_STREAM ENHANCE_YOUR_CALM (its resource quota
    # nearly spent) as RESOURCE_EXHAUSTED with this message and no details.
    refused = _Status(grpc.StatusCode.RESOURCE_EXHAUSTED, "Received RST_STREAM with error code 11")
    assert _retry.retry_delay(_RpcError(refused)) == 1.0
    other = _Status(grpc.StatusCode.UNAVAILABLE, "Received RST_STREAM with error code 11")
    assert _retry.retry_delay(_RpcError(other)) is None


def test_retry_delay_is_none_without_a_retry_info_or_for_another_code():
    assert _retry.retry_delay(_RpcError(refusal(TOO_LARGE))) is None
    assert _retry.retry_delay(_RpcError(_Status(grpc.StatusCode.RESOURCE_EXHAUSTED,
                                                TOO_LARGE))) is None
    garbage = _Status(grpc.StatusCode.RESOURCE_EXHAUSTED, BUSY,
                      [("grpc-status-details-bin", b"\xff\xff\xff")])
    assert _retry.retry_delay(_RpcError(garbage)) is None
    busy = refusal(BUSY, (1, 0))
    unavailable = _Status(grpc.StatusCode.UNAVAILABLE, "draining", busy.trailing_metadata)
    assert _retry.retry_delay(_RpcError(unavailable)) is None


def test_the_default_retries_are_smoothctls():
    with open(os.path.join(REPO, "client", "retry.h")) as f:
        smoothctl = int(re.search(r"kDefaultRetries = (\d+);", f.read()).group(1))
    assert _retry.DEFAULT_RETRIES == smoothctl == 5
    with smoothd.Client("127.0.0.1:1") as client:
        assert client.retries == 5


# ---------------------------------------------------------------------------------------------
# SmoothClip

def test_a_refused_clip_is_sent_again_after_the_hint_times_the_jitter(fake, clock, monkeypatch,
                                                                      caplog):
    fake.refusals, fake.refusal = 2, refusal(BUSY, (0, 800000000))
    uniform(monkeypatch, 0.5, 0.5)  # Factor 1 + 0.5 x (1.5 - 1) = 1.25: waits of 1 s.
    caplog.set_level(logging.INFO, logger="smoothd")
    with smoothd.Client(fake.address, timeout=30) as client:
        result = client.smooth(CLIP, RATE, smoothd.NoFilter())
    np.testing.assert_array_equal(result.samples, CLIP)  # The fake's echo of the third call.
    assert fake.calls == 3
    assert clock.sleeps == [1.0, 1.0]
    assert result.stats.attempts == 3
    assert result.stats.retry_wait_seconds == 2.0
    assert [r.getMessage() for r in caplog.records if r.name == "smoothd"] == [
        "SmoothClip: server busy (RESOURCE_EXHAUSTED: %s); retrying in 1.0 s (attempt %d of 6)"
        % (BUSY, n) for n in (2, 3)]


def test_the_wait_is_never_below_the_hint_nor_half_again_above(fake, clock, monkeypatch):
    fake.refusals, fake.refusal = 2, refusal(BUSY, (2, 0))
    # The jitter's two ends: 0, and the largest draw below 1, for which 1 + 0.5 x draw rounds
    # to 1.5 (the range is closed in floating point).
    uniform(monkeypatch, 0.0, np.nextafter(1.0, 0.0))
    with smoothd.Client(fake.address, timeout=30, retries=2) as client:
        client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert clock.sleeps[0] == 2.0
    assert 2.999 < clock.sleeps[1] <= 3.0


def test_random_jitter_spreads_the_waits_within_the_bounds(fake, clock):
    fake.refusals, fake.refusal = 20, refusal(BUSY, (2, 0))
    with smoothd.Client(fake.address, timeout=None, retries=20) as client:
        client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert len(clock.sleeps) == 20
    assert all(2.0 <= s <= 3.0 for s in clock.sleeps), clock.sleeps  # The hint x [1, 1.5].
    # 20 uniform draws all within 0.1 of one another: probability about 20 x 0.1^19.
    assert max(clock.sleeps) - min(clock.sleeps) > 0.2


def test_a_refusal_without_retry_info_is_final(fake, clock):
    fake.refusals, fake.refusal = 1, refusal(TOO_LARGE)
    with smoothd.Client(fake.address, timeout=30) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert raised.value.message == TOO_LARGE
    assert raised.value.retry_delay is None
    assert fake.calls == 1
    assert clock.sleeps == []


def test_no_more_attempts_than_retries_allow(fake, clock, monkeypatch):
    fake.refusals, fake.refusal = 100, refusal(BUSY, (0, 100000000))
    uniform(monkeypatch, 0.0, 0.0, 0.0)
    with smoothd.Client(fake.address, timeout=30, retries=3) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert raised.value.message == BUSY
    assert raised.value.retry_delay == 0.1  # The last refusal's hint, for the caller.
    assert fake.calls == 4  # The first attempt and 3 retries.
    assert clock.sleeps == [0.1, 0.1, 0.1]


def test_zero_retries_never_retries(fake, clock):
    fake.refusals, fake.refusal = 1, refusal(BUSY, (0, 100000000))
    with smoothd.Client(fake.address, timeout=30, retries=0) as client:
        with pytest.raises(smoothd.Error):
            client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert fake.calls == 1
    assert clock.sleeps == []


def test_no_wait_ends_past_the_timeout(fake, clock, monkeypatch):
    # timeout 10 s, waits of exactly 4 s: attempts at 0, 4 and 8 s; a third wait would end at
    # 12 s, past the deadline, so the refusal is raised after three attempts.
    fake.refusals, fake.refusal = 100, refusal(BUSY, (4, 0))
    uniform(monkeypatch, 0.0, 0.0, 0.0)
    with smoothd.Client(fake.address, timeout=10) as client:
        with pytest.raises(smoothd.Error):
            client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert fake.calls == 3
    assert clock.sleeps == [4.0, 4.0]


def test_a_refusal_after_part_of_the_answer_is_not_retried(fake, clock):
    fake.refusals, fake.refusal = 1, refusal(BUSY, (0, 100000000))
    fake.answer_first = True
    with smoothd.Client(fake.address, timeout=30) as client:
        with pytest.raises(smoothd.Error) as raised:
            client.smooth(CLIP, RATE, smoothd.NoFilter())
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert fake.calls == 1
    assert clock.sleeps == []


# ---------------------------------------------------------------------------------------------
# StreamFilter

def test_a_refused_stream_is_opened_again_after_the_hint(fake, clock, monkeypatch):
    fake.refusals, fake.refusal = 2, refusal(BUSY, (0, 800000000))
    uniform(monkeypatch, 0.5, 0.5)
    with smoothd.Client(fake.address, timeout=30) as client:
        with client.stream(2, RATE, smoothd.Kalman()) as stream:  # resume_every = 0.
            out = stream.push_many([CLIP[:2], CLIP[2:]])
            summary = stream.close()
    np.testing.assert_array_equal(np.vstack(out), CLIP)  # The fake's echo, on the third call.
    assert summary.frames == 6
    assert fake.calls == 3
    assert clock.sleeps == [1.0, 1.0]
    assert stream.resumes == 2


def test_a_stream_refused_without_retry_info_ends(fake, clock):
    fake.refusals, fake.refusal = 1, refusal(TOO_LARGE)
    with smoothd.Client(fake.address, timeout=30) as client:
        stream = client.stream(2, RATE, smoothd.Kalman())
        with pytest.raises(smoothd.Error) as raised:
            stream.push(CLIP[0])
    assert raised.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED
    assert raised.value.message == TOO_LARGE
    assert fake.calls == 1
    assert clock.sleeps == []
