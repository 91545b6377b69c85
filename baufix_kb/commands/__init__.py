"""Subcommands of the baufix domain.

Every module in this package that defines ``add_commands(cli)`` is loaded; each issue's
commands live in a module of their own (``plan.py``, ``match.py``, ...).
"""
from __future__ import annotations

import importlib
import pkgutil


def add_commands(cli) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "add_commands"):
            module.add_commands(cli)
