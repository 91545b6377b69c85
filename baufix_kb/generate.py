"""Random feasible bolted assemblies (for Fig. 4.3 and for testing counting against enumeration).

The model is combinatorial, not geometric, but it keeps what makes an assembly feasible:

- parts: bolts, bars with 3, 5 or 7 holes, cubes with 4 threaded holes, and single-hole parts
  (rings as miscellaneous objects, rhomb-nuts as nuts); every hole holds at most one bolt;
- every bolt has a length: it carries at most 1, 2 or 3 miscellaneous objects before its nut;
- the assembly is connected: every new bolt goes through a bar or into a cube already there;
- orders are physically consistent: every miscellaneous object and nut has a height, a bolt
  enters from above (side ``a``) or below (side ``b``), and along its chain the heights fall
  (from above) or rise (from below), the nut last -- so two bolts through the same bars meet
  them in compatible orders, and bar sides agree with those directions; moreover the orders
  of all chains together are acyclic (no two bolts meet the same two objects in opposite
  orders), so that the assembly has plans whose text order respects every chain (4.2.3);
- cubes are geometric: bolts through a common bar are parallel, and the four holes of a
  cube face four directions, so no cube takes two bolts that are (transitively) parallel;
- the assembly can be built sequentially, bolt part, misc parts and nut part at a time: it
  has at least one syntactic structure (a candidate without one -- e.g. two spacers side by
  side between two bars, held only by two bolts each through one of them -- is drawn again).

Examples
--------
>>> a = random_assembly(4, seed=1)
>>> len(a.bolts)
4
>>> random_assembly(4, seed=1).chains == a.chains   # deterministic for a seed
True
"""
from __future__ import annotations

import random
from typing import Iterable

from ernest.errors import UsageError

from .chains import Assembly, Attachment, name_key

__all__ = ["random_assembly", "random_assemblies"]

BAR_HOLES = (3, 5, 7)
BOLT_CAPACITY = (1, 2, 3)


def random_assembly(n_bolts: int, seed: int | random.Random | None = None, *,
                    p_cube_anchor: float = 0.4, p_extra_bar: float = 0.2,
                    p_ring: float = 0.25, p_rnut: float = 0.3) -> Assembly:
    """A random connected, feasible bolted assembly with ``n_bolts`` bolts.

    Parameters
    ----------
    n_bolts : int
        Number of bolts (maximal chains), at least 1.
    seed : int or random.Random, optional
        Seed (or generator) for reproducible results.
    p_cube_anchor : float
        Probability that a new bolt is screwed into a cube already present (else it goes
        through a bar already present), when both are possible.
    p_extra_bar : float
        Probability of passing through a further bar already present (closing a cycle).
    p_ring, p_rnut : float
        Probability that a new miscellaneous object is a ring (else a bar), and that a new
        nut is a rhomb-nut (else a cube).

    Returns
    -------
    Assembly
        With chains, hole counts and attachments (holes, bar sides).
    """
    if n_bolts < 1:
        raise UsageError("the number of bolts must be at least 1")
    rng = seed if isinstance(seed, random.Random) else random.Random(seed)
    from .andor import iter_structures
    for _ in range(1000):
        a = _attempt(n_bolts, rng, p_cube_anchor, p_extra_bar, p_ring, p_rnut)
        # one structure is enough: depth-first to the first (counting them all is
        # exponential in the bolts and made 30 bolts hang)
        if a is not None and next(iter_structures(a.validate()), None) is not None:
            return a
    raise RuntimeError("could not generate an assembly")  # pragma: no cover


def random_assemblies(n_bolts: int, count: int, seed: int = 0) -> Iterable[Assembly]:
    """``count`` random assemblies of ``n_bolts`` bolts from one seeded generator."""
    rng = random.Random(seed * 1000 + n_bolts)
    for _ in range(count):
        yield random_assembly(n_bolts, rng)


class _Growth:
    """The state of one attempt at a random assembly: objects, holes, heights along the
    bolts, chains, and what keeps it feasible (the chain order stays acyclic; bolts through
    one bar are parallel, so no cube takes two of them)."""

    def __init__(self, rng):
        self.rng = rng
        self.types: dict[str, str] = {}
        self.holes: dict[str, int] = {}
        self.height: dict[str, float] = {}
        self.free: dict[str, list[int]] = {}
        self.chains: dict[str, tuple[str, ...]] = {}
        self.slots: dict[tuple[str, str], Attachment] = {}
        self.counters: dict[str, int] = {}
        self.after: dict[str, set[str]] = {}       # union of the chain orders among non-bolt objects
        self.bolt_class: dict[str, str] = {}       # union-find over bolts: parallel through common bars
        self.on: dict[str, list[str]] = {}         # object -> bolts attached to it

    def reaches(self, x, y) -> bool:
        stack, seen = [x], {x}
        while stack:
            z = stack.pop()
            if z == y:
                return True
            for w in self.after.get(z, ()):
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        return False

    def cls(self, b):
        while self.bolt_class[b] != b:
            self.bolt_class[b] = self.bolt_class[self.bolt_class[b]]
            b = self.bolt_class[b]
        return b

    def parallel_ok(self, misc_existing, nut) -> bool:
        merged = {self.cls(b) for m in misc_existing for b in self.on.get(m, ()) if self.types[m] == "BAR"}
        for cube, bolts in self.on.items():
            if self.types[cube] != "CUBE":
                continue
            classes = ["*" if self.cls(b) in merged else self.cls(b) for b in bolts]
            if cube == nut:
                classes.append("*")
            if len(classes) != len(set(classes)):
                return False
        return True

    def consistent(self, objs) -> bool:
        """Adding ``objs`` (in chain order) keeps the union of chain orders acyclic."""
        return not any(self.reaches(objs[j], objs[i])
                       for i in range(len(objs)) for j in range(i + 1, len(objs)))

    def new(self, t: str) -> str:
        self.counters[t] = self.counters.get(t, 0) + 1
        name = f"{t}{self.counters[t]}"
        self.types[name] = t
        fixed = {"BOLT": 0, "CUBE": 4, "RNUT": 1, "RING": 1}
        self.holes[name] = fixed[t] if t in fixed else self.rng.choice(BAR_HOLES)
        self.free[name] = list(range(1, self.holes[name] + 1))
        return name

    def attach(self, bolt, misc, nut, direction) -> None:
        """Put the chain ``bolt, misc..., nut`` in place: free holes taken, orders joined."""
        rng, types = self.rng, self.types
        misc.sort(key=lambda o: direction * self.height[o])
        chain = (bolt, *misc, nut)
        side = "b" if direction > 0 else "a"
        for o in chain[1:]:
            h = rng.choice(self.free[o])
            self.free[o].remove(h)
            self.slots[(bolt, o)] = Attachment(h, side if types[o] == "BAR" else None)
        self.chains[bolt] = chain
        for x, y in zip(chain[1:], chain[2:]):
            self.after.setdefault(x, set()).add(y)
        self.bolt_class[bolt] = bolt
        for o in chain[1:]:
            if types[o] == "BAR":
                for b in self.on.get(o, ()):
                    self.bolt_class[self.cls(b)] = self.cls(bolt)
            self.on.setdefault(o, []).append(bolt)


def _attempt(n, rng, p_cube_anchor, p_extra_bar, p_ring, p_rnut):
    g = _Growth(rng)
    types, height = g.types, g.height
    for i in range(n):
        bolt = g.new("BOLT")
        capacity = rng.choice(BOLT_CAPACITY)
        bars = sorted((o for o, t in types.items() if t == "BAR" and g.free[o]), key=name_key)
        cubes = sorted((o for o, t in types.items() if t == "CUBE" and g.free[o]), key=name_key)
        misc: list[str] = []
        nut = None
        if i > 0:
            if not bars and not cubes:
                return None
            if cubes and (not bars or rng.random() < p_cube_anchor):
                nut = rng.choice(cubes)
            else:
                misc.append(rng.choice(bars))
        # the direction: +1 means heights rise along the chain (bolt from below, side b)
        direction = rng.choice((1, -1))
        if nut is not None and misc:
            direction = 1 if height[misc[0]] < height[nut] else -1
        # further bars already present, if they fit the order and the bolt's length
        for b in bars:
            if len(misc) >= capacity or b in misc or rng.random() >= p_extra_bar:
                continue
            if nut is not None and direction * (height[b] - height[nut]) >= 0:
                continue
            trial = sorted(misc + [b], key=lambda o: direction * height[o])
            if not g.consistent(trial + ([nut] if nut is not None else [])):
                continue
            if not g.parallel_ok(misc + [b], nut):
                continue
            misc.append(b)
        # new miscellaneous objects up to the bolt's length
        for _ in range(rng.randint(0, capacity - len(misc))):
            o = g.new("RING" if rng.random() < p_ring else "BAR")
            if nut is not None:
                height[o] = height[nut] - direction * rng.uniform(0.05, 3.0)
            elif misc:
                ref = [height[m] for m in misc]
                height[o] = rng.uniform(min(ref) - 3.0, max(ref) + 3.0)
            else:
                height[o] = rng.uniform(-10.0, 10.0)
            misc.append(o)
        if nut is None:
            nut = g.new("RNUT" if rng.random() < p_rnut else "CUBE")
            along = [direction * height[m] for m in misc]
            base = max(along) if along else rng.uniform(-10.0, 10.0)
            height[nut] = direction * (base + rng.uniform(0.05, 1.0))
        g.attach(bolt, misc, nut, direction)
    return Assembly(g.types, g.holes, g.chains, g.slots)
