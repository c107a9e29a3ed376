"""Replicas going away: streams resumed from their last token bit for bit, clips retried."""

import threading
import time

import numpy as np

import smoothd
from clips import RATE, noisy_clip

CHANNELS = 4
# Each kind of state a resume token must carry: the scalar Kalman filter, the 1-euro filter,
# the constant-velocity filter and a trailing window.
OVERRIDES = {"c1": smoothd.OneEuro(), "c2": smoothd.ConstantVelocityKalman(
    measurement_noise=0.05), "c3": smoothd.MovingAverage(window=4)}
SIZES = [1, 3, 2, 5, 1, 1, 4, 7]  # Frames a request, cycled: tokens fall inside requests too.


def _batches(y):
    batches, first, i = [], 0, 0
    while first < len(y):
        size = SIZES[i % len(SIZES)]
        batches.append(y[first:first + size])
        first += size
        i += 1
    return batches


def _open(client):
    return client.stream(CHANNELS, RATE, smoothd.Kalman(), overrides=OVERRIDES, resume_every=16)


def test_streams_resume_bit_for_bit_after_their_replica_is_killed(servers):
    a, b = servers(), servers()
    y = noisy_clip(400, CHANNELS)
    batches = _batches(y)
    half = len(batches) // 2

    with smoothd.Client(b.address, timeout=30) as alone, _open(alone) as unbroken:
        expected = [unbroken.push(batch) for batch in batches]
        expected_summary = unbroken.close()

    with smoothd.Client(a.address + "," + b.address, timeout=30) as client:
        for _ in range(4):  # Both replicas connected: round_robin then alternates.
            client.capabilities()
        streams = [_open(client) for _ in range(4)]
        outputs = [[s.push(batch) for batch in batches[:half]] for s in streams]
        a.kill()  # SIGKILL mid-stream: the streams it served fail with UNAVAILABLE.
        for s, out in zip(streams, outputs):
            out += [s.push(batch) for batch in batches[half:]]
        summaries = [s.close() for s in streams]

    # round_robin spread the four streams over the two replicas: those on `a` resumed on `b`.
    assert sum(s.resumes for s in streams) >= 1
    for out, summary in zip(outputs, summaries):
        assert len(out) == len(expected)
        for got, want in zip(out, expected):
            np.testing.assert_array_equal(got, want)  # smoothd.proto: bit for bit.
        assert summary.summary == expected_summary.summary  # The summary too, field for field.


def test_without_resume_tokens_a_lost_replica_ends_the_stream(servers):
    a = servers()
    with smoothd.Client(a.address, timeout=30, retries=1) as client:
        stream = client.stream(2, RATE, smoothd.Kalman())
        stream.push(np.zeros(2))
        a.kill()
        try:
            stream.push(np.zeros(2))
        except smoothd.Error as error:
            assert error.code.name == "UNAVAILABLE"
        else:
            raise AssertionError("a push to a killed server without resume_every succeeded")


def test_a_clip_is_retried_whole_when_its_server_goes_away(servers, smoothd_binary):
    """The server is killed while it computes; another starts on the same port, and the
    client's retry on UNAVAILABLE (200 ms, then 400 ms, ...) gets the whole clip there."""
    first = servers()
    y = noisy_clip(40000, 16)
    with smoothd.Client(first.address, timeout=60) as client:
        expected = client.smooth(y, RATE, smoothd.Whittaker(),
                                 declare_frame_count=False)
        results = []
        call = threading.Thread(target=lambda: results.append(client.smooth(
            y, RATE, smoothd.Whittaker(), declare_frame_count=False)))
        # Choosing lambda by GCV over 40000 x 16 takes the server ~0.6 s after the upload.
        call.start()
        time.sleep(0.15)
        first.kill()
        servers("--listen=" + first.address)  # The later --listen wins over the harness's.
        call.join(60)
    assert results, "the retried call did not finish"
    assert results[0].stats.attempts >= 2
    np.testing.assert_array_equal(results[0].samples, expected.samples)
