"""The ``ernest`` command line: a thin layer over the Python API.

Subcommands come from modules registered under the ``ernest.commands`` entry-point group
(the engine's own commands live in :mod:`ernest.commands`). Each such module has a function
``add_commands(cli)`` that calls :meth:`CommandLine.command` (or :meth:`CommandLine.group`
for nested commands such as ``ernest kb check``) and sets ``func`` on the parser it gets.

Command modules import their heavy dependencies (numpy, networkx, scipy, OpenCV, ...) inside
the handlers, so building the parser -- and ``ernest --help`` -- stays fast.

Exit status (docs/cli.md):

* 0 success (also when standard output is a closed pipe, as in ``ernest ... | head``),
* 1 a negative result: no interpretation, not accepted, infeasible, no model matches,
* 2 bad input or usage: one line on stderr, never a traceback,
* 3 internal error: a bug in ernest (one line; ``ERNEST_DEBUG=1`` shows the traceback),
* 130 interrupted (Ctrl-C), as shells report SIGINT.
"""
from __future__ import annotations

import argparse
import os
import sys
from importlib import metadata
from typing import Callable, Sequence

from .cliutil import check_required_out
from .errors import ErnestError

EXIT_OK, EXIT_REJECTED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class CommandLine:
    """Builds the argparse tree; command modules add their subcommands through it."""

    def __init__(self) -> None:
        self.parser = argparse.ArgumentParser(
            prog="ernest",
            description="Ernest semantic networks for pattern understanding and assembly recognition.")
        self._sub = self.parser.add_subparsers(dest="command", metavar="COMMAND")
        self._groups: dict[str, argparse._SubParsersAction] = {}

    def command(self, name: str, help: str, group: str | None = None) -> argparse.ArgumentParser:
        """Return a new parser for ``ernest [group] name``; set ``func`` on it."""
        sub = self._sub if group is None else self._groups[group]
        return sub.add_parser(name, help=help, description=help)

    def group(self, name: str, help: str) -> None:
        """Declare a command group (``ernest NAME SUBCOMMAND``); idempotent."""
        if name in self._groups:
            return
        p = self._sub.add_parser(name, help=help, description=help)
        self._groups[name] = p.add_subparsers(dest=f"{name}_command", metavar="SUBCOMMAND")
        p.set_defaults(func=lambda args, _p=p: (_p.print_help(), EXIT_BAD_INPUT)[1])


def _command_modules():
    from . import commands as engine_commands
    yield engine_commands
    try:
        eps = metadata.entry_points(group="ernest.commands")
    except Exception:  # pragma: no cover - broken metadata
        eps = ()
    for ep in sorted(eps, key=lambda e: e.name):
        yield ep.load()


def build_parser() -> argparse.ArgumentParser:
    cli = CommandLine()
    for module in _command_modules():
        module.add_commands(cli)
    return cli.parser


class _ArgumentError(Exception):
    pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (also when called from Python)."""
    def error(message: str):  # argparse would exit with a usage block; we want one line
        raise _ArgumentError(message)
    try:
        parser = build_parser()
        for action in [parser] + [a for a in _all_parsers(parser)]:
            action.error = error  # type: ignore[method-assign]
        args = parser.parse_args(argv)
        func: Callable | None = getattr(args, "func", None)
        if func is None:
            parser.print_help()
            return EXIT_BAD_INPUT
        check_required_out(args)
        status = func(args)
        return EXIT_OK if status is None else int(status)
    except _ArgumentError as exc:
        print(f"ernest: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ErnestError as exc:
        print(f"ernest: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("ernest: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_OK
    except RecursionError:
        print("ernest: input nested too deeply", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print("ernest: out of memory (input too big for the budget)", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # never a traceback for the user; ERNEST_DEBUG=1 shows it
        if os.environ.get("ERNEST_DEBUG"):
            raise
        text = " ".join(str(exc).split())
        print(f"ernest: internal error: {type(exc).__name__}: {text}", file=sys.stderr)
        return EXIT_INTERNAL


def _silence_stdout() -> None:
    """After EPIPE, point stdout at /dev/null so the interpreter's final flush is quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _all_parsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield sub
                yield from _all_parsers(sub)


def run() -> None:  # pragma: no cover - console entry
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    run()
