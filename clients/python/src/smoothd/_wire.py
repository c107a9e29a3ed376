"""The few pieces of the protobuf wire format (protobuf.dev/programming-guides/encoding) the
clip path writes and reads itself, so that samples go from numpy to the socket and back as
bytes: a packed `repeated double` is exactly its values' little-endian binary64 bytes, and a
`bytes` field is its bytes, so neither is ever converted value by value.
"""

from typing import Iterator, Tuple, Union

VARINT, I64, LEN, I32 = 0, 1, 2, 5

Buffer = Union[bytes, memoryview]


def varint(value: int) -> bytes:
    """The base-128 varint of a non-negative integer."""
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def key(number: int, wire_type: int) -> bytes:
    """A field's key: its number and wire type."""
    return varint((number << 3) | wire_type)


def len_prefix(number: int, length: int) -> bytes:
    """The key and length of a length-delimited field of `length` bytes."""
    return key(number, LEN) + varint(length)


def _read_varint(buf: memoryview, pos: int) -> Tuple[int, int]:
    result = shift = 0
    while True:
        if pos >= len(buf):
            raise ValueError("truncated varint")
        byte = buf[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise ValueError("varint longer than 10 bytes")


def fields(buf: Buffer) -> Iterator[Tuple[int, int, Union[int, memoryview]]]:
    """(number, wire type, value) of each field of a serialized message: an int for a varint,
    a memoryview (no copy) for the others. Groups (deprecated) are refused."""
    view = memoryview(buf)
    pos = 0
    while pos < len(view):
        k, pos = _read_varint(view, pos)
        number, wire_type = k >> 3, k & 7
        if wire_type == VARINT:
            value, pos = _read_varint(view, pos)
            yield number, wire_type, value
        elif wire_type == LEN:
            length, pos = _read_varint(view, pos)
            if pos + length > len(view):
                raise ValueError("truncated field %d" % number)
            yield number, wire_type, view[pos:pos + length]
            pos += length
        elif wire_type in (I64, I32):
            size = 8 if wire_type == I64 else 4
            yield number, wire_type, view[pos:pos + size]
            pos += size
        else:
            raise ValueError("field %d: wire type %d not expected here" % (number, wire_type))
