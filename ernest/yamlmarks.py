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

import datetime

import yaml

from .errors import InputError
from .textfiles import MAX_DEPTH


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


_STANDARD_COLLECTION_TAGS = {yaml.MappingNode: "tag:yaml.org,2002:map",
                             yaml.SequenceNode: "tag:yaml.org,2002:seq"}


def _mark(m) -> tuple[int | None, int | None]:
    return (m.line + 1, m.column + 1) if m is not None else (None, None)


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _short_tag(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def _check_depth(text: str, file, max_depth: int):
    """Refuse documents nested deeper than ``max_depth`` before PyYAML's recursive
    composer sees them (the parser itself is iterative)."""
    depth = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > max_depth:
                raise InputError(f"nested too deeply (more than {max_depth} levels)", file,
                                 *_mark(event.start_mark))
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def load_yaml(text: str, file: str | None = None, max_depth: int = MAX_DEPTH):
    """Parse YAML text safely; return ``(data, marks)``.

    Every problem raises one :class:`~ernest.errors.InputError` with line and column:
    syntax errors, characters YAML forbids, tags whose value is wrong (``!!int abc``) or
    that are unknown, keys that are not scalars, duplicate keys, nesting deeper than
    ``max_depth`` and documents that expand (through aliases) beyond :data:`MAX_VALUES`
    values. Timestamps stay the strings they are written as; binary values are refused.

    >>> load_yaml("a: !!int abc", "x.yaml")
    Traceback (most recent call last):
    ...
    ernest.errors.InputError: x.yaml:1:4: bad !!int value 'abc'
    """
    marks = Marks(file)
    try:
        _check_depth(text, file, max_depth)
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "malformed document"
        raise InputError(f"YAML syntax error: {_one_line(problem)}", file, *_mark(mark)) from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        char = exc.character if isinstance(exc.character, int) else ord(str(exc.character)[:1] or "?")
        raise InputError(f"character U+{char:04X} is not allowed in YAML", file, line, col) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {_one_line(exc)}", file) from None
    if node is None:
        return None, marks
    constructor = yaml.SafeLoader("")  # only to build scalars safely
    budget = [MAX_VALUES]

    def scalar(n, what="value"):
        if not isinstance(n, yaml.ScalarNode):
            raise InputError(f"a mapping key must be a scalar, not a {_short_tag(n.tag)} "
                             f"{'mapping' if isinstance(n, yaml.MappingNode) else 'sequence'}",
                             file, *_mark(n.start_mark))
        try:
            value = constructor.construct_object(n, deep=True)
        except yaml.constructor.ConstructorError as exc:
            if "could not determine a constructor" in str(exc.problem):
                message = f"unknown YAML tag {n.tag!r}"
            else:
                message = f"bad {what}: {_one_line(exc.problem)}"
            raise InputError(message, file, *_mark(n.start_mark)) from None
        except (ValueError, TypeError, OverflowError, ArithmeticError, yaml.YAMLError):
            raise InputError(f"bad {_short_tag(n.tag)} value {n.value[:40]!r}", file,
                             *_mark(n.start_mark)) from None
        if isinstance(value, (bytes, bytearray)):
            raise InputError("binary (!!binary) values are not supported", file, *_mark(n.start_mark))
        if isinstance(value, (datetime.date, datetime.datetime)):
            value = n.value  # timestamps stay text: JSON has no dates
        return value

    def build(n, path, depth):
        budget[0] -= 1
        if budget[0] < 0:  # aliases can make a small file expand enormously
            raise InputError(f"document too large (more than {MAX_VALUES} values)", file)
        if depth > max_depth:  # an alias can nest a deep node inside another one
            raise InputError(f"nested too deeply (more than {max_depth} levels)", file,
                             *_mark(n.start_mark))
        marks._pos[path] = _mark(n.start_mark)
        if not isinstance(n, yaml.ScalarNode) and n.tag != _STANDARD_COLLECTION_TAGS[type(n)]:
            raise InputError(f"YAML tag {_short_tag(n.tag)!r} is not supported here", file,
                             *_mark(n.start_mark))
        if isinstance(n, yaml.MappingNode):
            out = {}
            for k, v in n.value:
                key = scalar(k, "key")
                if key in out:
                    raise InputError(f"duplicate key {key!r}", file, *_mark(k.start_mark))
                marks._key_pos[path + (key,)] = _mark(k.start_mark)
                out[key] = build(v, path + (key,), depth + 1)
            return out
        if isinstance(n, yaml.SequenceNode):
            return [build(v, path + (i,), depth + 1) for i, v in enumerate(n.value)]
        return scalar(n)

    return build(node, (), 1), marks
