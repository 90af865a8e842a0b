"""PNG encode/decode for RGB uint8 frames, with only numpy and zlib.

Why not Pillow: the core must not grow a dependency for one image format. Frames are written with the PNG
"Up" filter on every row (one vectorised subtraction, and it compresses camera images well); decoding handles
the filters numpy can undo in bulk (None, Sub, Up) and falls back to Pillow, when installed, for files written
by other tools with Average/Paeth rows.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_COLOR_TYPES = {2: 3, 6: 4, 0: 1}  # PNG colour type -> channels (RGB, RGBA, grey)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def encode_png(image: np.ndarray, level: int = 1) -> bytes:
    """RGB uint8 (H, W, 3) -> PNG bytes. Level 1 zlib: recording speed matters more than a few % of size."""
    img = np.ascontiguousarray(image)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an RGB uint8 image of shape (H, W, 3), got {img.dtype} {img.shape}")
    h, w, _ = img.shape
    rows = img.reshape(h, w * 3)
    filtered = np.empty((h, w * 3 + 1), dtype=np.uint8)
    filtered[:, 0] = 2  # "Up": each byte minus the byte above it
    filtered[0, 1:] = rows[0]
    filtered[1:, 1:] = rows[1:] - rows[:-1]  # uint8 arithmetic wraps mod 256, as the filter defines
    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        _SIGNATURE
        + _chunk(b"IHDR", header)
        + _chunk(b"IDAT", zlib.compress(filtered.tobytes(), level))
        + _chunk(b"IEND", b"")
    )


def decode_png(data: bytes) -> np.ndarray:
    """PNG bytes -> RGB uint8 (H, W, 3). Raises ValueError for data that is not a PNG this can read."""
    if not data.startswith(_SIGNATURE):
        raise ValueError("not PNG data")
    pos, idat, header = len(_SIGNATURE), [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("PNG without IHDR")
    w, h, depth, color, _, _, interlace = header
    if depth != 8 or color not in _COLOR_TYPES or interlace:
        return _decode_with_pillow(data)
    ch = _COLOR_TYPES[color]
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8).reshape(h, w * ch + 1)
    filters, rows = raw[:, 0], raw[:, 1:].copy()
    if np.any(filters > 2):
        return _decode_with_pillow(data)
    for y in range(h):
        f = filters[y]
        if f == 1:  # Sub: running sum along the row, per channel
            rows[y] = (np.cumsum(rows[y].reshape(w, ch), axis=0, dtype=np.uint64) & 0xFF).astype(np.uint8).ravel()
        elif f == 2 and y > 0:
            rows[y] = rows[y] + rows[y - 1]
    img = rows.reshape(h, w, ch)
    if ch == 1:
        img = np.repeat(img, 3, axis=2)
    return np.ascontiguousarray(img[:, :, :3])


def _decode_with_pillow(data: bytes) -> np.ndarray:
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValueError("this PNG uses features only Pillow decodes; pip install pillow") from None
    import io

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.uint8)
