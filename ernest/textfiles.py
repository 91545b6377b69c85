"""Reading the files users hand us, with one-line errors that name the file.

Every reader of user input goes through :func:`read_bytes` (or :func:`read_text` /
:func:`read_json` on top of it), which

- refuses what is not a regular file *before* opening it, so a FIFO never blocks in
  ``open()`` and ``/dev/zero`` is never read until memory runs out;
- refuses files larger than a cap (:data:`MAX_TEXT_BYTES` for text, callers pass their
  own for images), reading at most cap + 1 bytes even if the file grows meanwhile;
- turns every OS and decoding problem into an :class:`~ernest.errors.InputError` naming
  the file.

:func:`read_json` also refuses JSON nested deeper than :data:`MAX_DEPTH` (instead of a
``RecursionError`` somewhere later).

Examples
--------
>>> read_text("/no/such/file.yaml", "knowledge base file")
Traceback (most recent call last):
...
ernest.errors.InputError: /no/such/file.yaml: no such file
>>> read_text("/dev/null", "plan file")
Traceback (most recent call last):
...
ernest.errors.InputError: /dev/null: not a regular file (a character device); a plan file must be one
>>> nesting_depth([1, [2, {"a": [3]}]])
4
"""
from __future__ import annotations

import json
import math
import os
import stat

from .errors import InputError

#: Largest text input (knowledge bases, plans, grammars, scenes, JSON) in bytes.
MAX_TEXT_BYTES = 64 * 1024 * 1024
#: Deepest nesting of lists and mappings accepted in YAML, JSON and expressions.
MAX_DEPTH = 64

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def _human(n: int) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n} {unit}" if unit == "bytes" else f"{n:g} {unit}"
        n /= 1024
    return str(n)  # pragma: no cover


def check_regular_file(path, kind: str = "file") -> os.stat_result:
    """``os.stat`` of ``path`` if it is a regular file; :class:`InputError` otherwise."""
    name = os.fspath(path) if not isinstance(path, str) else path
    try:
        st = os.stat(name)
    except FileNotFoundError:
        raise InputError("no such file", str(name)) from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", str(name)) from None
    if not stat.S_ISREG(st.st_mode):
        what = next((w for test, w in _KINDS if test(st.st_mode)), "not a regular file")
        if what == "a directory":
            raise InputError(f"is a directory, not a {kind}", str(name))
        raise InputError(f"not a regular file ({what}); a {kind} must be one", str(name))
    return st


def read_bytes(path, kind: str = "file", limit: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Raises
    ------
    ernest.errors.InputError
        Missing, not a regular file (directory, FIFO, device, socket), larger than
        ``limit``, or unreadable -- naming the file.
    """
    name = str(os.fspath(path))
    st = check_regular_file(name, kind)
    if st.st_size > limit:
        raise InputError(f"file too large ({_human(st.st_size)}; the limit for a {kind} is {_human(limit)})", name)
    try:
        # O_NONBLOCK: should the file have been replaced by a FIFO since the stat, open
        # returns at once instead of waiting for a writer.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise InputError(f"is a directory, not a {kind}", name) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", name) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(f"not a regular file; a {kind} must be one", name)
        with os.fdopen(fd, "rb", closefd=True) as fh:
            fd = None
            data = fh.read(limit + 1)
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", name) from None
    finally:
        if fd is not None:
            os.close(fd)
    if len(data) > limit:
        raise InputError(f"file too large (the limit for a {kind} is {_human(limit)})", name)
    return data


def read_text(path, kind: str = "text file", limit: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of ``path`` (see :func:`read_bytes`); :class:`InputError` naming the
    file otherwise. A UTF-8 byte order mark is dropped; NUL bytes are refused."""
    name = str(os.fspath(path))
    data = read_bytes(name, kind, limit)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", name) from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise InputError(f"not a {kind}: contains a NUL byte (binary data?)", name, line)
    return text


def nesting_depth(value) -> int:
    """How deeply lists and mappings nest in ``value`` (0 for a scalar); iterative, so any
    depth can be measured."""
    deepest = 0
    stack = [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            children = v.values()
        elif isinstance(v, (list, tuple)):
            children = v
        else:
            continue
        deepest = max(deepest, d)
        stack.extend((c, d + 1) for c in children)
    return deepest


def loads_json(text: str, file: str | None = None, max_depth: int = MAX_DEPTH):
    """Parse JSON text; :class:`InputError` with line and column for syntax errors, and
    for nesting deeper than ``max_depth``. Non-standard ``NaN``/``Infinity`` and numbers
    beyond the float range (``1e999``) are refused."""
    def bad_constant(c):
        raise ValueError(f"{c} is not valid JSON")

    def finite(text):
        value = float(text)
        if math.isinf(value):
            raise ValueError(f"number {text[:20]} is out of range")
        return value
    try:
        data = json.loads(text, parse_constant=bad_constant, parse_float=finite)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", file, exc.lineno, exc.colno) from None
    except RecursionError:
        raise InputError(f"JSON nested too deeply (more than {max_depth} levels)", file) from None
    except ValueError as exc:  # bad constants, integers with too many digits
        raise InputError(f"not valid JSON: {str(exc).splitlines()[0]}", file) from None
    if nesting_depth(data) > max_depth:
        raise InputError(f"JSON nested too deeply (more than {max_depth} levels)", file)
    return data


def read_json(path, kind: str = "JSON file", limit: int = MAX_TEXT_BYTES, max_depth: int = MAX_DEPTH):
    """The JSON data in ``path`` (see :func:`read_text` and :func:`loads_json`)."""
    name = str(os.fspath(path))
    text = read_text(name, kind, limit)
    if not text.strip():
        raise InputError(f"empty file, not valid JSON (expected a {kind})", name)
    return loads_json(text, name, max_depth)
