"""High-level assembly sequence plans: parse, print, inspect, check.

A plan is the word a syntactic analysis of a baufix assembly yields (Bauckhage 2002,
3.3.1 and 4.2.3): the assembly's component structure (``ASSEMBLY(f) bolt-part
misc-parts nut-part``, recursively) together with the mating features of every object
with holes. A slot ``()`` is a free hole, ``(BOLTn)`` a hole holding bolt n, and
``(BOLTn,a)`` / ``(BOLTn,b)`` a bar hole holding bolt n inserted from above / below.

The grammar is ``plan.lark`` beside this module; the syntax is documented in
``docs/plans.md``. Parsing gives a tree of frozen dataclasses (:class:`Plan`,
:class:`Assembly`, :class:`Part`, :class:`Slot`); :func:`format_plan` prints it back in
canonical form, and ``parse_plan(format_plan(p)) == p``.

Examples
--------
>>> p = parse_plan("ASSEMBLY(Highest Level) BOLT2 ASSEMBLY(Complex Nut) BOLT1 "
...                "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")   # Fig. 3.18(b)
>>> format_plan(p)
'ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()'
>>> [o.name for o in p.objects()]
['BOLT2', 'BOLT1', 'BAR1', 'CUBE1']
>>> [(o.name, hole) for o, hole in p.chain("BOLT1")]
[('BAR1', 1), ('CUBE1', 1)]
>>> check_feasibility(p)
[]
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Iterator, Union

from lark import Lark, Token, Transformer_NonRecursive, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ernest.errors import InputError
from ernest.textfiles import read_text

__all__ = [
    "KINDS", "SLOT_COUNTS", "MAX_DEPTH", "NUT_KINDS", "MISC_KINDS", "FUNCTIONS", "DEFAULT_COLORS",
    "Slot", "Part", "Assembly", "Plan",
    "parse_plan", "read_plan", "format_plan", "check_feasibility",
]

#: Object kinds a plan may name, in the order of the thesis' alphabet.
KINDS = ("BOLT", "BAR", "CUBE", "RNUT", "RING", "FELLY", "SOCKET")
#: Allowed slot (hole) counts per kind (3.3.1: bars have 3, 5 or 7 holes, cubes four threaded ones).
SLOT_COUNTS = {"BOLT": (0,), "BAR": (3, 5, 7), "CUBE": (4,), "RNUT": (1,), "RING": (1,),
               "FELLY": (1,), "SOCKET": (1,)}
#: Kinds that provide a threaded hole, i.e. may end a bolt's chain (3.1.1, NUT-PART).
NUT_KINDS = ("CUBE", "RNUT")          # the one definition; baufix_kb.parsing uses it too
#: Kinds with simple holes (3.1.1, MISC-PART).
MISC_KINDS = ("BAR", "RING", "FELLY", "SOCKET")
#: Function labels of ASSEMBLY, canonical spelling; the top level is always HighestLevel.
FUNCTIONS = ("HighestLevel", "ComplexBolt", "ComplexMisc", "ComplexNut")
#: Colours the semantics function passes as constants (Appendix D): every rhomb-nut is
#: orange, every ring purple, every felly red, every socket ivory, every bar wooden.
DEFAULT_COLORS = {"RNUT": "orange", "RING": "purple", "FELLY": "red", "SOCKET": "ivory",
                  "BAR": "wood"}

#: Deepest nesting of ASSEMBLY a plan may have (real assemblies have far fewer levels than bolts).
MAX_DEPTH = 200

XY = tuple[float, float]


@dataclass(frozen=True)
class Slot:
    """One hole of an object: free (``bolt is None``) or holding a bolt.

    Attributes
    ----------
    bolt : str or None
        Name of the bolt in the hole, e.g. ``"BOLT3"``.
    side : {"a", "b"} or None
        For bar holes: the bolt is inserted from above (``a``) or below (``b``).
    xy : (float, float) or None
        Image coordinates of the hole (4.3.2), when known.
    line, column : int or None
        Where the slot stands in the plan text (not part of equality).
    """

    bolt: str | None = None
    side: str | None = None
    xy: XY | None = None
    line: int | None = field(default=None, compare=False, repr=False)
    column: int | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Part:
    """An elementary object of a plan, e.g. ``BAR1 () (BOLT1,a) ()``.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    number : int
        The object's number; ``name`` is ``kind + str(number)``.
    slots : tuple of Slot
        The holes in plan order (none for bolts).
    color : str or None
        Colour given in the plan (``BOLT1[red]``), when known.
    xy : (float, float) or None
        Image coordinates of the object's own feature (a bolt's head, a cube's centre).
    """

    kind: str
    number: int
    slots: tuple[Slot, ...] = ()
    color: str | None = None
    xy: XY | None = None
    line: int | None = field(default=None, compare=False, repr=False)
    column: int | None = field(default=None, compare=False, repr=False)

    @property
    def name(self) -> str:
        """``"BOLT1"``, ``"CUBE2"``, ..."""
        return f"{self.kind}{self.number}"

    @property
    def holes(self) -> int:
        """Number of slots (holes) written for this object."""
        return len(self.slots)

    @property
    def known_color(self) -> str | None:
        """The colour from the plan, else the kind's constant colour (Appendix D), else None."""
        return self.color if self.color is not None else DEFAULT_COLORS.get(self.kind)


@dataclass(frozen=True)
class Assembly:
    """``ASSEMBLY(function) bolt misc... nut`` (3.1.1, productions 3.1/3.2)."""

    function: str
    bolt: Union["Assembly", Part]
    misc: tuple[Union["Assembly", Part], ...]
    nut: Union["Assembly", Part]
    line: int | None = field(default=None, compare=False, repr=False)
    column: int | None = field(default=None, compare=False, repr=False)

    @property
    def parts(self) -> tuple[Union["Assembly", Part], ...]:
        """Bolt-part, misc-parts and nut-part, in plan order."""
        return (self.bolt, *self.misc, self.nut)

    def main_bolt(self) -> Part:
        """The bolt of this assembly: the leftmost leaf of its bolt-part (4.2.2)."""
        b = self.bolt
        while isinstance(b, Assembly):
            b = b.bolt
        return b

    def walk(self) -> Iterator[Union["Assembly", Part]]:
        """This assembly and everything below it, in plan (pre-)order; not recursive."""
        stack: list[Union[Assembly, Part]] = [self]
        while stack:
            node = stack.pop()
            yield node
            if isinstance(node, Assembly):
                stack.extend(reversed(node.parts))

    def objects(self) -> Iterator[Part]:
        """The elementary objects below this assembly, left to right."""
        return (n for n in self.walk() if isinstance(n, Part))

    def assemblies(self) -> Iterator["Assembly"]:
        """This assembly and all nested ones, in pre-order."""
        return (n for n in self.walk() if isinstance(n, Assembly))

    def depth(self) -> int:
        """Nesting depth: 1 for an assembly of elementary objects only."""
        best, stack = 0, [(self, 1)]
        while stack:
            node, d = stack.pop()
            best = max(best, d)
            stack.extend((p, d + 1) for p in node.parts if isinstance(p, Assembly))
        return best


@dataclass(frozen=True)
class Plan:
    """A parsed high-level assembly sequence plan.

    Attributes
    ----------
    root : Assembly
        The ``ASSEMBLY(HighestLevel)`` the plan consists of.
    file : str or None
        The file the plan came from (not part of equality).
    """

    root: Assembly
    file: str | None = field(default=None, compare=False)

    def objects(self) -> list[Part]:
        """All elementary objects in plan order (left-to-right leaves of the tree)."""
        return list(self.root.objects())

    def bolts(self) -> list[Part]:
        """The bolts in plan order."""
        return [o for o in self.objects() if o.kind == "BOLT"]

    def object(self, name: str) -> Part:
        """The first object called ``name``; KeyError if there is none."""
        for o in self.objects():
            if o.name == name:
                return o
        raise KeyError(name)

    def chain(self, bolt: str) -> list[tuple[Part, int]]:
        """The objects put onto ``bolt``, in the order they were put on (3.3.1, 4.2.2).

        Returns ``(object, hole)`` pairs, ``hole`` counting the object's slots from 1; the
        bolt itself is not included. The order is the plan's left-to-right order, which is
        the order of the chain ``BOLT ⊑ o1 ⊑ o2 ...`` of the partial order "carries".
        """
        out = []
        for o in self.objects():
            for j, s in enumerate(o.slots, 1):
                if s.bolt == bolt:
                    out.append((o, j))
        return out

    def chains(self) -> dict[str, list[tuple[Part, int]]]:
        """``{bolt name: chain(bolt)}`` for every bolt of the plan, in plan order."""
        return {b.name: self.chain(b.name) for b in self.bolts()}


# --------------------------------------------------------------------------- parsing

_FUNCTION_OF_RULE = {"top": "HighestLevel", "complex_bolt": "ComplexBolt",
                     "complex_misc": "ComplexMisc", "complex_nut": "ComplexNut"}

_READABLE = {
    "ASSEMBLY": "ASSEMBLY(...)", "HIGHEST": "HighestLevel", "COMPLEX_BOLT": "ComplexBolt",
    "COMPLEX_MISC": "ComplexMisc", "COMPLEX_NUT": "ComplexNut",
    "BOLT_NAME": "a bolt (BOLTn)", "MISC_NAME": "BARn, RINGn, FELLYn or SOCKETn",
    "NUT_NAME": "a nut (CUBEn or RNUTn)", "EMPTY_SLOT": "'()'", "SIDE": "'a' or 'b'",
    "COLOR": "a colour name", "COORD": "coordinates (x,y)", "LPAR": "'('", "RPAR": "')'",
    "LSQB": "'['", "RSQB": "']'", "COMMA": "','", "$END": "end of plan",
}


@lru_cache(maxsize=1)
def _parser() -> Lark:
    grammar = (Path(__file__).with_name("plan.lark")).read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", lexer="contextual", propagate_positions=True,
                maybe_placeholders=False)


def _split_name(tok: Token) -> tuple[str, int]:
    m = re.fullmatch(r"([A-Z]+)[ \t]*([0-9]+)", str(tok))
    assert m is not None
    return m.group(1), int(m.group(2))


def _bolt_name(tok: Token) -> str:
    kind, number = _split_name(tok)
    return f"{kind}{number}"


class _ToTree(Transformer_NonRecursive):
    def start(self, items):
        return items[0]

    def _assembly(self, rule, meta, items):
        parts = [i for i in items if isinstance(i, (Assembly, Part))]
        tok = items[0]
        return Assembly(_FUNCTION_OF_RULE[rule], parts[0], tuple(parts[1:-1]), parts[-1],
                        line=tok.line, column=tok.column)

    @v_args(meta=True)
    def top(self, meta, items):
        return self._assembly("top", meta, items)

    @v_args(meta=True)
    def complex_bolt(self, meta, items):
        return self._assembly("complex_bolt", meta, items)

    @v_args(meta=True)
    def complex_misc(self, meta, items):
        return self._assembly("complex_misc", meta, items)

    @v_args(meta=True)
    def complex_nut(self, meta, items):
        return self._assembly("complex_nut", meta, items)

    def _object(self, items):
        tok = items[0]
        kind, number = _split_name(tok)
        color = xy = None
        slots = []
        for i in items[1:]:
            if isinstance(i, Slot):
                slots.append(i)
            elif isinstance(i, tuple) and i and i[0] == "color":
                color = i[1]
            elif isinstance(i, tuple) and i and i[0] == "coord":
                xy = i[1]
        return Part(kind, number, tuple(slots), color, xy, line=tok.line, column=tok.column)

    object_bolt = object_misc = object_nut = _object

    def color(self, items):
        return ("color", str(items[0]))

    def coord(self, items):
        tok = items[0]
        x, y = (float(v) for v in str(tok).strip("() \t").split(","))
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError("image coordinates must be finite numbers",
                             line=tok.line, column=tok.column)
        return ("coord", (x, y))

    @staticmethod
    def _xy(items):
        for i in items:
            if isinstance(i, tuple) and i and i[0] == "coord":
                return i[1]
        return None

    @v_args(meta=True)
    def empty_slot(self, meta, items):
        return Slot(None, None, self._xy(items), line=meta.line, column=meta.column)

    @v_args(meta=True)
    def bolt_slot(self, meta, items):
        return Slot(_bolt_name(items[0]), None, self._xy(items), line=meta.line,
                    column=meta.column)

    @v_args(meta=True)
    def bar_slot(self, meta, items):
        return Slot(_bolt_name(items[0]), str(items[1]), self._xy(items), line=meta.line,
                    column=meta.column)


def _describe(token: Token | None) -> str:
    if token is None or token.type == "$END":
        return "end of plan"
    return repr(str(token))


def _expected(names) -> str:
    words = sorted({_READABLE.get(n, n.strip('"').lower()) for n in names if not n.startswith("_")
                    and n not in ("COMMENT", "WS")})
    if not words:
        return ""
    if len(words) == 1:
        return f"; expected {words[0]}"
    return "; expected " + ", ".join(words[:-1]) + " or " + words[-1]


def parse_plan(text: str, file: str | None = None) -> Plan:
    """Parse a high-level assembly sequence plan (4.2.3).

    Parameters
    ----------
    text : str
        The plan. ``#`` starts a comment running to the end of the line; whitespace and
        newlines may stand between any two tokens.
    file : str, optional
        File name used in error messages and stored in :attr:`Plan.file`.

    Returns
    -------
    Plan

    Raises
    ------
    ernest.errors.InputError
        On a syntax error, with ``file``, ``line`` and ``column`` of the offending token.

    Examples
    --------
    >>> parse_plan("ASSEMBLY(HighestLevel) BOLT1[red] CUBE1 (BOLT1) () () ()").objects()[0].color
    'red'
    >>> try:
    ...     parse_plan("ASSEMBLY(HighestLevel) BOLT1 BAR1 () () ()", file="p.txt")
    ... except InputError as e:
    ...     print(e)
    p.txt:1:43: unexpected end of plan; expected '(', '()', ASSEMBLY(...), BARn, RINGn, FELLYn or SOCKETn or a nut (CUBEn or RNUTn)
    """
    if not text.strip() or not re.sub(r"#[^\n]*", "", text).strip():
        raise InputError("empty plan: no ASSEMBLY(...) found", file=file)
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text, file) from None
    try:
        root = _ToTree().transform(tree)
    except Exception as exc:  # lark wraps errors raised in callbacks
        inner = getattr(exc, "orig_exc", exc)
        if isinstance(inner, InputError):
            raise InputError(inner.message, file=file, line=inner.line,
                             column=inner.column) from None
        raise
    stack = [(root, 1)]
    while stack:
        node, d = stack.pop()
        if d > MAX_DEPTH:
            raise InputError(f"plan nested too deeply (more than {MAX_DEPTH} levels of "
                             f"ASSEMBLY)", file=file, line=node.line, column=node.column)
        stack.extend((p, d + 1) for p in node.parts if isinstance(p, Assembly))
    return Plan(root, file=file)


def _syntax_error(exc: UnexpectedInput, text: str, file: str | None) -> InputError:
    line, column = getattr(exc, "line", None), getattr(exc, "column", None)
    if isinstance(exc, UnexpectedCharacters):
        ch = text[exc.pos_in_stream] if exc.pos_in_stream < len(text) else ""
        msg = f"unexpected character {ch!r}" + _expected(exc.allowed or ())
    elif isinstance(exc, UnexpectedEOF):
        msg = "unexpected end of plan" + _expected(exc.expected)
        line, column = _end_position(text)
    elif isinstance(exc, UnexpectedToken):
        if exc.token.type == "$END":
            msg = "unexpected end of plan"
            line, column = _end_position(text)
        else:
            msg = f"unexpected {_describe(exc.token)}"
        msg += _expected(exc.accepts or exc.expected)
    else:  # pragma: no cover - other lark errors
        msg = str(exc).splitlines()[0]
    if line is None or line < 1:
        line, column = _end_position(text)
    return InputError(msg, file=file, line=line, column=column)


def _end_position(text: str) -> tuple[int, int]:
    stripped = text.rstrip()
    # ignore a trailing comment line when locating the end of the last token
    lines = stripped.split("\n")
    while lines and (not lines[-1].strip() or lines[-1].lstrip().startswith("#")):
        lines.pop()
    if not lines:
        return 1, 1
    last = re.sub(r"\s*#[^\n]*$", "", lines[-1]).rstrip()
    return len(lines), len(last) + 1


def read_plan(path) -> Plan:
    """Read and parse a plan file.

    Raises
    ------
    ernest.errors.InputError
        Naming the file when it cannot be read, is not UTF-8 text, is empty, or does not parse.
    """
    name = str(path)
    return parse_plan(read_text(path, "plan file"), file=name)


# --------------------------------------------------------------------------- printing

def _num(v: float) -> str:
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


def _coord(xy: XY | None) -> str:
    return "" if xy is None else f"({_num(xy[0])},{_num(xy[1])})"


def format_slot(slot: Slot) -> str:
    """``()``, ``(BOLT1)`` or ``(BOLT1,a)``, followed by ``(x,y)`` when known."""
    if slot.bolt is None:
        body = "()"
    elif slot.side is None:
        body = f"({slot.bolt})"
    else:
        body = f"({slot.bolt},{slot.side})"
    return body + _coord(slot.xy)


def format_part(part: Part) -> str:
    """``BAR1 () (BOLT1,a) ()``, ``BOLT1[red](12,40)``, ..."""
    head = part.name + (f"[{part.color}]" if part.color else "") + _coord(part.xy)
    return " ".join([head, *(format_slot(s) for s in part.slots)])


def format_plan(plan: Plan | Assembly, indent: int | None = None) -> str:
    """The canonical text of a plan: one line, single spaces, canonical function names.

    ``parse_plan(format_plan(p)) == p`` for every plan ``p``, and a plan already in canonical
    form prints back character for character.

    Parameters
    ----------
    plan : Plan or Assembly
    indent : int, optional
        If given, lay the plan out on several lines instead: one line per ASSEMBLY and per
        elementary object, each part indented ``indent`` spaces deeper than its assembly.
        The layout parses to the same plan.

    Examples
    --------
    >>> p = parse_plan("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 "
    ...                "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")
    >>> print(format_plan(p, indent=2))
    ASSEMBLY(HighestLevel)
      BOLT2
      ASSEMBLY(ComplexNut)
        BOLT1
        BAR1 (BOLT1,a) () ()
        CUBE1 (BOLT1) () (BOLT2) ()
    """
    root = plan.root if isinstance(plan, Plan) else plan
    if indent is None:
        return " ".join(f"ASSEMBLY({n.function})" if isinstance(n, Assembly) else format_part(n)
                        for n in root.walk())
    lines: list[str] = []
    stack: list[tuple[Assembly | Part, int]] = [(root, 0)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, Assembly):
            lines.append(" " * (indent * d) + f"ASSEMBLY({node.function})")
            stack.extend((p, d + 1) for p in reversed(node.parts))
        else:
            lines.append(" " * (indent * d) + format_part(node))
    return "\n".join(lines)


# --------------------------------------------------------------------------- feasibility

def _at(node) -> str:
    return f" (line {node.line}, column {node.column})" if node.line is not None else ""


def check_feasibility(plan: Plan) -> list[str]:
    """Report, in words, why a plan cannot describe a real baufix assembly.

    Checked (3.1.1, 3.3.1, 4.2.3): slot counts per kind (bars 3/5/7, cubes 4, rhomb-nuts,
    rings, fellies and sockets 1); objects named twice; slots naming bolts that are not in
    the plan or that come only later in the plan (the semantics function S needs the bolt
    first); a bolt in two slots of one object; bar slots without a side and side flags on
    other objects; objects attached to no bolt; bolts whose chain does not end in a nut
    (CUBE or RNUT); and for each ASSEMBLY that each of its misc- and nut-parts holds
    something on the assembly's bolt and that its nut-part holds the end of that bolt's chain.

    Returns
    -------
    list of str
        One sentence per problem, in plan order; empty when the plan is feasible.
    """
    problems: list[str] = []
    objects = plan.objects()
    first: dict[str, Part] = {}
    position: dict[str, int] = {}
    for i, o in enumerate(objects):
        if o.name in first:
            problems.append(f"{o.name}{_at(o)} appears twice in the plan (first{_at(first[o.name])})")
        else:
            first[o.name] = o
            position[o.name] = i
    bolt_names = {o.name for o in objects if o.kind == "BOLT"}

    for i, o in enumerate(objects):
        allowed = SLOT_COUNTS[o.kind]
        if o.holes not in allowed:
            want = " or ".join(str(n) for n in allowed)
            problems.append(f"{o.name}{_at(o)} has {o.holes} slot{'s' if o.holes != 1 else ''}"
                            f", a {o.kind} has {want}")
        seen: dict[str, int] = {}
        for j, s in enumerate(o.slots, 1):
            if s.bolt is None:
                continue
            where = f"slot {j} of {o.name}{_at(s)}"
            if s.bolt not in bolt_names:
                problems.append(f"{where} refers to {s.bolt}, which does not exist in the plan")
            elif position.get(s.bolt, -1) > i:
                problems.append(f"{where} refers to {s.bolt}, which comes only later in the plan")
            if s.bolt in seen:
                problems.append(f"{s.bolt} is used twice on {o.name}: slots {seen[s.bolt]} and {j}")
            else:
                seen[s.bolt] = j
            if o.kind == "BAR" and s.side is None:
                problems.append(f"{where} holds {s.bolt} without a side flag (a or b)")
            if o.kind != "BAR" and s.side is not None:
                problems.append(f"{where} has a side flag, but only bar slots have one")
        if o.kind != "BOLT" and o.slots and not seen:
            problems.append(f"{o.name}{_at(o)} is attached to no bolt")

    chains = plan.chains()
    for b in plan.bolts():
        chain = chains[b.name]
        if not chain:
            problems.append(f"{b.name}{_at(b)} carries nothing, so its chain does not end in a nut")
        elif chain[-1][0].kind not in NUT_KINDS:
            words = " ⊑ ".join([b.name] + [o.name for o, _ in chain])
            problems.append(f"the chain of {b.name} ({words}) ends in {chain[-1][0].name}, "
                            f"not in a nut (CUBE or RNUT)")

    for asm in plan.root.assemblies():
        bolt = asm.main_bolt().name
        for role, part in [*(("misc-part", m) for m in asm.misc), ("nut-part", asm.nut)]:
            names = {o.name for o in _objects_of(part)}
            holds = any(s.bolt == bolt for o in _objects_of(part) for s in o.slots)
            label = part.name if isinstance(part, Part) else f"ASSEMBLY({part.function})"
            if not holds:
                problems.append(f"{role} {label}{_at(part)} of ASSEMBLY({asm.function}){_at(asm)} "
                                f"holds nothing on {bolt}, the bolt of that assembly")
            elif role == "nut-part" and _chain_end_within(chains.get(bolt, []), asm) not in names:
                problems.append(f"nut-part {label}{_at(part)} of ASSEMBLY({asm.function}){_at(asm)} "
                                f"does not hold the end of the chain of {bolt}")
    return problems


def _chain_end_within(chain, asm: Assembly) -> str | None:
    inside = {id(o) for o in asm.objects()}
    ends = [o.name for o, _ in chain if id(o) in inside]
    return ends[-1] if ends else None


def _objects_of(part) -> list[Part]:
    return list(part.objects()) if isinstance(part, Assembly) else [part]
