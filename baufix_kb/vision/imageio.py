"""Reading and writing images for the vision commands, with one clear error per problem.

:func:`read_image` refuses missing, unreadable, empty, truncated and non-image files and
absurd sizes (:class:`~ernest.errors.InputError` naming the file); grayscale, 16-bit and
RGBA images are converted to 8-bit BGR.
"""
from __future__ import annotations

import os
import struct

import cv2
import numpy as np

from ernest.errors import InputError, UsageError

MAX_SIDE = 8192
MIN_SIDE = 8


def _header_size(data: bytes):
    """(width, height) from a PNG or JPEG header, or None when not found."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24 and data[12:16] == b"IHDR":
        return struct.unpack(">II", data[16:24])
    if data[:2] == b"\xff\xd8":
        i = 2
        while i + 9 < len(data):
            if data[i] != 0xFF:
                return None
            marker = data[i + 1]
            if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
                i += 2
                continue
            seg = struct.unpack(">H", data[i + 2:i + 4])[0]
            if marker in (0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB,
                          0xCD, 0xCE, 0xCF):
                h, w = struct.unpack(">HH", data[i + 5:i + 9])
                return w, h
            i += 2 + seg
    return None


def _truncated(data: bytes) -> bool:
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return b"IEND" not in data[-16:]
    if data[:2] == b"\xff\xd8":
        return b"\xff\xd9" not in data[-32:]
    return False


def check_size(w: int, h: int, file=None):
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise InputError(f"image size {w}x{h} out of range ({MIN_SIDE}..{MAX_SIDE} pixels a side)",
                         file=file)


def to_bgr8(img: np.ndarray, file=None) -> np.ndarray:
    """Convert a decoded image (gray, gray+alpha, BGR, BGRA; 8 or 16 bit, float) to
    8-bit BGR."""
    if img.dtype == np.uint16:
        img = (img / 257.0 + 0.5).astype(np.uint8)
    elif img.dtype in (np.float32, np.float64):
        img = np.clip(img * (255.0 if img.max() <= 1.0 else 1.0), 0, 255).astype(np.uint8)
    elif img.dtype != np.uint8:
        raise InputError(f"unsupported pixel type {img.dtype}", file=file)
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.ndim == 3 and img.shape[2] == 1:
        return cv2.cvtColor(img[:, :, 0], cv2.COLOR_GRAY2BGR)
    if img.ndim == 3 and img.shape[2] == 2:
        return cv2.cvtColor(img[:, :, 0], cv2.COLOR_GRAY2BGR)
    if img.ndim == 3 and img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    if img.ndim == 3 and img.shape[2] == 3:
        return np.ascontiguousarray(img)
    raise InputError(f"unsupported image shape {img.shape}", file=file)


def read_image(path) -> np.ndarray:
    """Read an image file as 8-bit BGR.

    Raises
    ------
    InputError
        Missing, unreadable, empty, truncated or not an image; size out of range.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except IsADirectoryError:
        raise InputError("is a directory, not an image", file=path) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", file=path) from None
    if not data:
        raise InputError("empty file, not an image", file=path)
    size = _header_size(data)
    if size is not None:
        check_size(*size, file=path)
    if _truncated(data):
        raise InputError("truncated image file", file=path)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None or img.size == 0:
        raise InputError("not an image (or a damaged one)", file=path)
    check_size(img.shape[1], img.shape[0], file=path)
    return to_bgr8(img, file=path)


def write_image(path, image: np.ndarray):
    """Write ``image`` in the format its extension names (png, jpg, bmp, tif)."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"):
        raise UsageError(f"{path}: cannot write images of type {ext or '(none)'!r}; use .png or .jpg")
    params = [cv2.IMWRITE_PNG_COMPRESSION, 9] if ext == ".png" else []
    ok, buf = cv2.imencode(ext, image, params)
    if not ok:
        raise InputError("cannot encode image", file=path)
    try:
        with open(path, "wb") as fh:
            fh.write(buf.tobytes())
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
