"""Reading the text files users hand us, with one-line errors that name the file."""
from __future__ import annotations

from pathlib import Path

from .errors import InputError


def read_text(path, kind: str = "text file") -> str:
    """The UTF-8 text of ``path``; :class:`InputError` naming the file otherwise.

    Examples
    --------
    >>> read_text("/no/such/file.yaml", "knowledge base file")
    Traceback (most recent call last):
    ...
    ernest.errors.InputError: /no/such/file.yaml: no such file
    """
    name = str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("no such file", name) from None
    except IsADirectoryError:
        raise InputError(f"is a directory, not a {kind}", name) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", name) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", name) from None
