"""The expression language of knowledge bases: parsed by lark, evaluated by us.

Expressions are side-effect free: literals (numbers, strings, ``true``/``false``/``null``,
lists), names, attribute access ``a.b``, indexing ``a[i]``, arithmetic ``+ - * / // % **``,
comparisons (``== != < <= > >= in``, ``not in``, chained), ``and``/``or``/``not``,
``x if c else y``, and calls of the whitelisted functions in :data:`FUNCTIONS`. Nothing is
ever passed to Python's ``eval``.

Examples
--------
>>> compile_expression("max(a, 2) * 3 if a > 0 else -1").evaluate({"a": 5})
15
>>> compile_expression("p.color in ['red', 'blue']").evaluate({"p": {"color": "red"}})
True
>>> compile_expression("1 +").evaluate({})
Traceback (most recent call last):
...
ernest.errors.ExpressionError: 1:4: unexpected end of expression
"""
from __future__ import annotations

import math
import operator
from functools import lru_cache
from importlib import resources
from statistics import fmean
from typing import Any, Callable, Mapping

import lark

from .errors import ExpressionError


def _mean(values):
    values = list(values)
    return fmean(values) if values else None


def _count(values, item=None):
    values = list(values)
    return len(values) if item is None else sum(1 for v in values if v == item)


def _distance(p, q):
    return math.dist(tuple(p), tuple(q))


def _get(obj, key, default=None):
    try:
        return _attr(obj, key)
    except ExpressionError:
        return default


#: Functions an expression may call; nothing else is callable.
FUNCTIONS: dict[str, Callable] = {
    "abs": abs, "min": min, "max": max, "sum": sum, "len": len, "round": round,
    "sqrt": math.sqrt, "floor": math.floor, "ceil": math.ceil, "exp": math.exp,
    "log": math.log, "cos": math.cos, "sin": math.sin, "atan2": math.atan2,
    "hypot": math.hypot, "degrees": math.degrees, "radians": math.radians,
    "int": int, "float": float, "str": str, "bool": bool,
    "any": any, "all": all, "sorted": sorted, "mean": _mean, "count": _count,
    "distance": _distance, "get": _get, "exists": lambda x: x is not None,
    "unique": lambda xs: sorted(set(xs), key=repr),
}

_ARITH = {"+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv,
          "//": operator.floordiv, "%": operator.mod}
_COMPARE = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
            ">": operator.gt, ">=": operator.ge,
            "in": lambda a, b: a in b, "not in": lambda a, b: a not in b}


def _attr(obj, name):
    """Attribute access in expressions: dict keys, or an object's ``value(name)``."""
    if isinstance(obj, Mapping):
        if name in obj:
            return obj[name]
        raise ExpressionError(f"no field {name!r}")
    lookup = getattr(obj, "value", None)
    if callable(lookup):
        return lookup(name)
    raise ExpressionError(f"cannot take field {name!r} of {type(obj).__name__}")


@lru_cache(maxsize=1)
def _parser() -> lark.Lark:
    text = resources.files("ernest").joinpath("expression.lark").read_text()
    return lark.Lark(text, parser="lalr", propagate_positions=False, maybe_placeholders=True)


Env = Mapping[str, Any]
Code = Callable[[Env], Any]


def _short_circuit(codes, stop_when: bool) -> Code:
    """``and`` (stop at the first false value) or ``or`` (at the first true one), returning
    the value that decided, as Python does."""
    if len(codes) == 1:
        return codes[0]

    def run(env):
        value = not stop_when
        for c in codes:
            value = c(env)
            if bool(value) == stop_when:
                return value
        return value
    return run


class _Compiler(lark.Transformer):
    """Turns the parse tree into nested closures (fast to evaluate repeatedly)."""

    def number(self, items):
        text = str(items[0])
        value = float(text) if any(c in text for c in ".eE") else int(text)
        return lambda env: value

    def string(self, items):
        raw = str(items[0])[1:-1]
        value = raw.encode("utf-8").decode("unicode_escape") if "\\" in raw else raw
        return lambda env: value

    def true(self, _):
        return lambda env: True

    def false(self, _):
        return lambda env: False

    def null(self, _):
        return lambda env: None

    def name(self, items):
        key = str(items[0])

        def lookup(env):
            try:
                return env[key]
            except KeyError:
                raise ExpressionError(f"unknown name {key!r}") from None
        return lookup

    def list_(self, items):
        codes = [c for c in items if c is not None]
        return lambda env: [c(env) for c in codes]

    def getattr(self, items):
        obj, key = items[0], str(items[1])
        return lambda env: _attr(obj(env), key)

    def getitem(self, items):
        obj, index = items

        def item(env):
            try:
                return obj(env)[index(env)]
            except (KeyError, IndexError, TypeError) as exc:
                raise ExpressionError(f"bad index: {exc}") from None
        return item

    def call(self, items):
        fname = str(items[0])
        if fname not in FUNCTIONS:
            raise ExpressionError(f"unknown function {fname!r} (allowed: {', '.join(sorted(FUNCTIONS))})")
        func = FUNCTIONS[fname]
        args = [a for a in items[1:] if a is not None]
        return lambda env: func(*[a(env) for a in args])

    def arith(self, items):
        if len(items) == 1:
            return items[0]
        first, rest = items[0], items[1:]
        ops = [(_ARITH[str(rest[i])], rest[i + 1]) for i in range(0, len(rest), 2)]

        def arith(env):
            value = first(env)
            for op, code in ops:
                value = op(value, code(env))
            return value
        return arith

    def compare(self, items):
        if len(items) == 1:
            return items[0]
        first, rest = items[0], items[1:]
        ops = [(_COMPARE[" ".join(str(rest[i]).split())], rest[i + 1]) for i in range(0, len(rest), 2)]

        def compare(env):
            left = first(env)
            for op, code in ops:
                right = code(env)
                if not op(left, right):
                    return False
                left = right
            return True
        return compare

    def power(self, items):
        base, exp = items
        return lambda env: base(env) ** exp(env)

    def neg(self, items):
        code = items[0]
        return lambda env: -code(env)

    def not_(self, items):
        code = items[0]
        return lambda env: not code(env)

    def and_(self, items):
        return _short_circuit(items, stop_when=False)

    def or_(self, items):
        return _short_circuit(items, stop_when=True)

    def conditional(self, items):
        then, cond, other = items
        return lambda env: then(env) if cond(env) else other(env)


class Expression:
    """A compiled expression; :meth:`evaluate` runs it against an environment."""

    def __init__(self, source: str, code: Code):
        self.source = source
        self._code = code

    def evaluate(self, env: Env) -> Any:
        try:
            return self._code(env)
        except ExpressionError:
            raise
        except (TypeError, ValueError, ZeroDivisionError, ArithmeticError, AttributeError) as exc:
            raise ExpressionError(f"in {self.source!r}: {exc}") from None

    def __repr__(self) -> str:
        return f"Expression({self.source!r})"


def compile_expression(source: str) -> Expression:
    """Parse and compile ``source``; raises :class:`ExpressionError` with 1-based line:column
    relative to the expression text."""
    if not isinstance(source, str):
        source = str(source).lower() if isinstance(source, bool) else str(source)
    try:
        tree = _parser().parse(source)
    except lark.exceptions.UnexpectedEOF:
        raise ExpressionError("unexpected end of expression", None, 1, len(source) + 1) from None
    except lark.exceptions.UnexpectedToken as exc:
        if exc.token.type == "$END":
            raise ExpressionError("unexpected end of expression", None, 1, len(source) + 1) from None
        raise ExpressionError(f"unexpected {str(exc.token)!r}", None, exc.line, exc.column) from None
    except lark.exceptions.UnexpectedCharacters as exc:
        raise ExpressionError(f"unexpected character {source[exc.pos_in_stream]!r}",
                              None, exc.line, exc.column) from None
    try:
        code = _Compiler().transform(tree)
    except lark.exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, ExpressionError):
            raise exc.orig_exc from None
        raise
    return Expression(source, code)
