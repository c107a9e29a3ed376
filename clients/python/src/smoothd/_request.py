"""The parts of a ClipHeader and a StreamConfig that both calls build the same way: channels,
their kinds, and the per-channel overrides."""

from typing import Any, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

from smoothd import _convert
from smoothd.filters import FilterLike, filter_spec
from smoothd.v1 import smoothd_pb2 as pb

Kind = Union[int, str]
OverrideKey = Union[str, Sequence[str]]
Overrides = Union[Mapping[Any, FilterLike], Iterable[Tuple[Any, FilterLike]],
                  Iterable[pb.ChannelOverride]]

KIND_PREFIX = "kind:"


def channel_names(count: int, names: Optional[Sequence[str]]) -> List[str]:
    """names, or "c0".."c{count-1}"; their number must be count."""
    if names is None:
        return ["c%d" % i for i in range(count)]
    names = [str(n) for n in names]
    if len(names) != count:
        raise ValueError("channels: %d names for %d channels" % (len(names), count))
    return names


def channels(names: Sequence[str], kinds: Optional[Sequence[Kind]]) -> List[pb.Channel]:
    """The Channel messages; kinds (ChannelKind values or "position", "rotation_degrees",
    "other") default to unspecified, which the server treats as other."""
    if kinds is None:
        return [pb.Channel(name=n) for n in names]
    if len(kinds) != len(names):
        raise ValueError("kinds: %d kinds for %d channels" % (len(kinds), len(names)))
    enum_type = pb.ChannelKind.DESCRIPTOR
    return [pb.Channel(name=n, kind=_convert.enum_value(enum_type, k, "kinds[%d]" % i))
            for i, (n, k) in enumerate(zip(names, kinds))]


def overrides(given: Optional[Overrides]) -> List[pb.ChannelOverride]:
    """ChannelOverride messages, in order (a later one wins over an earlier one).

    given: a mapping (or pairs) key -> filter, where key is a channel name, a list or tuple of
    names, or "kind:position" / "kind:rotation_degrees" / "kind:other" for every channel of a
    kind; or ChannelOverride messages. Names win over kinds (the server's rule).
    """
    if given is None:
        return []
    items = given.items() if isinstance(given, Mapping) else given
    out = []
    for item in items:
        if isinstance(item, pb.ChannelOverride):
            out.append(item)
            continue
        key, filter = item
        override = pb.ChannelOverride(filter=filter_spec(filter))
        if isinstance(key, str) and key.startswith(KIND_PREFIX):
            override.kind = _convert.enum_value(pb.ChannelKind.DESCRIPTOR,
                                                key[len(KIND_PREFIX):], "overrides[%r]" % key)
        elif isinstance(key, str):
            override.channels.append(key)
        else:
            override.channels.extend(str(k) for k in key)
        out.append(override)
    return out
