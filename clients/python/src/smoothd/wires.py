"""The sample encodings a client may ask for ("f64", "f32", "double") and what each means.

- "f64": raw little-endian binary64 bytes (SAMPLE_ENCODING_FLOAT64_LE): exact, 8 bytes a value.
- "f32": raw little-endian binary32 (SAMPLE_ENCODING_FLOAT32_LE): half the wire. The inputs
  are rounded to float32 before they are sent; the server computes in double from them and
  rounds its outputs to float32 (beyond about 3.4e38: +-Inf). The arrays returned are float64
  holding those float32 values.
- "double": the repeated double fields (SAMPLE_ENCODING_REPEATED_DOUBLE), as every client of
  the contract before the raw fields; exact, 8 bytes a value.

A server that lists no raw encodings in Capabilities.sample_encodings (one built before them)
gets the repeated double fields instead. "f32" then still rounds the inputs and the outputs to
float32 on the client, so the numbers do not depend on the server's version (only the bytes on
the wire do).
"""

from dataclasses import dataclass
from typing import Dict, Iterable, Tuple

import numpy as np

from smoothd.v1 import smoothd_pb2 as pb


@dataclass(frozen=True)
class Wire:
    """One encoding: its name, the SampleEncoding value, the numpy dtype of its values, and
    whether it travels as raw bytes (else the repeated double fields)."""

    name: str
    encoding: int
    dtype: np.dtype
    raw: bool

    @property
    def encoding_name(self) -> str:
        """The SampleEncoding value's name without its prefix: "FLOAT64_LE"."""
        return pb.SampleEncoding.Name(self.encoding).replace("SAMPLE_ENCODING_", "")


WIRES: Dict[str, Wire] = {
    "f64": Wire("f64", pb.SAMPLE_ENCODING_FLOAT64_LE, np.dtype("<f8"), True),
    "f32": Wire("f32", pb.SAMPLE_ENCODING_FLOAT32_LE, np.dtype("<f4"), True),
    "double": Wire("double", pb.SAMPLE_ENCODING_REPEATED_DOUBLE, np.dtype("<f8"), False),
}


def negotiate(wire: str, server_encodings: Iterable[str]) -> Tuple[Wire, bool]:
    """The Wire to use for `wire` with a server listing server_encodings (SampleEncoding
    names), and whether the client must round to float32 itself ("f32" on a server without
    it)."""
    if wire not in WIRES:
        raise ValueError("wire = %r: one of %s" % (wire, ", ".join(WIRES)))
    wanted = WIRES[wire]
    if not wanted.raw or pb.SampleEncoding.Name(wanted.encoding) in set(server_encodings):
        return wanted, False
    return WIRES["double"], wanted.dtype == np.dtype("<f4")


def round_to_float32(values: np.ndarray) -> np.ndarray:
    """values rounded to the nearest float32, as float64 (what the f32 wire carries)."""
    with np.errstate(over="ignore"):
        return values.astype("<f4").astype("<f8")
