"""Random *planar* baufix assemblies: plans the renderer can lay out in the image plane.

:func:`baufix_kb.generate.random_assembly` draws feasible assemblies from a combinatorial
model; most of those with five bolts or more cannot be laid flat
(:mod:`baufix_kb.vision.layout` refuses them). This module grows an assembly one bolt at a
time and keeps a bolt only if the assembly so far still lays out (thesis 3.3.1 and 4.2.2:
the objects on a bolt lie on its axis in chain order, bolts through one bar are parallel
and perpendicular to it, a cube's four holes face four directions, so bolts in
neighbouring holes enclose 90 degrees and in opposite holes 180 degrees), does not overlap
itself, stays small enough for a 640x480 scene and can be told apart from other
interpretations (no two collinear bolts meet in a cube while one passes a nut on its way:
which of them goes through that nut cannot be seen). Every new bolt either passes through a
free hole of a bar already there (from either side, possibly through further bars) or is
screwed into a free hole of a cube already there; it may carry new miscellaneous parts
(bars of 3, 5 or 7 holes, rings, sockets, fellies) and ends in a new cube or rhomb-nut
unless it ends in an old cube. Bolt colours respect the load a bolt carries (a green bolt
carries at most ``bolt_capacity_mm["green"]`` = 52 mm, two cubes; extents from
``axial_extent_mm`` of ``knowledge_bases/baufix.yaml``). The finished assembly must have a
syntactic structure; its first one is written as a high-level plan
(:func:`baufix_kb.andor.assembly_plan`), whose objects carry their colours.

Examples
--------
>>> from baufix_kb.plans import check_feasibility, parse_plan
>>> text = random_planar_plan(4, seed=1)
>>> plan = parse_plan(text)
>>> len(plan.bolts()), check_feasibility(plan)
(4, [])
>>> random_planar_plan(4, seed=1) == text          # deterministic for a seed
True
"""
from __future__ import annotations

import random

import numpy as np

from ernest.errors import InputError, UsageError

from .chains import Assembly, Attachment

__all__ = ["MAX_BOLTS", "AXIAL_EXTENT_MM", "BOLT_CAPACITY_MM", "random_planar_assembly",
           "random_planar_plan", "planar_plans", "load_of"]

#: Largest number of bolts asked for.
MAX_BOLTS = 12
#: Extent of an object along the bolt it sits on (mm), as ``axial_extent_mm`` in the KB.
AXIAL_EXTENT_MM = {"BAR": 12.0, "CUBE": 26.0, "RNUT": 10.0, "RING": 5.0, "FELLY": 10.0,
                   "SOCKET": 14.0}
#: Load a bolt's thread carries (mm) by colour, as ``bolt_capacity_mm`` in the KB.
BOLT_CAPACITY_MM = {"green": 52.0}
BOLT_COLOURS = ("red", "yellow", "blue", "green", "orange")
CUBE_COLOURS = ("red", "yellow", "green", "blue")
#: Largest diagonal of the laid out assembly (mm): the renderer draws at least 0.9 px/mm
#: and fits 0.85 * 480 px, so this keeps a 640x480 scene from cutting the assembly.
MAX_DIAGONAL_MM = 380.0
#: Most objects a bolt carries (nut included) and most load (mm): the kit's longest bolt.
MAX_CHAIN = 4
MAX_LOAD_MM = 64.0

#: Probability that a bolt passes through a new nut before its end (Fig. 6.1(a)).
P_MID_NUT = 0.12

_NEW_MISC = (("BAR", 0.5), ("RING", 0.2), ("SOCKET", 0.15), ("FELLY", 0.15))
_BAR_HOLES = (3, 5, 7)


def load_of(kinds) -> float:
    """The load (mm) a bolt carrying objects of these kinds bears (nut included).

    >>> load_of(["CUBE", "CUBE"])
    52.0
    """
    return float(sum(AXIAL_EXTENT_MM[k] for k in kinds))


class _Builder:
    """The growing assembly: objects, chains and attachments."""

    def __init__(self, rng: random.Random):
        self.rng = rng
        self.types: dict[str, str] = {}
        self.holes: dict[str, int] = {}
        self.colors: dict[str, str] = {}
        self.chains: dict[str, tuple[str, ...]] = {}
        self.slots: dict[tuple[str, str], Attachment] = {}
        self.counters: dict[str, int] = {}
        self.blocked: set[tuple[str, int]] = set()   # the other holes of a cube a bolt passes

    # -- objects -------------------------------------------------------------------------
    def name(self, kind: str) -> str:
        self.counters[kind] = self.counters.get(kind, 0) + 1
        return f"{kind}{self.counters[kind]}"

    def free_holes(self, obj: str) -> list[int]:
        used = {att.hole for (b, o), att in self.slots.items() if o == obj}
        used |= {h for (o, h) in self.blocked if o == obj}
        return [h for h in range(1, self.holes[obj] + 1) if h not in used]

    def existing(self, kind: str) -> list[str]:
        return [o for o, t in self.types.items() if t == kind and self.free_holes(o)]

    # -- proposals -----------------------------------------------------------------------
    def propose(self, first: bool):
        """A candidate bolt: (chain objects, their kinds, new objects, attachments)."""
        rng = self.rng
        new: dict[str, tuple[str, int]] = {}     # name -> (kind, holes)
        counters = dict(self.counters)

        def fresh(kind):
            counters[kind] = counters.get(kind, 0) + 1
            name = f"{kind}{counters[kind]}"
            holes = rng.choice(_BAR_HOLES) if kind == "BAR" else 4 if kind == "CUBE" else 1
            new[name] = (kind, holes)
            return name

        def new_misc():
            r, acc = rng.random(), 0.0
            for kind, w in _NEW_MISC:
                acc += w
                if r < acc:
                    return fresh(kind)
            return fresh(_NEW_MISC[-1][0])  # pragma: no cover

        side = rng.choice("ab")
        old: list[tuple[str, int]] = []          # existing objects with the hole used
        bars, cubes = self.existing("BAR"), self.existing("CUBE")
        nut = None
        if not first:
            if not bars and not cubes:
                return None
            if bars and (not cubes or rng.random() < 0.6):
                bar = rng.choice(bars)
                old.append((bar, rng.choice(self.free_holes(bar))))
                others = [b for b in bars if b != bar]
                if others and rng.random() < 0.3:
                    b2 = rng.choice(others)
                    old.append((b2, rng.choice(self.free_holes(b2))))
                if cubes and rng.random() < 0.25:
                    c = rng.choice(cubes)
                    nut = (c, rng.choice(self.free_holes(c)))
            else:
                c = rng.choice(cubes)
                nut = (c, rng.choice(self.free_holes(c)))
                others = bars
                if others and rng.random() < 0.2:
                    b2 = rng.choice(others)
                    old.append((b2, rng.choice(self.free_holes(b2))))
        # new miscellaneous parts: before or after the old ones, at random
        misc = [o for o, _ in old]
        k_new = rng.choice((0, 0, 1, 1, 2)) if not first else rng.choice((0, 1, 1, 2))
        for _ in range(k_new):
            misc.insert(rng.randint(0, len(misc)), new_misc())
        if rng.random() < P_MID_NUT:   # a nut the bolt passes through: a complex bolt part
            misc.insert(rng.randint(0, len(misc)), fresh("CUBE" if rng.random() < 0.6 else "RNUT"))
        if nut is None:
            nut_name = fresh("CUBE" if rng.random() < 0.6 else "RNUT")
            nut = (nut_name, None)
        chain = misc + [nut[0]]
        if len(chain) > MAX_CHAIN:
            return None
        holes = dict(old)
        if nut[1] is not None:
            holes[nut[0]] = nut[1]
        for name, (kind, n) in new.items():
            holes[name] = rng.randint(1, n)
        return chain, new, holes, side, counters

    def kind(self, obj, new):
        return new[obj][0] if obj in new else self.types[obj]

    def add(self, proposal) -> str:
        chain, new, holes, side, counters = proposal
        bolt = self.name("BOLT")
        for name, (kind, n) in new.items():
            self.types[name] = kind
            self.holes[name] = n
            if kind == "CUBE":
                self.colors[name] = self.rng.choice(CUBE_COLOURS)
        self.counters.update({k: v for k, v in counters.items() if k != "BOLT"})
        self.types[bolt] = "BOLT"
        self.holes[bolt] = 0
        load = load_of(self.types[o] for o in chain)
        colours = [c for c in BOLT_COLOURS if load <= BOLT_CAPACITY_MM.get(c, float("inf"))]
        self.colors[bolt] = self.rng.choice(colours)
        self.chains[bolt] = (bolt, *chain)
        for o in chain:
            self.slots[(bolt, o)] = Attachment(holes[o], side if self.types[o] == "BAR" else None)
        for o in chain[:-1]:
            if self.types[o] == "CUBE":
                # a bolt passing through a cube fills its centre: no other bolt fits in
                self.blocked.update((o, h) for h in range(1, 5) if h != holes[o])
        return bolt

    def snapshot(self):
        return (dict(self.types), dict(self.holes), dict(self.colors), dict(self.chains),
                dict(self.slots), dict(self.counters), set(self.blocked))

    def restore(self, snap):
        (self.types, self.holes, self.colors, self.chains, self.slots,
         self.counters, self.blocked) = (type(x)(x) for x in snap)

    def assembly(self) -> Assembly:
        return Assembly(dict(self.types), dict(self.holes), dict(self.chains), dict(self.slots),
                        dict(self.colors))


def _decidable(b: _Builder) -> bool:
    """No two bolts meet head to head in a cube while one of them passes a nut on its way:
    the image cannot tell which of the two collinear bolts goes through that nut (their
    shafts are hidden), so such a scene has two equally good interpretations."""
    through = {bolt for bolt, chain in b.chains.items()
               if any(b.types[o] in ("CUBE", "RNUT") for o in chain[1:-1])}
    for (bolt, obj), att in b.slots.items():
        if b.types[obj] != "CUBE":
            continue
        opposite = (att.hole + 1) % 4 + 1
        for (other, o2), a2 in b.slots.items():
            if o2 == obj and a2.hole == opposite and (bolt in through or other in through):
                return False
    return True


def _spec(b: _Builder):
    """The layout's view of the assembly built so far."""
    from .vision.layout import AssemblySpec, ChainLink, PartSpec
    parts = {o: PartSpec(o, t, b.colors.get(o), b.holes[o] if t == "BAR" else None)
             for o, t in b.types.items()}
    chains = {bolt: [ChainLink(o, b.slots[(bolt, o)].hole - 1, b.slots[(bolt, o)].side)
                     for o in chain[1:]] for bolt, chain in b.chains.items()}
    return AssemblySpec(parts, chains)


def _lays_out(spec) -> bool:
    from .vision.layout import LayoutError, layout_assembly
    try:
        placed = layout_assembly(spec)
    except LayoutError:
        return False
    pts = np.concatenate([q for p in placed for q in p.polygons()])
    return float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0)))) <= MAX_DIAGONAL_MM


def random_planar_assembly(n_bolts: int, seed: int | random.Random | None = None, *,
                           tries: int = 60) -> Assembly:
    """A random connected planar assembly with ``n_bolts`` bolts (1..:data:`MAX_BOLTS`).

    Parameters
    ----------
    n_bolts : int
    seed : int or random.Random, optional
        The same seed gives the same assembly.
    tries : int
        Candidate bolts drawn per bolt before the assembly is started again.

    Returns
    -------
    baufix_kb.chains.Assembly
        With types, holes, chains, attachments (hole, bar side) and colours of bolts and
        cubes; it lays out in the plane and has a syntactic structure.
    """
    if not isinstance(n_bolts, int) or not 1 <= n_bolts <= MAX_BOLTS:
        raise UsageError(f"the number of bolts must be 1..{MAX_BOLTS}, not {n_bolts!r}")
    rng = seed if isinstance(seed, random.Random) else random.Random(seed)
    from .andor import count_structures
    for _ in range(200):
        b = _Builder(rng)
        ok = True
        for i in range(n_bolts):
            for _ in range(tries):
                prop = b.propose(first=(i == 0))
                if prop is None:
                    continue
                snap = b.snapshot()
                b.add(prop)
                if _decidable(b) and _lays_out(_spec(b)):
                    break
                b.restore(snap)
            else:
                ok = False
                break
        if ok:
            a = b.assembly()
            if count_structures(a.validate()) > 0:
                return a
    raise RuntimeError("could not generate a planar assembly")  # pragma: no cover


def random_planar_plan(n_bolts: int, seed: int | random.Random | None = None) -> str:
    """The plan text (one line, with colours) of :func:`random_planar_assembly`.

    The plan is checked to parse, to be feasible and to lay out as it is written (it is
    the text the renderer and the detection benchmark are given).
    """
    from .andor import assembly_plan
    from .plans import check_feasibility, parse_plan
    from .vision.layout import LayoutError, layout_assembly, spec_from_plan
    rng = seed if isinstance(seed, random.Random) else random.Random(seed)
    for _ in range(50):
        a = random_planar_assembly(n_bolts, rng)
        try:
            text = assembly_plan(a)
        except InputError:   # pragma: no cover - count_structures said there is one
            continue
        plan = parse_plan(text)
        if check_feasibility(plan):
            continue  # pragma: no cover
        try:
            layout_assembly(spec_from_plan(plan))
        except LayoutError:  # pragma: no cover - the same constraints as while growing
            continue
        return text
    raise RuntimeError("could not generate a planar plan")  # pragma: no cover


def planar_plans(n_bolts: int, count: int, seed: int = 0) -> list[str]:
    """``count`` plans of ``n_bolts`` bolts from one seeded generator."""
    rng = random.Random(f"planar-{seed}-{n_bolts}")
    return [random_planar_plan(n_bolts, rng) for _ in range(count)]
