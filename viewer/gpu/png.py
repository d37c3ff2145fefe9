"""PNG files of 8-bit RGB images with zlib and struct only (no imaging library).

``write_png`` writes colour type 2 (RGB), bit depth 8, every row filtered with "Sub" (good
compression for rendered images), atomically (temporary file + os.replace).  ``read_png`` reads
8-bit greyscale, grey + alpha, RGB, RGBA and palette images, non-interlaced, any filter, and
returns RGB (alpha dropped).
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from ..atomic import atomic_output
from ..errors import SemisharpError

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def encode_png(image: np.ndarray) -> bytes:
    """The PNG bytes of an (h, w, 3) uint8 image."""
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) uint8 image, got {image.shape} {image.dtype}")
    h, w, _ = image.shape
    rows = image.reshape(h, w * 3)
    sub = rows.copy()
    sub[:, 3:] = rows[:, 3:] - rows[:, :-3]  # uint8 arithmetic wraps mod 256, as the filter needs
    raw = np.concatenate([np.ones((h, 1), np.uint8), sub], axis=1).tobytes()
    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return _SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b"")


def write_png(path, image: np.ndarray) -> None:
    """Write an (h, w, 3) uint8 image to ``path`` atomically."""
    data = encode_png(image)
    with atomic_output(path) as tmp:
        try:
            Path(tmp).write_bytes(data)
        except OSError as err:
            raise SemisharpError(f"cannot write: {err.strerror}", str(path)) from None


def _unfilter(data: bytes, h: int, stride: int, bpp: int) -> np.ndarray:
    rows = np.frombuffer(data, np.uint8)
    if rows.size != h * (stride + 1):
        raise ValueError("image data has the wrong size")
    rows = rows.reshape(h, stride + 1)
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.uint8)
    for y in range(h):
        ftype, line = rows[y, 0], rows[y, 1:]
        if ftype == 0:
            cur = line.copy()
        elif ftype == 1:  # Sub: running sum per channel, mod 256
            pad = (-stride) % bpp
            cols = np.concatenate([line, np.zeros(pad, np.uint8)]).reshape(-1, bpp).astype(np.int64)
            cur = (np.cumsum(cols, axis=0) % 256).astype(np.uint8).ravel()[:stride]
        elif ftype == 2:  # Up
            cur = line + prev
        elif ftype in (3, 4):  # Average, Paeth: sequential within the row
            cur = np.zeros(stride, np.int64)
            line_i, prev_i = line.astype(np.int64), prev.astype(np.int64)
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                b = prev_i[x]
                if ftype == 3:
                    pred = (a + b) // 2
                else:
                    c = prev_i[x - bpp] if x >= bpp else 0
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line_i[x] + pred) % 256
            cur = cur.astype(np.uint8)
        else:
            raise ValueError(f"unknown PNG filter {ftype}")
        out[y] = cur
        prev = cur
    return out


def read_png(path) -> np.ndarray:
    """Read an 8-bit, non-interlaced PNG as an (h, w, 3) uint8 RGB image."""
    data = Path(path).read_bytes()
    try:
        if not data.startswith(_SIGNATURE):
            raise ValueError("not a PNG file")
        pos, idat, palette, header = 8, [], None, None
        while pos < len(data):
            (length,) = struct.unpack(">I", data[pos:pos + 4])
            kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
            pos += 12 + length
            if kind == b"IHDR":
                header = struct.unpack(">IIBBBBB", body)
            elif kind == b"PLTE":
                palette = np.frombuffer(body, np.uint8).reshape(-1, 3)
            elif kind == b"IDAT":
                idat.append(body)
            elif kind == b"IEND":
                break
        if header is None:
            raise ValueError("no IHDR chunk")
        w, h, depth, ctype, _, _, interlace = header
        if depth != 8 or interlace != 0 or ctype not in _CHANNELS:
            raise ValueError(f"unsupported PNG (bit depth {depth}, colour type {ctype}, interlace {interlace})")
        ch = _CHANNELS[ctype]
        pixels = _unfilter(zlib.decompress(b"".join(idat)), h, w * ch, ch).reshape(h, w, ch)
    except (ValueError, struct.error, zlib.error) as err:
        raise SemisharpError(f"cannot read PNG: {err}", str(path)) from None
    if ctype == 3:
        if palette is None:
            raise SemisharpError("cannot read PNG: palette image without PLTE", str(path))
        return palette[pixels[:, :, 0]]
    if ch in (1, 2):
        return np.repeat(pixels[:, :, :1], 3, axis=2)
    return np.ascontiguousarray(pixels[:, :, :3])
