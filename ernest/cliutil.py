"""What every ``ernest`` subcommand shares: JSON output, option types, option aliases.

Kept free of heavy imports: command modules use it while the parser is built, and
``ernest --help`` must not load numpy, networkx or scipy (docs/cli.md).

JSON printed by a command is one object with a ``"version"`` key (the version of the
output format, :data:`JSON_VERSION`) and two-space indentation; a command that prints a
stream of objects prints one compact object a line (JSON Lines), each with ``"version"``.

>>> print(json_text({"plan": "a.txt", "structures": 2}))
{
  "version": 1,
  "plan": "a.txt",
  "structures": 2
}
>>> json_line({"word": "bolt"})
'{"version": 1, "word": "bolt"}'
>>> bounded_int(0, 10)("7")
7
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import signal
import sys
import threading
from typing import Any, Callable

from .errors import InputError, UsageError

#: Version of the JSON documents the commands print (docs/schemas/cli-*.json).
JSON_VERSION = 1

#: Largest count any ``--limit``-like option accepts (well inside C ``long`` and SQLite).
MAX_COUNT = 10**9


def _versioned(data: Any) -> dict:
    """``data`` with ``version`` first: a document with a format version of its own (such
    as regions.json) keeps it, everything else gets :data:`JSON_VERSION`."""
    if not isinstance(data, dict):
        raise TypeError("command JSON output must be an object")
    return {"version": data.get("version", JSON_VERSION),
            **{k: v for k, v in data.items() if k != "version"}}


def json_text(data: dict) -> str:
    """``data`` as the JSON document a command prints (``version`` first, indent 2)."""
    return json.dumps(_versioned(data), indent=2, ensure_ascii=False, default=str)


def json_line(data: dict) -> str:
    """``data`` as one line of a JSON Lines stream (``version`` first, no newlines)."""
    return json.dumps(_versioned(data), ensure_ascii=False, default=str)


def print_json(data: dict) -> None:
    """Print :func:`json_text` of ``data`` on standard output."""
    sys.stdout.write(json_text(data) + "\n")


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a crash never leaves half a file in place of a
    good one); ``InputError`` naming the file when it cannot be written."""
    import stat
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        # never replace a device, FIFO or directory by a file: write into a character device
        # (/dev/null, /dev/stdout) as it is, refuse the rest
        if not stat.S_ISCHR(mode):
            raise InputError("cannot write: not a regular file", path)
        try:
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", path) from None
        return
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise InputError(f"cannot write: {exc.strerror or exc}", path) from None


def out_dir(path: str) -> str:
    """Make the output directory ``path`` (with parents); :class:`InputError` naming it when
    it is an existing file, a device, or cannot be made (permissions, a name too long)."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError("cannot write results here: not a directory", path)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot make the directory: {exc.strerror or exc}", path) from None
    return path


def is_regular_output(path: str) -> bool:
    """True if ``path`` does not exist or is a regular file (a picture may go next to it)."""
    import stat
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return True


# ----------------------------------------------------------------------------- option types

def bounded_int(low: int, high: int = MAX_COUNT) -> Callable[[str], int]:
    """An argparse ``type`` accepting integers ``low <= n <= high``; argparse reports a
    violation as one line, ``argument --limit: at most 1000000000, not 99999999999999999999``.

    >>> bounded_int(0)("99999999999999999999")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: at most 1000000000, not 99999999999999999999
    """
    def parse(text: str) -> int:
        try:
            value = int(text.strip(), 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}")
        if value < low:
            raise argparse.ArgumentTypeError(f"at least {low}, not {value}")
        if value > high:
            raise argparse.ArgumentTypeError(f"at most {high}, not {text.strip()}")
        return value
    parse.__name__ = "integer"
    return parse


def positive_seconds(text: str) -> float:
    """An argparse ``type`` for ``--max-seconds``: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, not {text!r}")
    return value


positive_seconds.__name__ = "seconds"


def non_negative(text: str) -> float:
    """An argparse ``type`` for thresholds such as ``--max-distance``: finite, >= 0."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, not {text!r}")
    return value


non_negative.__name__ = "number"


def module_name(text: str) -> str:
    """An argparse ``type`` for ``--module``: a dotted name or a .py file, not empty."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a module name or a .py file, not ''")
    return text


module_name.__name__ = "module"


# ----------------------------------------------------------------------------- shared options

def add_alias(parser, old: str, dest: str, **kwargs) -> None:
    """Accept ``old`` as a hidden spelling of the option stored in ``dest`` (kept for one
    release; docs/cli.md lists them)."""
    parser.add_argument(old, dest=dest, help=argparse.SUPPRESS, **kwargs)


def add_json(parser, help: str = "print the result as JSON") -> None:
    parser.add_argument("--json", action="store_true", help=help)


def add_out(parser, help: str, metavar: str = "PATH", required: bool = False,
            aliases: tuple[str, ...] = ()) -> None:
    """``-o/--out`` (stored in ``args.out``), with old spellings as hidden aliases.

    A required ``--out`` is checked by :func:`check_required_out` after parsing (argparse
    would not count an alias as giving it)."""
    parser.add_argument("-o", "--out", metavar=metavar, help=help + (" (required)" if required else ""))
    for old in aliases:
        add_alias(parser, old, "out", metavar=metavar)
    if required:
        parser.set_defaults(_out_required=True)


def check_required_out(args) -> None:
    """The one-line error argparse gives for a missing required option, for ``-o/--out``."""
    if getattr(args, "_out_required", False) and getattr(args, "out", None) is None:
        raise UsageError("the following arguments are required: -o/--out")


def add_max_seconds(parser, help: str = "time budget in seconds; the result is then flagged "
                                        "partial", default=None) -> None:
    parser.add_argument("--max-seconds", type=positive_seconds, default=default, metavar="S",
                        help=help)


def add_module(parser) -> None:
    parser.add_argument("--module", action="append", metavar="MODULE", type=module_name,
                        help="extra domain module (dotted name or .py file) the KB may call")


# ----------------------------------------------------------------------------- budgets

class BudgetExceeded(UsageError):
    """A command's ``--max-seconds`` ran out before it could finish (exit 2, one line)."""


#: Memory budget of the blocks under :func:`time_limit` (peak resident set size, MiB).
MAX_MEMORY_MB = 1024


def _peak_mb() -> float:
    try:
        import resource
    except ImportError:  # pragma: no cover - not on Unix
        return 0.0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024


@contextlib.contextmanager
def time_limit(seconds: float | None, what: str, max_memory_mb: float = MAX_MEMORY_MB):
    """Raise :class:`BudgetExceeded` in the block once ``seconds`` (wall clock) have passed,
    or once the process's peak memory exceeds ``max_memory_mb``.

    For the commands whose work has no budget of its own (counting, enumeration, grammar
    learning and conversion): a real-time timer, checked four times a second, interrupts the
    Python code wherever it is. Where timers are unavailable (not the main thread, no
    SIGALRM) the block runs unbounded.

    >>> with time_limit(5, "nothing"):
    ...     sum(range(10))
    45
    """
    usable = (hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return
    import time
    start = time.monotonic()
    tick = 0.25 if seconds is None else min(0.25, seconds)

    def check(signum, frame):
        if seconds is not None and time.monotonic() - start >= seconds:
            raise BudgetExceeded(f"{what}: time budget of {seconds:g} s ended "
                                 f"(raise it with --max-seconds)")
        if _peak_mb() > max_memory_mb:
            raise BudgetExceeded(f"{what}: memory budget of {max_memory_mb:g} MiB ended "
                                 f"(the input is too big)")
    previous = signal.signal(signal.SIGALRM, check)
    signal.setitimer(signal.ITIMER_REAL, tick, tick)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def progress_bar(total: int, unit: str, desc: str | None = None, initial: int = 0):
    """A tqdm bar on stderr when stderr is a terminal, else None (the caller then prints a
    plain line per item, which a log keeps readable)."""
    if not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    # no monitor thread: pool workers may be forked from this process later
    tqdm.monitor_interval = 0
    return tqdm(total=total, initial=initial, unit=unit, desc=desc, file=sys.stderr,
                dynamic_ncols=True, leave=False)
