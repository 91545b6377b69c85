"""Which functions a knowledge base may call.

A KB names functions as ``module.function``. ``module`` is ``ernest`` (the engine's
generic functions in :mod:`ernest.builtin`), the name of a domain module registered under
the ``ernest.domains`` entry-point group, or a module the user passed explicitly
(``--module``, :func:`ernest.load_kb` ``modules=``). A module offers the functions in its
``FUNCTIONS`` dict, or else its public functions defined in it. Nothing else is callable.
"""
from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
from functools import lru_cache
from importlib import metadata
from types import ModuleType
from typing import Callable, Iterable

from .errors import KnowledgeBaseError


@lru_cache(maxsize=1)
def registered_domains() -> dict[str, str]:
    """Entry-point name → module path of every registered domain module."""
    found = {"ernest": "ernest.builtin"}
    try:
        for ep in metadata.entry_points(group="ernest.domains"):
            found.setdefault(ep.name, ep.value.split(":")[0])
    except Exception:  # pragma: no cover - broken metadata must not stop the engine
        pass
    return found


def _load_module(spec: str) -> tuple[str, ModuleType]:
    """Import a module given as a dotted path or a ``.py`` file; return (name, module).

    Whatever the module's code raises while it is imported -- even ``SystemExit`` -- becomes
    one :class:`KnowledgeBaseError` (Ctrl-C stays an interrupt).
    """
    if not spec or not spec.strip():
        raise KnowledgeBaseError("empty module name (expected a dotted name or a .py file)")
    if spec.endswith(".py") or os.sep in spec:
        if not os.path.isfile(spec):
            raise KnowledgeBaseError(f"module file {spec!r} does not exist or is not a regular file")
        name = os.path.splitext(os.path.basename(spec))[0]
        if not spec.endswith(".py"):
            raise KnowledgeBaseError(f"module file {spec!r} is not a .py file")
        module_spec = importlib.util.spec_from_file_location(f"ernest_user_{name}", spec)
        if module_spec is None or module_spec.loader is None:
            raise KnowledgeBaseError(f"cannot load module {spec!r}")
        module = importlib.util.module_from_spec(module_spec)
        try:
            module_spec.loader.exec_module(module)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit too: a module must not end the program
            raise KnowledgeBaseError(f"cannot load module {spec!r}: {_why(exc)}") from None
    else:
        try:
            module = importlib.import_module(spec)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # ImportError, errors in its code, SystemExit
            raise KnowledgeBaseError(f"cannot import module {spec!r}: {_why(exc)}") from None
        name = spec.rsplit(".", 1)[-1]
    return getattr(module, "NAME", name), module


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if isinstance(exc, SystemExit):
        return f"its code called exit({exc.code!r})"
    return f"{type(exc).__name__}: {text}" if not isinstance(exc, ImportError) else text


def module_functions(module: ModuleType) -> dict[str, Callable]:
    table = getattr(module, "FUNCTIONS", None)
    if isinstance(table, dict):
        return dict(table)
    return {n: f for n, f in vars(module).items()
            if not n.startswith("_") and inspect.isfunction(f) and f.__module__ == module.__name__}


class FunctionRegistry:
    """Resolves ``module.function`` names against the allowed modules."""

    def __init__(self, extra_modules: Iterable[str] = ()):
        self._paths = dict(registered_domains())
        self._modules: dict[str, dict[str, Callable]] = {}
        for spec in extra_modules:
            name, module = _load_module(spec)
            self._modules[name] = module_functions(module)

    def module_names(self) -> list[str]:
        return sorted(set(self._paths) | set(self._modules))

    def functions(self, module_name: str) -> dict[str, Callable]:
        if module_name not in self._modules:
            if module_name not in self._paths:
                raise KeyError(module_name)
            _, module = _load_module(self._paths[module_name])
            self._modules[module_name] = module_functions(module)
        return self._modules[module_name]

    def resolve(self, qualified: str) -> Callable:
        """The function ``module.function``; :class:`KeyError` with a message otherwise."""
        module_name, _, fname = qualified.rpartition(".")
        try:
            table = self.functions(module_name)
        except KeyError:
            raise KeyError(f"unknown function module {module_name!r} in {qualified!r} "
                           f"(registered: {', '.join(self.module_names())})") from None
        if fname not in table:
            raise KeyError(f"module {module_name!r} has no function {fname!r}")
        return table[fname]
