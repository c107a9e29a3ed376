"""GetCapabilities as plain dataclasses (`Client.capabilities()`)."""

from dataclasses import dataclass
from typing import Dict, List, Optional


@dataclass
class ParameterInfo:
    """One parameter of a filter: its path in the filter's message ("robust.tuning"), type
    ("int", "double", "enum", "bool"), default (as text), the static range exactly as the server
    enforces it (min / max, None when unbounded; *_exclusive for strict bounds), enum choices,
    description, and the checks that depend on the clip or other parameters (constraints)."""

    name: str
    type: str
    default_value: str
    min: Optional[float]
    max: Optional[float]
    min_exclusive: bool
    max_exclusive: bool
    choices: List[str]
    description: str
    constraints: str


@dataclass
class FilterInfo:
    """A filter: its FilterSpec field name, description, whether SmoothClip (offline) and
    StreamFilter (streaming) accept it, and its parameters."""

    name: str
    description: str
    offline: bool
    streaming: bool
    parameters: List[ParameterInfo]

    def parameter(self, name: str) -> ParameterInfo:
        """The parameter called name (KeyError if the filter has none)."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError("%s has no parameter %r" % (self.name, name))


@dataclass
class Limits:
    """The limits in force: samples of one clip, channels, bytes of one message (requests and
    responses), concurrent calls, and the idle timeout of a stream (0 = never)."""

    max_clip_samples: int
    max_channels: int
    max_message_bytes: int
    max_concurrent_streams: int
    idle_timeout_seconds: float


@dataclass
class Capabilities:
    """The server's version, filters, limits, and the sample encodings it reads and writes
    (names of SampleEncoding values, e.g. "SAMPLE_ENCODING_FLOAT64_LE"; empty for a server
    without raw samples)."""

    version: str
    filters: List[FilterInfo]
    limits: Limits
    sample_encodings: List[str]

    def filter(self, name: str) -> FilterInfo:
        """The filter called name (KeyError if the server has none)."""
        return self.filters_by_name()[name]

    def filters_by_name(self) -> Dict[str, FilterInfo]:
        """name -> FilterInfo."""
        return {f.name: f for f in self.filters}
