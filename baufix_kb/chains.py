"""Bolted assemblies as partially ordered chains, and their disassembly (thesis 3.3.1, 4.1, C.2).

Each bolt ``BOLTi`` of a bolted assembly induces the relation *carries on BOLTi*; the bolt and
the objects attached to it form a chain ``BOLTi ⊑ o1 ⊑ ... ⊑ nut`` (App. C.2), one maximal
chain per bolt. An :class:`Assembly` holds those chains together with what a plan says about
the objects (type, number of holes, which hole each bolt occupies and from which side it
enters a bar); a :class:`Subassembly` is a hashable part of it -- a set of objects, the
(remaining) chains among them, and the order constraints inherited from chains that were
loosened above it (see :func:`disassemble`).

Disassembly (4.1): loosening a chain's bolt from its maximal element (a nut) releases the
miscellaneous objects that nut fixated on that bolt -- those above the highest other nut on
the chain -- and the rest falls apart into connected subassemblies, objects on several bolts
holding chains together.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

from ernest.errors import InputError

__all__ = ["BOLT_TYPES", "NUT_TYPES", "MISC_TYPES", "DEFAULT_HOLES", "FUNCTION_ORDER",
           "Attachment", "Assembly", "Subassembly", "Decomposition", "object_type",
           "name_key", "assembly_from_chains", "assembly_from_plan", "disassemble", "decompositions",
           "format_subassembly"]

BOLT_TYPES = frozenset({"BOLT"})
NUT_TYPES = frozenset({"CUBE", "RNUT"})
MISC_TYPES = frozenset({"BAR", "RING", "FELLY", "SOCKET"})
DEFAULT_HOLES = {"BOLT": 0, "CUBE": 4, "RNUT": 1, "RING": 1, "FELLY": 1, "SOCKET": 1, "BAR": 3}
#: The functions of mating features (3.1.2): bolt-, misc- and nut-part, in this order.
FUNCTION_ORDER = ("BP", "MP", "NP")

_NAME = re.compile(r"([A-Z]+)(\d*)$")


def object_type(name: str) -> str:
    """The type of an object named like ``CUBE2`` (its letters).

    >>> object_type("RNUT1"), object_type("BAR12")
    ('RNUT', 'BAR')
    """
    m = _NAME.match(name)
    if not m:
        raise InputError(f"bad object name {name!r} (expected letters and a number, e.g. BAR1)")
    return m.group(1)


def name_key(name: str) -> tuple[str, int, str]:
    """Sort key ordering ``BOLT2`` before ``BOLT10``."""
    m = _NAME.match(name)
    if not m:
        return (name, 0, name)
    return (m.group(1), int(m.group(2) or 0), name)


@dataclass(frozen=True)
class Attachment:
    """Where a bolt enters an object: the hole (1-based) and, for bars, the side ``a``/``b``."""

    hole: int | None = None
    side: str | None = None


@dataclass(frozen=True)
class Subassembly:
    """A (sub)assembly: objects, maximal chains among them (tuples starting with the bolt,
    each of two or more objects) and order constraints (tuples of objects that must appear
    in this order in any plan, left by chains loosened above)."""

    objects: frozenset
    chains: frozenset = frozenset()
    orders: frozenset = frozenset()

    @property
    def elementary(self) -> bool:
        return len(self.objects) == 1

    def chain_of(self, bolt: str) -> tuple[str, ...] | None:
        for c in self.chains:
            if c[0] == bolt:
                return c
        return None

    def sorted_chains(self) -> list[tuple[str, ...]]:
        return sorted(self.chains, key=lambda c: name_key(c[0]))

    def sorted_objects(self) -> list[str]:
        return sorted(self.objects, key=name_key)


@dataclass
class Assembly:
    """A bolted assembly: objects with types and hole counts, one maximal chain per bolt
    (``chains[bolt] = (bolt, o1, ..., nut)``), and the attachment of each bolt to each
    object on its chain (``slots[(bolt, obj)]``)."""

    types: dict[str, str]
    holes: dict[str, int]
    chains: dict[str, tuple[str, ...]]
    slots: dict[tuple[str, str], Attachment] = field(default_factory=dict)
    colors: dict[str, str] = field(default_factory=dict)

    @property
    def objects(self) -> list[str]:
        return sorted(self.types, key=name_key)

    @property
    def bolts(self) -> list[str]:
        return sorted((o for o, t in self.types.items() if t in BOLT_TYPES), key=name_key)

    def whole(self) -> Subassembly:
        """The whole assembly as a :class:`Subassembly` (the root of its AND/OR graph)."""
        return Subassembly(frozenset(self.types),
                           frozenset(c for c in self.chains.values() if len(c) > 1))

    def function(self, obj: str) -> str:
        """The function of the mating features an object supplies: BP, MP or NP."""
        t = self.types[obj]
        return "BP" if t in BOLT_TYPES else "NP" if t in NUT_TYPES else "MP"

    def hole_usage(self, obj: str) -> list[tuple[str, str | None] | None]:
        """For each hole of ``obj``, ``(bolt, side)`` of the bolt in it, or ``None``."""
        usage: list = [None] * self.holes.get(obj, 0)
        for (bolt, o), att in self.slots.items():
            if o == obj and att.hole is not None and 1 <= att.hole <= len(usage):
                usage[att.hole - 1] = (bolt, att.side)
        return usage

    def validate(self, file: str | None = None) -> "Assembly":
        """Check the chains are physically sensible; raise :class:`InputError` if not."""
        seen_holes: dict[tuple[str, int], str] = {}
        for bolt, chain in self.chains.items():
            if self.types.get(bolt) not in BOLT_TYPES or chain[0] != bolt:
                raise InputError(f"chain {' '.join(chain)} does not start with its bolt", file)
            if len(set(chain)) != len(chain):
                raise InputError(f"object repeated on the chain of {bolt}", file)
            for o in chain[1:]:
                if self.types.get(o) in BOLT_TYPES:
                    raise InputError(f"bolt {o} is attached to {bolt}", file)
            if len(chain) > 1 and self.types[chain[-1]] not in NUT_TYPES:
                raise InputError(f"the chain of {bolt} ends in {chain[-1]}, not in a nut", file)
            for o in chain[1:]:
                att = self.slots.get((bolt, o))
                if att is not None and att.hole is not None:
                    if not 1 <= att.hole <= self.holes.get(o, 0):
                        raise InputError(f"{o} has no hole {att.hole}", file)
                    other = seen_holes.setdefault((o, att.hole), bolt)
                    if other != bolt:
                        raise InputError(f"hole {att.hole} of {o} holds {other} and {bolt}", file)
        return self


def assembly_from_chains(chains: Iterable[Sequence[str]], holes: Mapping[str, int] | None = None,
                         slots: Mapping[tuple[str, str], Attachment] | None = None,
                         objects: Iterable[str] = ()) -> Assembly:
    """Build an :class:`Assembly` from its maximal chains.

    Object types come from the names; hole counts from ``holes`` or :data:`DEFAULT_HOLES`;
    attachments from ``slots`` or, where missing, the first free hole (side ``a``).

    Examples
    --------
    The assembly of Fig. 3.4 / 3.17(b):

    >>> a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]])
    >>> a.hole_usage("CUBE1")
    [('BOLT1', None), ('BOLT2', None), None, None]
    """
    holes = dict(holes or {})
    slots = dict(slots or {})
    types: dict[str, str] = {o: object_type(o) for o in objects}
    chain_map: dict[str, tuple[str, ...]] = {}
    for chain in chains:
        chain = tuple(chain)
        if not chain:
            continue
        for o in chain:
            types[o] = object_type(o)
        chain_map[chain[0]] = chain
    for o, t in types.items():
        holes.setdefault(o, DEFAULT_HOLES.get(t, 1))
    used: dict[str, set[int]] = {}
    for (b, o), att in slots.items():
        if att.hole is not None:
            used.setdefault(o, set()).add(att.hole)
    for bolt in sorted(chain_map, key=name_key):
        for o in chain_map[bolt][1:]:
            if (bolt, o) in slots:
                continue
            free = [h for h in range(1, holes[o] + 1) if h not in used.get(o, set())]
            hole = free[0] if free else None
            if hole is not None:
                used.setdefault(o, set()).add(hole)
            slots[(bolt, o)] = Attachment(hole, "a" if types[o] == "BAR" else None)
    return Assembly(types, holes, chain_map, slots).validate()


def assembly_from_plan(plan) -> Assembly:
    """The chains of a parsed plan (:class:`baufix_kb.plans.Plan`): one maximal chain per
    bolt -- the bolt, then the objects holding it in plan order (3.3.1, 4.2.2).

    Raises :class:`InputError` (naming the plan's file) if an object is named twice or a
    chain is not physically sensible (e.g. does not end in a nut).

    Examples
    --------
    >>> from baufix_kb.plans import parse_plan
    >>> p = parse_plan("ASSEMBLY(Highest Level) BOLT2 ASSEMBLY(Complex Nut) BOLT1 "
    ...                "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")   # Fig. 3.18(b)
    >>> a = assembly_from_plan(p)
    >>> a.chains
    {'BOLT2': ('BOLT2', 'CUBE1'), 'BOLT1': ('BOLT1', 'BAR1', 'CUBE1')}
    >>> a.slots[("BOLT2", "CUBE1")]
    Attachment(hole=3, side=None)
    """
    file = getattr(plan, "file", None)
    types: dict[str, str] = {}
    holes: dict[str, int] = {}
    colors: dict[str, str] = {}
    for o in plan.objects():
        if o.name in types:
            raise InputError(f"{o.name} appears twice in the plan", file, o.line, o.column)
        types[o.name] = o.kind
        holes[o.name] = len(o.slots)
        if o.color:
            colors[o.name] = o.color
    chains: dict[str, tuple[str, ...]] = {}
    slots: dict[tuple[str, str], Attachment] = {}
    for bolt, chain in plan.chains().items():
        for o, hole in chain:
            if (bolt, o.name) in slots:
                raise InputError(f"{bolt} is used twice on {o.name}", file, o.line, o.column)
            slots[(bolt, o.name)] = Attachment(hole, o.slots[hole - 1].side)
        chains[bolt] = (bolt, *(o.name for o, _hole in chain))
    for (bolt, o) in slots:
        if bolt not in types:
            raise InputError(f"{o} holds {bolt}, which is not in the plan", file)
    return Assembly(types, holes, chains, slots, colors).validate(file)


@dataclass(frozen=True)
class Decomposition:
    """One way to disassemble a subassembly: loosen the chain of ``bolt``.

    ``parts`` are the bolt part, the misc parts (in the order of the chain) and the nut part;
    ``functions[i]`` is the set of functions (``BP``, ``MP``, ``NP``) part ``i`` contributes
    to the connection -- ``{"MP", "NP"}`` for a MISC-NUT-PART (App. A.2).
    """

    bolt: str
    parts: tuple[Subassembly, ...]
    functions: tuple[frozenset, ...]


def _is_subsequence(short: Sequence[str], long: Sequence[str]) -> bool:
    it = iter(long)
    return all(x in it for x in short)


def disassemble(sub: Subassembly, bolt: str, assembly: Assembly) -> Decomposition | None:
    """Loosen the chain of ``bolt`` in ``sub`` from its maximal element (4.1).

    Returns ``None`` if that is no decomposition: the chain is a lone bolt or does not end
    in a nut, the bolt part stays connected to the nut part, or the parts cannot be put
    together sequentially -- the objects of every chain and order constraint of ``sub``
    must lie in the parts in order (bolt part first, nut part last), which is what makes
    the decomposition a plan ``ASSEMBLY BOLT-PART MISC-PART* NUT-PART`` whose mating feature
    graph is that of ``sub``.

    Examples
    --------
    Detaching CUBE2 from BOLT2 in the assembly of Fig. 4.1(a):

    >>> a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"],
    ...                           ["BOLT2", "RNUT1", "BAR1", "CUBE2"], ["BOLT3", "CUBE1"]])
    >>> d = disassemble(a.whole(), "BOLT2", a)
    >>> [format_subassembly(p) for p in d.parts]
    ['BOLT2 < RNUT1', 'BOLT1 < BAR1 < CUBE1, BOLT3 < CUBE1', 'CUBE2']
    >>> [sorted(f) for f in d.functions]
    [['BP'], ['MP'], ['NP']]
    """
    chain = sub.chain_of(bolt)
    if chain is None or len(chain) < 2:
        return None
    types = assembly.types
    nut = chain[-1]
    if types[nut] not in NUT_TYPES:
        return None
    j = 0
    for i in range(len(chain) - 2, 0, -1):
        if types[chain[i]] in NUT_TYPES:
            j = i
            break
    kept, released = chain[:j + 1], chain[j + 1:-1]
    remaining = [c for c in sub.chains if c != chain]
    if len(kept) > 1:
        remaining.append(kept)
    comp = _components(sub.objects, remaining)
    b_root, n_root = comp[bolt], comp[nut]
    if b_root == n_root:
        return None
    order = [b_root]
    for o in released:
        r = comp[o]
        if r not in order and r != n_root:
            order.append(r)
    order.append(n_root)
    if len(set(comp.values())) != len(order):  # cannot happen for a connected sub
        return None
    rank = {r: i for i, r in enumerate(order)}
    constraints = [chain, *sub.orders]
    for seq in constraints:
        ranks = [rank[comp[o]] for o in seq]
        if any(x > y for x, y in zip(ranks, ranks[1:])):
            return None
    parts = [_part_of(sub, comp, r, remaining, constraints) for r in order]
    released_set = set(released)
    functions = [frozenset(f for f, present in (("BP", bolt in p.objects),
                                                ("MP", bool(p.objects & released_set)),
                                                ("NP", nut in p.objects)) if present)
                 for p in parts]
    return Decomposition(bolt, tuple(parts), tuple(functions))


def _components(objects, chains) -> dict:
    """Each object's component (a representative object) when only ``chains`` hold them
    together. A union-find rather than networkx: this runs for every subassembly of an
    AND/OR graph, where building a graph object per call would dominate."""
    parent = {o: o for o in objects}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for c in chains:
        r = find(c[0])
        for o in c[1:]:
            s = find(o)
            if s != r:
                parent[s] = r
    return {o: find(o) for o in objects}


def _part_of(sub, comp, root, chains, constraints) -> Subassembly:
    """The subassembly of the component ``root``: its objects, chains, and the order
    constraints that its chains do not already imply."""
    objs = frozenset(o for o in sub.objects if comp[o] == root)
    mine = frozenset(c for c in chains if comp[c[0]] == root)
    orders = set()
    for seq in constraints:
        restricted = tuple(o for o in seq if o in objs)
        if len(restricted) > 1 and not any(_is_subsequence(restricted, c) for c in mine):
            orders.add(restricted)
    return Subassembly(objs, mine, frozenset(orders))


def decompositions(sub: Subassembly, assembly: Assembly) -> list[Decomposition]:
    """All decompositions of ``sub``, one per loosenable chain, in the order of the bolts."""
    out = []
    for chain in sub.sorted_chains():
        d = disassemble(sub, chain[0], assembly)
        if d is not None:
            out.append(d)
    return out


def format_subassembly(sub: Subassembly) -> str:
    """Chains as ``BOLT1 < BAR1 < CUBE1`` joined by commas; an elementary object by name."""
    if sub.elementary:
        return next(iter(sub.objects))
    return ", ".join(" < ".join(c) for c in sub.sorted_chains())
