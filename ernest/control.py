"""The control settings of an analysis: one validated, frozen dataclass.

A knowledge base's ``control:`` block becomes a :class:`Control` at load time
(:func:`control_from_mapping`); command-line options override it through
:meth:`Control.with_options`. Unknown keys, wrong types and unknown strategies are errors
where they are written -- ``file:line:col`` for the KB, the option name for the CLI -- in
the way lark validates its ``LarkOptions``: nothing reads a setting by a string key later.

A KB may declare named **variants** of its control: competing ways to analyse the same
data (for example, with and without conjoining trees). The analysis job tries them in the
KB's order for every alternative of every dataset and keeps the best by the KB's ``rank``
hook. A variant changes control settings and the ``args`` of hooks::

    control:
      variants:
        joined: {conjoin: true}
        single: {conjoin: false, hook_args: {roles: {as_nut: true}}}

Examples
--------
>>> c = control_from_mapping({"strategy": "bottom-up", "max_nodes": 50})
>>> c.strategy, c.max_nodes, c.falls_back
('bottom-up', 50, True)
>>> c.with_options(k_best=3).k_best
3
>>> control_from_mapping({"stratgy": "top-down"})
Traceback (most recent call last):
...
ernest.errors.KnowledgeBaseError: control: unknown key 'stratgy' (known: ...)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

from .errors import KnowledgeBaseError, UsageError

STRATEGIES = ("top-down", "bottom-up")
#: control keys that name hook functions rather than settings (kbload turns them into hooks)
HOOK_KEYS = ("candidates", "start", "roles", "goal_condition")
MAX_NODES_LIMIT = 10 ** 8
MAX_K_BEST = 10 ** 4


@dataclass(frozen=True)
class Variant:
    """A named variant of the control: settings that differ, and hook arguments."""

    name: str
    settings: tuple[tuple[str, Any], ...] = ()
    hook_args: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()


@dataclass(frozen=True)
class Control:
    """Every setting of the search (see ``docs/kb-format.md``, *control*).

    ``fallback`` None means: on for bottom-up, off for top-down (:attr:`falls_back`).
    """

    strategy: str = "top-down"
    conjoin: bool = False
    fallback: bool | None = None
    anchor: str | None = None
    keep_first: bool = False
    merge_equivalent: bool = True
    memoize: bool = True
    prune_infeasible: bool = True
    unexplained_cost: float = 1.0
    root_cost: float = 0.0
    cost_resolution: float = 1e-9
    max_nodes: int = 20000
    max_seconds: float | None = None
    k_best: int = 1
    alternatives: int = 8
    variants: tuple[Variant, ...] = ()

    @property
    def falls_back(self) -> bool:
        """Whether start points may be given up: ``fallback``, by default on bottom-up."""
        return self.strategy == "bottom-up" if self.fallback is None else self.fallback

    def with_options(self, **options) -> "Control":
        """This control with command-line options (``None`` values are left out) applied;
        a bad value raises :class:`~ernest.errors.UsageError` naming the option."""
        given = {k: v for k, v in options.items() if v is not None}
        if not given:
            return self
        for key, value in given.items():
            if key not in _SETTINGS or key == "variants":
                raise UsageError(f"unknown control option {key!r}")
            problem = _check_value(key, value)
            if problem:
                raise UsageError(f"--{key.replace('_', '-')}: {problem}")
        # every analysis of a benchmark or a batch asks for the same options again (valid
        # values are scalars, so they make a key)
        made = self.__dict__.setdefault("_with_options", {})
        key = tuple(sorted(given.items()))
        if key not in made:
            if len(made) >= 64:
                return replace(self, **given)
            made[key] = replace(self, **given)
        return made[key]

    def variant(self, name: str) -> Variant:
        for v in self.variants:
            if v.name == name:
                return v
        known = ", ".join(v.name for v in self.variants) or "none"
        raise UsageError(f"--variant: unknown variant {name!r} (this KB has: {known})")

    def apply(self, variant: Variant | None) -> "Control":
        """This control with a variant's settings."""
        if variant is None:
            return self
        return replace(self, **dict(variant.settings))


_SETTINGS = {f.name: f for f in fields(Control)}


def _check_value(key: str, value) -> str | None:
    """Why ``value`` is not valid for setting ``key`` (None if it is)."""
    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    if key == "strategy":
        return None if value in STRATEGIES else f"unknown strategy {value!r} (one of {', '.join(STRATEGIES)})"
    if key in ("conjoin", "fallback", "keep_first", "merge_equivalent", "prune_infeasible", "memoize"):
        return None if isinstance(value, bool) else "must be true or false"
    if key == "anchor":
        return None if isinstance(value, str) and value else "must be a concept name"
    if key in ("unexplained_cost", "root_cost"):
        return None if number(value) and value >= 0 else "must be a number >= 0"
    if key in ("cost_resolution", "max_seconds"):
        return None if number(value) and value > 0 else "must be a number > 0"
    if key == "max_nodes":
        ok = isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= MAX_NODES_LIMIT
        return None if ok else f"must be an integer from 1 to {MAX_NODES_LIMIT}"
    if key in ("k_best", "alternatives"):
        ok = isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= MAX_K_BEST
        return None if ok else f"must be an integer from 1 to {MAX_K_BEST}"
    return None


def _error(marks, message, path, key=False):
    if marks is None:
        return KnowledgeBaseError(message)
    return marks.error(KnowledgeBaseError, message, path, key)


def control_from_mapping(spec: Mapping[str, Any] | None, marks=None,
                         path: tuple = ("control",)) -> Control:
    """The :class:`Control` of a KB's ``control:`` block. Hook keys (``candidates``,
    ``start``, ``roles``, ``goal_condition``) are skipped: they name functions, which
    :mod:`ernest.kbload` resolves. Errors carry the block's line and column when ``marks``
    (:class:`ernest.yamlmarks.Marks`) is given."""
    spec = dict(spec or {})
    values: dict[str, Any] = {}
    known = sorted(set(_SETTINGS) | set(HOOK_KEYS))
    for key, value in spec.items():
        if key in HOOK_KEYS:
            continue
        if key not in _SETTINGS:
            raise _error(marks, f"control: unknown key {key!r} (known: {', '.join(known)})",
                         path + (key,), key=True)
        if key == "variants":
            values[key] = _variants(value, marks, path + (key,))
            continue
        problem = _check_value(key, value)
        if problem:
            raise _error(marks, f"control.{key}: {problem}", path + (key,))
        values[key] = float(value) if key in ("unexplained_cost", "root_cost", "cost_resolution",
                                             "max_seconds") else value
    return Control(**values)


def _variants(spec, marks, path) -> tuple[Variant, ...]:
    if not isinstance(spec, Mapping) or not spec:
        raise _error(marks, "control.variants: must be a mapping of variant names to settings", path)
    out = []
    for name, body in spec.items():
        where = path + (name,)
        if not isinstance(body, Mapping):
            raise _error(marks, f"control.variants.{name}: must be a mapping", where)
        settings, hook_args = [], []
        for key, value in body.items():
            if key == "hook_args":
                if not isinstance(value, Mapping) or not all(isinstance(v, Mapping) for v in value.values()):
                    raise _error(marks, f"control.variants.{name}.hook_args: must map hook names to "
                                        "argument mappings", where + (key,))
                hook_args.extend((str(h), tuple(a.items())) for h, a in value.items())
                continue
            if key not in _SETTINGS or key in ("variants", "alternatives"):
                raise _error(marks, f"control.variants.{name}: unknown key {key!r}", where + (key,), key=True)
            problem = _check_value(key, value)
            if problem:
                raise _error(marks, f"control.variants.{name}.{key}: {problem}", where + (key,))
            settings.append((key, value))
        out.append(Variant(str(name), tuple(settings), tuple(hook_args)))
    return tuple(out)
