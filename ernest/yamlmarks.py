"""Safe YAML loading that remembers where every value came from.

:func:`load_yaml` builds the document with PyYAML's *safe* parser and returns the plain
data together with a :class:`Marks` table mapping each path (a tuple of keys and indexes)
to its 1-based line and column, so later checks can point at the offending spot.

Examples
--------
>>> data, marks = load_yaml("a:\\n  b: [1, 2]\\n", "x.yaml")
>>> data, marks.at(("a", "b", 1))
({'a': {'b': [1, 2]}}, (2, 10))
"""
from __future__ import annotations

import copy
import datetime

import yaml

from .errors import InputError
from .textfiles import MAX_DEPTH


MAX_VALUES = 1_000_000
#: Longest YAML text accepted, in characters (PyYAML builds about 1 MB a second).
MAX_CHARS = 8 * 1024 * 1024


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


_SAFE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)   # libyaml's parser when present
_MAP, _SEQ, _STR = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq", "tag:yaml.org,2002:str"


class _Frame:
    """An open mapping or sequence while the events stream past."""
    __slots__ = ("value", "path", "key", "key_mark", "anchor", "count0", "order0", "depth", "deepest")

    def __init__(self, value, path, anchor, count0, order0, depth):
        self.value, self.path, self.anchor = value, path, anchor
        self.key = self.key_mark = _NO_KEY
        self.count0, self.order0, self.depth, self.deepest = count0, order0, depth, depth


_NO_KEY = object()


def load_yaml(text: str, file: str | None = None, max_depth: int = MAX_DEPTH):
    """Parse YAML text safely; return ``(data, marks)``.

    The document is built from the parser's event stream with an explicit stack (no
    recursion, one pass, libyaml's parser when PyYAML has it). Every problem raises one
    :class:`~ernest.errors.InputError` with line and column: syntax errors, characters YAML
    forbids, tags whose value is wrong (``!!int abc``) or that are unknown, keys that are not
    scalars, duplicate keys, nesting deeper than ``max_depth``, more than one document, and
    documents that expand (through aliases) beyond :data:`MAX_VALUES` values. An alias is
    a copy of its anchor's value. Timestamps stay the strings they are written as; binary
    values are refused.

    >>> load_yaml("a: !!int abc", "x.yaml")
    Traceback (most recent call last):
    ...
    ernest.errors.InputError: x.yaml:1:4: bad !!int value 'abc'
    >>> load_yaml("a: &x [1, {b: 2}]\\nc: *x\\n")[0]
    {'a': [1, {'b': 2}], 'c': [1, {'b': 2}]}
    """
    if len(text) > MAX_CHARS:
        raise InputError(f"YAML document too large ({len(text)} characters; the limit is {MAX_CHARS})", file)
    builder = _DocumentBuilder(file, max_depth)
    try:
        for event in yaml.parse(text, Loader=_SAFE):
            builder.feed(event)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "malformed document"
        if "nesting depth" in problem:   # PyYAML >= 6.0.4 has a limit of its own, met first
            raise InputError(f"nested too deeply (more than {max_depth} levels)", file, *_mark(mark)) from None
        raise InputError(f"YAML syntax error: {_one_line(problem)}", file, *_mark(mark)) from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        col = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        char = exc.character if isinstance(exc.character, int) else ord(str(exc.character)[:1] or "?")
        raise InputError(f"character U+{char:04X} is not allowed in YAML", file, line, col) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {_one_line(exc)}", file) from None
    return builder.result()


class _DocumentBuilder:
    """Builds one document from parser events with an explicit stack, keeping positions."""

    _resolver = yaml.resolver.Resolver()

    def __init__(self, file, max_depth):
        self.file, self.max_depth = file, max_depth
        self.marks = Marks(file)
        self.constructor = yaml.SafeLoader("")  # only to build scalars safely
        self.order: list = []     # (path, position, is_key) in document order, for aliases
        self.anchors: dict = {}   # name -> (value, path, size, depth below, order slice)
        self.stack: list[_Frame] = []
        self.root = [_NO_KEY]
        self.count = 0
        self.documents = 0

    def result(self):
        root = self.root[0]
        return (None if root is _NO_KEY else root), self.marks

    def err(self, message, mark):
        return InputError(message, self.file, *_mark(mark))

    def record(self, path, mark, key=False):
        pos = _mark(mark)
        (self.marks._key_pos if key else self.marks._pos)[path] = pos
        self.order.append((path, pos, key))

    def child_path(self):
        if not self.stack:
            return ()
        top = self.stack[-1]
        if isinstance(top.value, list):
            return top.path + (len(top.value),)
        return top.path + (top.key,)

    def in_key_position(self):
        return bool(self.stack) and isinstance(self.stack[-1].value, dict) and self.stack[-1].key is _NO_KEY

    def too_many(self):
        if self.count > MAX_VALUES:  # aliases can make a small file expand enormously
            raise InputError(f"document too large (more than {MAX_VALUES} values)", self.file)

    def scalar(self, event):
        tag = event.tag
        if tag is None or tag == "!":
            tag = self._resolver.resolve(yaml.ScalarNode, event.value, event.implicit)
        if tag == _STR:
            return event.value
        node = yaml.ScalarNode(tag, event.value, event.start_mark, event.end_mark, event.style)
        try:
            value = self.constructor.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            if "could not determine a constructor" in str(exc.problem):
                raise self.err(f"unknown YAML tag {tag!r}", event.start_mark) from None
            raise self.err(f"bad {_short_tag(tag)} value: {_one_line(exc.problem)}", event.start_mark) from None
        except (ValueError, TypeError, OverflowError, ArithmeticError, AttributeError, yaml.YAMLError):
            # (PyYAML's !!timestamp constructor fails with AttributeError on a value its
            # pattern does not match)
            raise self.err(f"bad {_short_tag(tag)} value {event.value[:40]!r}", event.start_mark) from None
        if isinstance(value, (bytes, bytearray)):
            raise self.err("binary (!!binary) values are not supported", event.start_mark)
        if isinstance(value, (datetime.date, datetime.datetime)):
            value = event.value  # timestamps stay text: JSON has no dates
        return value

    def add(self, value, mark, depth_below=0):
        """Put a finished value (scalar, alias copy or closed collection) in its place."""
        if not self.stack:
            self.root[0] = value
            return
        top = self.stack[-1]
        top.deepest = max(top.deepest, top.depth + depth_below)
        if isinstance(top.value, list):
            top.value.append(value)
        elif top.key is _NO_KEY:
            if isinstance(value, (list, dict)):
                raise self.err("a mapping key must be a scalar", mark)
            try:
                hash(value)
            except TypeError:
                raise self.err("a mapping key must be a scalar", mark) from None
            if value in top.value:
                raise self.err(f"duplicate key {value!r}", mark)
            top.key, top.key_mark = value, mark
        else:
            top.value[top.key] = value
            top.key = _NO_KEY

    def feed(self, event):
        if isinstance(event, yaml.DocumentStartEvent):
            self.documents += 1
            if self.documents > 1:
                raise self.err("more than one YAML document (--- separates documents)", event.start_mark)
        elif isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            self.start_collection(event)
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            frame = self.stack.pop()
            if frame.anchor is not None:
                self.anchors[frame.anchor] = (frame.value, frame.path, self.count - frame.count0 + 1,
                                              frame.deepest - frame.depth + 1, (frame.order0, len(self.order)))
            self.add(frame.value, event.start_mark, frame.deepest - frame.depth + 1)
        elif isinstance(event, yaml.ScalarEvent):
            self.put_scalar(event)
        elif isinstance(event, yaml.AliasEvent):
            self.put_alias(event)

    def start_collection(self, event):
        is_map = isinstance(event, yaml.MappingStartEvent)
        if self.in_key_position():
            tag = _short_tag(event.tag) + " " if event.tag not in (None, "!") else ""
            raise self.err(f"a mapping key must be a scalar, not a {tag}{'mapping' if is_map else 'sequence'}",
                           event.start_mark)
        if event.tag not in (None, "!", _MAP if is_map else _SEQ):
            raise self.err(f"YAML tag {_short_tag(event.tag)!r} is not supported here", event.start_mark)
        depth = len(self.stack) + 1
        if depth > self.max_depth:
            raise self.err(f"nested too deeply (more than {self.max_depth} levels)", event.start_mark)
        self.count += 1
        path = self.child_path()
        self.record(path, event.start_mark)
        self.stack.append(_Frame({} if is_map else [], path, event.anchor, self.count, len(self.order) - 1, depth))

    def put_scalar(self, event):
        self.count += 1
        self.too_many()
        value = self.scalar(event)
        if self.in_key_position():
            self.add(value, event.start_mark)   # checks it can be a key
            self.record(self.stack[-1].path + (value,), event.start_mark, key=True)
            if event.anchor is not None:
                self.anchors[event.anchor] = (value, (), 1, 0, (0, 0))
            return
        path = self.child_path()
        self.record(path, event.start_mark)
        if event.anchor is not None:
            self.anchors[event.anchor] = (value, path, 1, 0, (len(self.order) - 1, len(self.order)))
        self.add(value, event.start_mark)

    def put_alias(self, event):
        """An alias is a copy of its anchor's value, with the anchor's positions."""
        if event.anchor not in self.anchors:
            open_anchor = any(f.anchor == event.anchor for f in self.stack)
            raise self.err(f"{'recursive' if open_anchor else 'undefined'} alias *{event.anchor}",
                           event.start_mark)
        value, apath, size, below, (lo, hi) = self.anchors[event.anchor]
        self.count += size
        self.too_many()
        if len(self.stack) + below > self.max_depth:
            raise self.err(f"nested too deeply (more than {self.max_depth} levels)", event.start_mark)
        if self.in_key_position():
            if isinstance(value, (list, dict)):
                raise self.err("a mapping key must be a scalar", event.start_mark)
            self.add(value, event.start_mark)
            self.record(self.stack[-1].path + (value,), event.start_mark, key=True)
            return
        path = self.child_path()
        for p, pos, is_key in self.order[lo:hi]:
            new = path + p[len(apath):]
            (self.marks._key_pos if is_key else self.marks._pos)[new] = pos
            self.order.append((new, pos, is_key))
        self.add(copy.deepcopy(value), event.start_mark, below)
