"""viewer/gpu/png.py: write / read 8-bit PNGs with zlib + struct."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from viewer.errors import SemisharpError
from viewer.gpu.png import encode_png, read_png, write_png


def test_roundtrip(tmp_path):
    rng = np.random.default_rng(0)
    for shape in ((1, 1, 3), (7, 5, 3), (64, 33, 3)):
        image = rng.integers(0, 256, shape, dtype=np.uint8)
        path = tmp_path / "a.png"
        write_png(path, image)
        assert np.array_equal(read_png(path), image)
    assert not [p for p in tmp_path.iterdir() if p.name != "a.png"]  # no temporary left behind


def test_file_structure(tmp_path):
    data = encode_png(np.zeros((2, 3, 3), np.uint8))
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    assert struct.unpack(">IIBBBBB", data[16:29]) == (3, 2, 8, 2, 0, 0, 0)
    assert struct.unpack(">I", data[29:33])[0] == zlib.crc32(data[12:29])


def _png(w, h, ctype, rows_with_filters: bytes, palette=None) -> bytes:
    def chunk(k, d):
        return struct.pack(">I", len(d)) + k + d + struct.pack(">I", zlib.crc32(k + d))
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, ctype, 0, 0, 0))
    if palette is not None:
        out += chunk(b"PLTE", palette)
    return out + chunk(b"IDAT", zlib.compress(rows_with_filters)) + chunk(b"IEND", b"")


def test_reads_every_filter_and_colour_type(tmp_path):
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (5, 4, 4), dtype=np.uint8)  # RGBA
    raw = img.reshape(5, 16).astype(np.int64)
    rows = []
    prev = np.zeros(16, np.int64)
    for y, ftype in enumerate([0, 1, 2, 3, 4]):
        line = raw[y]
        left = np.concatenate([np.zeros(4, np.int64), line[:-4]])
        upleft = np.concatenate([np.zeros(4, np.int64), prev[:-4]])
        if ftype == 0:
            f = line
        elif ftype == 1:
            f = line - left
        elif ftype == 2:
            f = line - prev
        elif ftype == 3:
            f = line - (left + prev) // 2
        else:
            p = left + prev - upleft
            pa, pb, pc = abs(p - left), abs(p - prev), abs(p - upleft)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, prev, upleft))
            f = line - pred
        rows.append(bytes([ftype]) + (f % 256).astype(np.uint8).tobytes())
        prev = line
    path = tmp_path / "rgba.png"
    path.write_bytes(_png(4, 5, 6, b"".join(rows)))
    assert np.array_equal(read_png(path), img[:, :, :3])
    grey = rng.integers(0, 256, (3, 4), dtype=np.uint8)
    path.write_bytes(_png(4, 3, 0, b"".join(b"\0" + r.tobytes() for r in grey)))
    assert np.array_equal(read_png(path), np.repeat(grey[:, :, None], 3, 2))
    pal = rng.integers(0, 256, (4, 3), dtype=np.uint8)
    ids = rng.integers(0, 4, (3, 4), dtype=np.uint8)
    path.write_bytes(_png(4, 3, 3, b"".join(b"\0" + r.tobytes() for r in ids), pal.tobytes()))
    assert np.array_equal(read_png(path), pal[ids])


def test_bad_files(tmp_path):
    path = tmp_path / "bad.png"
    path.write_bytes(b"not a png")
    with pytest.raises(SemisharpError, match="bad.png: cannot read PNG"):
        read_png(path)
    with pytest.raises(ValueError):
        encode_png(np.zeros((2, 2), np.uint8))
