"""A PNG reader for the browser's screenshots, with zlib and numpy only (no PIL on the test
machines): 8-bit RGB or RGBA, not interlaced, the five filters of the PNG spec (section 9)."""

import struct
import zlib

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def decode_png(path):
    """The image as a (height, width, 3) uint8 array (alpha dropped)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != _SIGNATURE:
        raise ValueError("%s: not a PNG file" % path)
    pos, idat, header = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        pos += 12 + length
    width, height, depth, color, _, _, interlace = header
    if depth != 8 or color not in (2, 6) or interlace != 0:
        raise ValueError("%s: PNG %r not supported (8-bit RGB/RGBA, not interlaced)" % (path, header))
    bpp = 3 if color == 2 else 4
    stride = width * bpp
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8).reshape(height, stride + 1)
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:]
        if kind == 0:  # None.
            cur = line.copy()
        elif kind == 2:  # Up: vectorizes, uint8 arithmetic wraps mod 256.
            cur = line + prev
        elif kind == 1:  # Sub: a running sum per channel along the row, mod 256.
            sums = np.cumsum(line.reshape(width, bpp).astype(np.int64), axis=0) % 256
            cur = sums.astype(np.uint8).reshape(-1)
        elif kind in (3, 4):  # Average and Paeth depend on the reconstructed left byte.
            filt, up, rec = line.tolist(), prev.tolist(), [0] * stride
            for i in range(stride):
                a = rec[i - bpp] if i >= bpp else 0
                b = up[i]
                if kind == 3:
                    rec[i] = (filt[i] + ((a + b) >> 1)) & 255
                    continue
                c = up[i - bpp] if i >= bpp else 0
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                predictor = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                rec[i] = (filt[i] + predictor) & 255
            cur = np.array(rec, dtype=np.uint8)
        else:
            raise ValueError("%s: row %d has filter type %d" % (path, y, kind))
        out[y] = cur
        prev = cur
    return out.reshape(height, width, bpp)[:, :, :3]


def count_color(image, rgb, tolerance=40):
    """Pixels within `tolerance` of `rgb` in every channel (anti-aliased lines blend with white)."""
    return int(np.sum(np.all(np.abs(image.astype(np.int16) - np.array(rgb)) <= tolerance, axis=2)))
