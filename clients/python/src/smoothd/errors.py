"""The one error type the client raises for a failed call."""

from typing import Optional

import grpc

from smoothd import _retry


class Error(Exception):
    """A smoothd call failed.

    Attributes:
        code: the gRPC status (grpc.StatusCode.INVALID_ARGUMENT, UNAUTHENTICATED, ...).
        message: the server's message, which names the field and the reason, e.g.
            "header.filter.bspline.control_points = 2 is below degree + 1 = 4".
        retry_delay: for RESOURCE_EXHAUSTED, the seconds the server asked to wait before
            trying again (its google.rpc.RetryInfo: busy, after the client's own retries ran
            out); None when it gave no hint (the call will never fit) and for other codes.
    """

    def __init__(self, code: grpc.StatusCode, message: str,
                 retry_delay: Optional[float] = None):
        super().__init__("%s: %s" % (code.name, message))
        self.code = code
        self.message = message
        self.retry_delay = retry_delay

    @classmethod
    def from_rpc(cls, error: grpc.RpcError) -> "Error":
        """The Error for a grpc.RpcError raised by a call (its code, details and retry hint)."""
        code: Optional[grpc.StatusCode] = error.code() if hasattr(error, "code") else None
        details = error.details() if hasattr(error, "details") else None
        return cls(code or grpc.StatusCode.UNKNOWN, details or str(error),
                   _retry.retry_delay(error))
