"""Safe YAML loading that remembers where every value came from.

:func:`load_yaml` composes the document with PyYAML's *safe* loader and returns the plain
data together with a :class:`Marks` table mapping each path (a tuple of keys and indexes)
to its 1-based line and column, so later checks can point at the offending spot.

Examples
--------
>>> data, marks = load_yaml("a:\\n  b: [1, 2]\\n", "x.yaml")
>>> data, marks.at(("a", "b", 1))
({'a': {'b': [1, 2]}}, (2, 10))
"""
from __future__ import annotations

import yaml

from .errors import InputError


MAX_VALUES = 1_000_000


class Marks:
    """Positions of the values of a YAML document, by path."""

    def __init__(self, file: str | None):
        self.file = file
        self._pos: dict[tuple, tuple[int, int]] = {}
        self._key_pos: dict[tuple, tuple[int, int]] = {}

    def at(self, path, key: bool = False) -> tuple[int, int] | tuple[None, None]:
        """(line, column) of the value at ``path`` (of its key with ``key=True``), or of the
        nearest enclosing value that has one."""
        path = tuple(path)
        table = self._key_pos if key else self._pos
        while path:
            if path in table:
                return table[path]
            if path in self._pos:
                return self._pos[path]
            path = path[:-1]
        return self._pos.get((), (None, None))

    def error(self, cls, message: str, path=(), key: bool = False):
        line, col = self.at(path, key)
        return cls(message, self.file, line, col)


def load_yaml(text: str, file: str | None = None):
    """Parse YAML text safely; return ``(data, marks)``. Syntax errors raise
    :class:`~ernest.errors.InputError` with line and column."""
    marks = Marks(file)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (None, None)
        raise InputError(f"YAML syntax error: {exc.problem or exc}", file, line, col) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {exc}", file) from None
    if node is None:
        return None, marks
    constructor = yaml.SafeLoader("")  # only to build scalars safely
    budget = [MAX_VALUES]

    def build(n, path):
        budget[0] -= 1
        if budget[0] < 0:  # aliases can make a small file expand enormously
            raise InputError(f"document too large (more than {MAX_VALUES} values)", file)
        marks._pos[path] = (n.start_mark.line + 1, n.start_mark.column + 1)
        if isinstance(n, yaml.MappingNode):
            out = {}
            for k, v in n.value:
                key = constructor.construct_object(k, deep=True)
                if isinstance(key, (list, dict)):
                    raise InputError("a mapping key must be a scalar", file,
                                     k.start_mark.line + 1, k.start_mark.column + 1)
                if key in out:
                    raise InputError(f"duplicate key {key!r}", file,
                                     k.start_mark.line + 1, k.start_mark.column + 1)
                marks._key_pos[path + (key,)] = (k.start_mark.line + 1, k.start_mark.column + 1)
                out[key] = build(v, path + (key,))
            return out
        if isinstance(n, yaml.SequenceNode):
            return [build(v, path + (i,)) for i, v in enumerate(n.value)]
        try:
            return constructor.construct_object(n, deep=True)
        except yaml.YAMLError as exc:
            raise InputError(f"bad value: {exc}", file, n.start_mark.line + 1,
                             n.start_mark.column + 1) from None

    return build(node, ()), marks
