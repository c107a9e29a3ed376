"""Trying a call again after the server refused it for load, as smoothctl does
(client/retry.h).

A busy server refuses a call RESOURCE_EXHAUSTED with a google.rpc.RetryInfo in the status's
details (the "grpc-status-details-bin" trailer, a serialized google.rpc.Status): "come back in
retry_delay". Without a RetryInfo, RESOURCE_EXHAUSTED means the call will never fit (a clip over
a hard limit) and is final. The wait is the hint times a factor drawn uniformly between
MIN_JITTER and MAX_JITTER, so that clients refused together do not come back together.

google.rpc.Status and RetryInfo are read with classes made at import from the descriptor set
the package's build wrote from Debian's google/rpc protos (setup.py), in a descriptor pool of
their own: Debian has no googleapis-common-protos, and a second google/rpc/status.proto in the
default pool would clash with that package's where a user has it.
"""

import importlib.resources
import random
import time
from typing import Optional

import grpc
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.message import DecodeError

DEFAULT_RETRIES = 5  # As smoothctl's --retries.
MIN_JITTER, MAX_JITTER = 1.0, 1.5  # The hinted delay times a factor uniform in this range.
UNAVAILABLE_BACKOFF_S = 0.2  # A clip on UNAVAILABLE: up to 0.2 s, 0.4 s, ... (smoothctl batch).
STATUS_DETAILS_KEY = "grpc-status-details-bin"
DESCRIPTOR_SET = "_rpc_status.desc"  # Written by setup.py's build.

# What the tests replace: the clock, the sleep, the jitter's uniform draws in [0, 1).
_now = time.monotonic
_sleep = time.sleep
_uniform = random.Random().random


def _messages():
    files = descriptor_pb2.FileDescriptorSet.FromString(
        importlib.resources.files("smoothd").joinpath(DESCRIPTOR_SET).read_bytes())
    pool = descriptor_pool.DescriptorPool()
    for file in files.file:
        pool.Add(file)
    factory = message_factory.MessageFactory(pool)
    return tuple(factory.GetPrototype(pool.FindMessageTypeByName(name))
                 for name in ("google.rpc.Status", "google.rpc.RetryInfo"))


Status, RetryInfo = _messages()


# gRPC's own refusal of a new stream when the server's transport is short of memory (HTTP/2
# RST_STREAM ENHANCE_YOUR_CALM: RESOURCE_EXHAUSTED with this message and no details). The call
# never started on the server: it is retried after TRANSPORT_RETRY_DELAY seconds (as smoothctl
# does, client/retry.h).
TRANSPORT_REFUSAL = "Received RST_STREAM with error code 11"
TRANSPORT_RETRY_DELAY = 1.0


def retry_delay(error: grpc.RpcError) -> Optional[float]:
    """The seconds a RESOURCE_EXHAUSTED error's RetryInfo asks to wait (a negative hint is 0), or
    TRANSPORT_RETRY_DELAY for the transport's refusal; None for another code, for details that
    are absent or do not parse, and for details without a RetryInfo: a refusal not to retry."""
    if not hasattr(error, "code") or error.code() != grpc.StatusCode.RESOURCE_EXHAUSTED:
        return None
    details_text = error.details() if hasattr(error, "details") else None
    if isinstance(details_text, str) and details_text.startswith(TRANSPORT_REFUSAL):
        return TRANSPORT_RETRY_DELAY
    metadata = error.trailing_metadata() if hasattr(error, "trailing_metadata") else None
    details = next((value for key, value in metadata or () if key == STATUS_DETAILS_KEY), None)
    if not isinstance(details, bytes):
        return None
    try:
        status = Status.FromString(details)
    except DecodeError:
        return None
    for any_ in status.details:
        if any_.Is(RetryInfo.DESCRIPTOR):
            info = RetryInfo()
            any_.Unpack(info)
            return max(0.0, info.retry_delay.seconds + info.retry_delay.nanos / 1e9)
    return None


def jittered(delay: float) -> float:
    """delay times a factor uniform between MIN_JITTER and MAX_JITTER."""
    return delay * (MIN_JITTER + (MAX_JITTER - MIN_JITTER) * _uniform())


class Deadline:
    """One deadline for every attempt of a call, `timeout` seconds from now (None: none)."""

    def __init__(self, timeout: Optional[float]):
        self._at = None if timeout is None else _now() + timeout

    def remaining(self) -> Optional[float]:
        """The timeout of the next attempt (None: none)."""
        return None if self._at is None else max(0.0, self._at - _now())

    def allows(self, wait: float) -> bool:
        """Whether a wait of `wait` seconds ends before the deadline."""
        return self._at is None or _now() + wait < self._at
