"""Reading and writing images for the vision commands, with one clear error per problem.

:func:`read_image` refuses missing, unreadable, empty, truncated and non-image files and
absurd sizes (:class:`~ernest.errors.InputError` naming the file); grayscale, 16-bit and
RGBA images are converted to 8-bit BGR.

Only regular files are read (never a FIFO or a device), at most :data:`MAX_IMAGE_BYTES`
of them. Decoding happens on bytes we read ourselves, with the C libraries' own messages
(libpng, libjpeg, OpenCV) kept off stderr: when decoding fails, the library's reason
becomes part of the one error line.
"""
from __future__ import annotations

import contextlib
import os
import struct
import sys
import tempfile

os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from ernest.errors import InputError, UsageError  # noqa: E402
from ernest.textfiles import read_bytes  # noqa: E402

MAX_SIDE = 8192
MIN_SIDE = 8
#: Largest image file read, in bytes.
MAX_IMAGE_BYTES = 256 * 1024 * 1024
#: Largest image decoded, in pixels (OpenCV refuses bigger ones before allocating them).
MAX_PIXELS = MAX_SIDE * MAX_SIDE
os.environ.setdefault("OPENCV_IO_MAX_IMAGE_PIXELS", str(MAX_PIXELS))
try:
    cv2.setLogLevel(2)  # errors only (OpenCV's own log; libpng/libjpeg: see _quiet_stderr)
except Exception:  # pragma: no cover - older OpenCV
    pass


@contextlib.contextmanager
def _quiet_stderr(messages: list):
    """Run the block with file descriptor 2 pointing at a temporary file; append what the
    C libraries wrote there to ``messages`` (one string per line)."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable fd 2: nothing to protect
        yield
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read(4096).decode("utf-8", "replace")
            messages.extend(line.strip() for line in text.splitlines() if line.strip())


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
    path = str(os.fspath(path))
    data = read_bytes(path, "image file", MAX_IMAGE_BYTES)
    if not data:
        raise InputError("empty file, not an image", file=path)
    size = _header_size(data)
    if size is not None:
        check_size(*size, file=path)
    if _truncated(data):
        raise InputError("truncated image file", file=path)
    messages: list[str] = []
    try:
        with _quiet_stderr(messages):
            img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        img = None
    if img is None or img.size == 0:
        why = next((m for m in messages if "error" in m.lower()), messages[0] if messages else "")
        why = f" ({why[:120]})" if why else ""
        raise InputError(f"not an image (or a damaged one){why}", file=path)
    check_size(img.shape[1], img.shape[0], file=path)
    return to_bgr8(img, file=path)


def write_image(path, image: np.ndarray):
    """Write ``image`` in the format its extension names (png, jpg, bmp, tif)."""
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"):
        raise UsageError(f"{path}: cannot write images of type {ext or '(none)'!r}; use .png or .jpg")
    params = [cv2.IMWRITE_PNG_COMPRESSION, 9] if ext == ".png" else []
    try:
        with _quiet_stderr([]):
            ok, buf = cv2.imencode(ext, image, params)
    except cv2.error:
        ok = False
    if not ok:
        raise InputError("cannot encode image", file=path)
    try:
        with open(path, "wb") as fh:
            fh.write(buf.tobytes())
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
