"""The one error type the client raises for a failed call."""

from typing import Optional

import grpc


class Error(Exception):
    """A smoothd call failed.

    Attributes:
        code: the gRPC status (grpc.StatusCode.INVALID_ARGUMENT, UNAUTHENTICATED, ...).
        message: the server's message, which names the field and the reason, e.g.
            "header.filter.bspline.control_points = 2 is below degree + 1 = 4".
    """

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__("%s: %s" % (code.name, message))
        self.code = code
        self.message = message

    @classmethod
    def from_rpc(cls, error: grpc.RpcError) -> "Error":
        """The Error for a grpc.RpcError raised by a call (its code and details)."""
        code: Optional[grpc.StatusCode] = error.code() if hasattr(error, "code") else None
        details = error.details() if hasattr(error, "details") else None
        return cls(code or grpc.StatusCode.UNKNOWN, details or str(error))
