"""The expression language of knowledge bases: parsed by lark, evaluated by us.

Expressions are side-effect free: literals (numbers, strings, ``true``/``false``/``null``,
lists), names, attribute access ``a.b``, indexing ``a[i]``, arithmetic ``+ - * / // % **``,
comparisons (``== != < <= > >= in``, ``not in``, chained), ``and``/``or``/``not``,
``x if c else y``, and calls of the whitelisted functions in :data:`FUNCTIONS`. Nothing is
ever passed to Python's ``eval``.

Evaluation is bounded, so a knowledge base cannot make an analysis hang or exhaust memory:
integers stay within :data:`MAX_INT_BITS` bits, strings and lists (counted with their
nested items) within :data:`MAX_SIZE` items, and expressions nest at most
:data:`MAX_DEPTH` levels; beyond that evaluation raises :class:`ExpressionError`.
String literals take the escapes ``\\ \\' \\" \\n \\t \\r \\0 \\xHH \\uHHHH \\UHHHHHHHH``
and nothing else.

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
>>> compile_expression("9 ** 9 ** 9").evaluate({})
Traceback (most recent call last):
...
ernest.errors.ExpressionError: integer result too large (more than 1024 bits)
"""
from __future__ import annotations

import math
import numbers
import operator
import re
from functools import lru_cache
from importlib import resources
from statistics import fmean
from typing import Any, Callable, Mapping

import lark

from .errors import ExpressionError

#: Largest integer an expression may compute, in bits (floats reach about 2**1024).
MAX_INT_BITS = 1024
#: Largest string or list an expression may build (a list counts 1 + its items' sizes).
MAX_SIZE = 100_000
#: Deepest nesting of an expression's syntax tree.
MAX_DEPTH = 100
#: Longest expression text.
MAX_LENGTH = 100_000


def size(value, limit: int = MAX_SIZE) -> int:
    """How big a value is for the bounds: a string its length, a list (tuple, dict) one
    plus its items' sizes, anything else 1; counting stops just above ``limit``.

    >>> size(["ab", [1, 2]])
    6
    """
    total, stack = 0, [value]
    while stack and total <= limit:
        v = stack.pop()
        if isinstance(v, str):
            total += max(len(v), 1)
        elif isinstance(v, (list, tuple)):
            total += 1
            stack.extend(v)
        elif isinstance(v, dict):
            total += 1
            stack.extend(v.values())
        else:
            total += 1
    return total


def _checked(value):
    """``value`` if within the bounds, else :class:`ExpressionError`."""
    if isinstance(value, int) and not isinstance(value, bool):
        if value.bit_length() > MAX_INT_BITS:
            raise ExpressionError(f"integer result too large (more than {MAX_INT_BITS} bits)")
    elif isinstance(value, complex):
        raise ExpressionError("result is not a real number")
    elif isinstance(value, (str, list)) and size(value) > MAX_SIZE:
        raise ExpressionError(f"result too long (more than {MAX_SIZE} items)")
    return value


def _is_int(v) -> bool:
    return isinstance(v, int)


def _mul(a, b):
    for seq, n in ((a, b), (b, a)):
        if isinstance(seq, (str, list, tuple)) and _is_int(n):
            if n > 0 and size(seq) * n > MAX_SIZE:
                raise ExpressionError(f"result too long (more than {MAX_SIZE} items)")
            return seq * n
    if _is_int(a) and _is_int(b) and a.bit_length() + b.bit_length() > MAX_INT_BITS + 1:
        raise ExpressionError(f"integer result too large (more than {MAX_INT_BITS} bits)")
    return a * b


def _add(a, b):
    if isinstance(a, (str, list)) and isinstance(b, (str, list)) and size(a) + size(b) > MAX_SIZE:
        raise ExpressionError(f"result too long (more than {MAX_SIZE} items)")
    return a + b


def _mod(a, b):
    if isinstance(a, (str, bytes)):
        raise ExpressionError("'%' of a string (formatting) is not supported")
    return a % b


def _pow(base, exp):
    if _is_int(base) and _is_int(exp) and exp > 0 and abs(base) > 1:
        if (abs(base).bit_length() - 1) * exp > MAX_INT_BITS:
            raise ExpressionError(f"integer result too large (more than {MAX_INT_BITS} bits)")
    elif _is_int(base) and _is_int(exp) and exp < 0 and base == 0:
        raise ExpressionError("0 cannot be raised to a negative power")
    elif isinstance(exp, int) and abs(exp) > 10 ** 6 and isinstance(base, float):
        exp = float(exp)  # float ** huge int: let the float rules (overflow) apply at once
    return _checked(base ** exp)


def _sum(values, start=0):
    total = start
    for v in values:
        total = _checked(_add(total, v))
    return total


def _str(value):
    if size(value) > MAX_SIZE:
        raise ExpressionError(f"value too long to turn into a string (more than {MAX_SIZE} items)")
    return _checked(str(value))


def as_judgment(value, source: str | None = None) -> float:
    """A computed judgment as the search uses it: a finite number in [0, 1] (docs/kb-format.md).

    >>> as_judgment(1), as_judgment(0.25)
    (1.0, 0.25)
    >>> as_judgment([1])
    Traceback (most recent call last):
    ...
    ernest.errors.ExpressionError: judgment must be a number in [0, 1], not a list
    >>> as_judgment(float("inf"), "1e999")
    Traceback (most recent call last):
    ...
    ernest.errors.ExpressionError: judgment '1e999' must be a number in [0, 1], not inf
    """
    what = "judgment" if source is None else f"judgment {source!r}"
    if not isinstance(value, numbers.Real):
        raise ExpressionError(f"{what} must be a number in [0, 1], not a {type(value).__name__}")
    try:
        j = float(value)
    except (OverflowError, ValueError, TypeError):
        raise ExpressionError(f"{what} must be a number in [0, 1], not a huge number") from None
    if not (0.0 <= j <= 1.0):
        shown = repr(j) if math.isfinite(j) or math.isnan(j) else ("inf" if j > 0 else "-inf")
        raise ExpressionError(f"{what} must be a number in [0, 1], not {shown}")
    return j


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
    "abs": abs, "min": min, "max": max, "sum": _sum, "len": len, "round": round,
    "sqrt": math.sqrt, "floor": math.floor, "ceil": math.ceil, "exp": math.exp,
    "log": math.log, "cos": math.cos, "sin": math.sin, "atan2": math.atan2,
    "hypot": math.hypot, "degrees": math.degrees, "radians": math.radians,
    "int": int, "float": float, "str": _str, "bool": bool,
    "any": any, "all": all, "sorted": sorted, "mean": _mean, "count": _count,
    "distance": _distance, "get": _get, "exists": lambda x: x is not None,
    "unique": lambda xs: sorted(set(xs), key=repr),
}

_ARITH = {"+": _add, "-": operator.sub, "*": _mul, "/": operator.truediv,
          "//": operator.floordiv, "%": _mod}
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
        try:
            value = float(text) if any(c in text for c in ".eE") else int(text)
        except ValueError:
            raise ExpressionError(f"number {text[:20]}... has too many digits") from None
        _checked(value)
        return lambda env: value

    def string(self, items):
        token = items[0]
        value = _unescape(str(token)[1:-1], token.column)
        _checked(value)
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
        return lambda env: _checked([c(env) for c in codes])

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
        return lambda env: _checked(func(*[a(env) for a in args]))

    def arith(self, items):
        if len(items) == 1:
            return items[0]
        first, rest = items[0], items[1:]
        ops = [(_ARITH[str(rest[i])], rest[i + 1]) for i in range(0, len(rest), 2)]

        def arith(env):
            value = first(env)
            for op, code in ops:
                value = op(value, code(env))
            return _checked(value)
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
        return lambda env: _pow(base(env), exp(env))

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
        except (TypeError, ValueError, ZeroDivisionError, ArithmeticError, AttributeError,
                IndexError, KeyError) as exc:
            raise ExpressionError(f"in {self.source!r}: {exc}") from None
        except RecursionError:
            raise ExpressionError(f"in {self.source!r}: data nested too deeply") from None

    def evaluate_judgment(self, env: Env) -> float:
        """:meth:`evaluate`, checked to be a judgment (:func:`as_judgment`)."""
        return as_judgment(self.evaluate(env), self.source)

    def __repr__(self) -> str:
        return f"Expression({self.source!r})"


def compile_expression(source: str) -> Expression:
    """Parse and compile ``source``; raises :class:`ExpressionError` with 1-based line:column
    relative to the expression text."""
    if not isinstance(source, str):
        source = str(source).lower() if isinstance(source, bool) else str(source)
    if len(source) > MAX_LENGTH:
        raise ExpressionError(f"expression too long ({len(source)} characters; the limit is {MAX_LENGTH})")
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
    _check_depth(tree)
    try:
        code = _Compiler().transform(tree)
    except lark.exceptions.VisitError as exc:
        if isinstance(exc.orig_exc, ExpressionError):
            raise exc.orig_exc from None
        raise ExpressionError(f"cannot compile: {exc.orig_exc}") from None
    return Expression(source, code)


def _check_depth(tree):
    stack = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested too deeply (more than {MAX_DEPTH} levels)")
        stack.extend((c, depth + 1) for c in getattr(node, "children", ()) if isinstance(c, lark.Tree))


_ESCAPE = re.compile(r"\\(?:x[0-9A-Fa-f]{2}|u[0-9A-Fa-f]{4}|U[0-9A-Fa-f]{8}|.)", re.S)
_SIMPLE = {"\\\\": "\\", "\\'": "'", '\\"': '"', "\\n": "\n", "\\t": "\t", "\\r": "\r", "\\0": "\0"}


def _unescape(raw: str, column: int | None = None) -> str:
    r"""The value of a string literal's body (the text between the quotes).

    >>> _unescape("caf\u00e9"), _unescape(r"\u00e9\n")
    ('café', 'é\n')
    >>> _unescape(r"a\qb", 1)
    Traceback (most recent call last):
    ...
    ernest.errors.ExpressionError: 1:3: bad escape '\\q' in a string (allowed: \\ \' \" \n \t \r \0 \xHH \uHHHH \UHHHHHHHH)
    """
    if "\\" not in raw:
        return raw

    def one(m):
        esc = m.group(0)
        if esc in _SIMPLE:
            return _SIMPLE[esc]
        if esc[1] in "xuU" and len(esc) > 2:
            code = int(esc[2:], 16)
            if code <= 0x10FFFF and not 0xD800 <= code <= 0xDFFF:
                return chr(code)
        col = None if column is None else column + 1 + m.start()
        raise ExpressionError(f"bad escape {esc!r} in a string (allowed: \\\\ \\' \\\" \\n \\t \\r "
                              f"\\0 \\xHH \\uHHHH \\UHHHHHHHH)", None, None if col is None else 1, col)
    return _ESCAPE.sub(one, raw)
