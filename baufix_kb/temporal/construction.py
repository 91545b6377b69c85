"""The true two-handed construction of assemblies from loose parts (thesis 3.3.2).

:func:`construction` turns plans into the sequence of actions a constructor with two hands
carries out, under the restrictions of 3.3.2: each hand holds one object or one (partial)
assembly; an assembly is built bolt-part first, then its misc-parts and its nut-part are
attached one after the other (``Connect``); a sub-assembly is built and put back on the
table before the assembly that uses it is begun. ``Pick`` and ``Place`` are observable (an
object disappears / appears), ``Connect`` happens in the hands, out of view.

Table objects have ids: ``A1.BOLT1`` (an elementary part of assembly 1), ``A1.S2`` (its
second sub-assembly in build order) and ``A1`` (the finished assembly 1).

Every built assembly gets the partially ordered set of 3.3.2 as nested lists: a chain
``[bolt-part, part, part, ...]`` whose elements are part ids or, for a sub-assembly, its own
chain (a set in the thesis' notation).

>>> from baufix_kb.plans import parse_plan
>>> plan = parse_plan("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
...                   "ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1 (BOLT2) () (BOLT1) ()")
>>> c = construction([plan])
>>> [(s.action, s.object) for s in c.steps][:4]
[('pick', 'A1.BOLT2'), ('pick', 'A1.CUBE1'), ('connect', 'A1.CUBE1'), ('place', 'A1.S1')]
>>> poset_text(c.objects["A1"].poset)
'BOLT1 ⊑ RING1 ⊑ BAR1 ⊑ {BOLT2 ⊑ CUBE1}'
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from baufix_kb.plans import Assembly, Part, Plan, Slot, format_plan


@dataclass
class TableObject:
    """Something that can lie on the table: an elementary part or a (sub-)assembly."""
    id: str
    kind: str                      # "part" or "assembly"
    parts: list                    # plan names of its elementary parts, plan order
    assembly: int                  # index of the plan it belongs to
    plan: str | None = None        # for assemblies: the plan text (a HighestLevel plan)
    poset: list | None = None      # for assemblies: the chain of 3.3.2
    label: str | None = None       # for parts: the kind (BOLT, RING, ...)


@dataclass
class Step:
    """One action. ``object`` is what is picked, connected (the hand-2 content) or placed."""
    action: str                    # "pick", "connect", "place"
    object: str
    hand: int
    holding: list = field(default_factory=list)   # connect: the ids in the other hand before


@dataclass
class Construction:
    steps: list
    objects: dict                  # id -> TableObject
    initial: list                  # ids on the table at the start
    finals: list                   # ids of the finished assemblies


def subplan(asm: Assembly) -> Plan:
    """A sub-assembly as a plan of its own: HighestLevel, holes taken by bolts outside it freed.

    >>> from baufix_kb.plans import parse_plan
    >>> p = parse_plan("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 "
    ...                "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")
    >>> format_plan(subplan(p.root.nut))
    'ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () () ()'
    """
    bolts = {o.name for o in asm.objects() if o.kind == "BOLT"}

    def free(node):
        if isinstance(node, Part):
            return replace(node, slots=tuple(s if s.bolt in bolts or s.bolt is None else Slot()
                                             for s in node.slots))
        return replace(node, bolt=free(node.bolt), misc=tuple(free(m) for m in node.misc),
                       nut=free(node.nut))
    return Plan(replace(free(asm), function="HighestLevel"))


def poset_text(chain, names=None) -> str:
    """The thesis' notation of a chain: ``BOLT1 ⊑ RING1 ⊑ {BOLT2 ⊑ CUBE1}``; ``names`` maps
    ids to what to print (default: the id after its last dot)."""
    def one(x):
        if isinstance(x, list):
            return "{" + poset_text(x, names) + "}"
        return names[x] if names and x in names else str(x).rsplit(".", 1)[-1]
    return " ⊑ ".join(one(x) for x in chain)


class _Builder:
    def __init__(self, k: int):
        self.k = k
        self.prefix = f"A{k + 1}"
        self.steps: list = []
        self.objects: dict = {}
        self.subs = 0

    def part(self, p: Part) -> str:
        oid = f"{self.prefix}.{p.name}"
        self.objects.setdefault(oid, TableObject(oid, "part", [p.name], self.k, label=p.kind))
        return oid

    def build(self, asm: Assembly, top: bool) -> tuple[str, list]:
        """Steps that build ``asm`` from the table and put it back; its id and chain."""
        elems = []
        for child in asm.parts:               # sub-assemblies first, each back on the table
            if isinstance(child, Assembly):
                elems.append(self.build(child, False))
            else:
                elems.append((self.part(child), None))
        bolt_id = elems[0][0]
        self.steps.append(Step("pick", bolt_id, 0))
        holding = [bolt_id]
        for oid, _ in elems[1:]:
            self.steps.append(Step("pick", oid, 1))
            self.steps.append(Step("connect", oid, 1, list(holding)))
            holding.append(oid)
        if top:
            aid = self.prefix
        else:
            self.subs += 1
            aid = f"{self.prefix}.S{self.subs}"
        chain = [sub if sub is not None else oid for oid, sub in elems]
        names = [o.name for o in asm.objects()]
        self.objects[aid] = TableObject(aid, "assembly", names, self.k,
                                        plan=format_plan(subplan(asm)), poset=chain)
        self.steps.append(Step("place", aid, 0))
        return aid, [x for x in chain]


def construction(plans: list) -> Construction:
    """The two-handed construction of every plan, one after the other."""
    steps, objects, finals = [], {}, []
    for k, plan in enumerate(plans):
        b = _Builder(k)
        aid, _ = b.build(plan.root, True)
        steps += b.steps
        objects.update(b.objects)
        finals.append(aid)
    initial = [oid for oid, o in objects.items() if o.kind == "part"]
    return Construction(steps, objects, initial, finals)


def chain_ids(chain) -> list:
    """Every part id in a chain, nested chains included, in order."""
    out = []
    for x in chain:
        out.extend(chain_ids(x) if isinstance(x, list) else [x])
    return out
