"""What an assembly is made of and what a layout makes of it: the objects and the chains on
each bolt (:class:`AssemblySpec`), placed parts (:class:`Placed`), the checks of a spec.

Plain dataclasses shared by the plan adapter (:mod:`.plan_adapter`), the flat layout
(:mod:`.layout`) and the 3-D layout (:mod:`baufix_kb.scene3d.layout3d`), in a module of
their own so that none of those imports another to get them.

>>> spec = AssemblySpec({"BOLT1": PartSpec("BOLT1", "BOLT", "red"), "CUBE1": PartSpec("CUBE1", "CUBE")},
...                     {"BOLT1": [ChainLink("CUBE1", 0)]})
>>> spec.chains["BOLT1"][0].obj
'CUBE1'
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ernest.errors import InputError

from . import parts as P


@dataclass
class PartSpec:
    """One object of an assembly: ``kind`` in :data:`parts.KINDS`, optional colour and
    (bars) number of holes."""
    name: str
    kind: str
    colour: str | None = None
    holes: int | None = None


@dataclass
class ChainLink:
    """An object on a bolt, with the slot (0-based hole index) and bar side used."""
    obj: str
    slot: int | None = None
    side: str | None = None


@dataclass
class AssemblySpec:
    """Objects by name and, per bolt, the ordered objects on it (the bolt excluded)."""
    parts: dict
    chains: dict
    text: str = ""


class LayoutError(InputError):
    """A plan that cannot be laid out in the image plane."""


@dataclass
class Placed:
    """A part placed in the assembly frame (mm): local frame ``origin``, ``e2``."""
    name: str
    kind: str
    colour: str
    shape: P.Shape
    origin: np.ndarray
    e2: np.ndarray
    holes: int | None = None
    bolt: str | None = None          # for objects: the first bolt they were placed from
    chain: list = field(default_factory=list)   # for bolts: names on it, in order

    def points(self, local) -> np.ndarray:
        return P.transform(local, self.origin, self.e2)

    def polygons(self):
        return [self.points(p) for p in self.shape.polygons]

    def insets(self):
        return [self.points(p) for p in self.shape.insets]

    def features(self) -> dict:
        """Feature points in the assembly frame."""
        out = {}
        for k, v in self.shape.features.items():
            if isinstance(v, list):
                out[k] = [tuple(map(float, q)) for q in self.points(v)]
            else:
                out[k] = tuple(map(float, self.points([v])[0]))
        return out


def check_spec(spec: AssemblySpec, file=None):
    for name, p in spec.parts.items():
        if p.kind not in P.KINDS:
            raise LayoutError(f"{name}: unknown kind {p.kind!r}", file=file)
    if not spec.chains:
        raise LayoutError("assembly has no bolt", file=file)
    used: dict = {}
    for bolt, chain in spec.chains.items():
        if bolt not in spec.parts or spec.parts[bolt].kind != "BOLT":
            raise LayoutError(f"{bolt} carries objects but is not a bolt", file=file)
        seen = set()
        for link in chain:
            if link.obj not in spec.parts:
                raise LayoutError(f"{bolt} carries unknown object {link.obj}", file=file)
            kind = spec.parts[link.obj].kind
            if kind == "BOLT":
                raise LayoutError(f"{bolt} carries another bolt {link.obj}", file=file)
            if link.obj in seen:
                raise LayoutError(f"{bolt} goes through {link.obj} twice", file=file)
            seen.add(link.obj)
            if kind == "BAR":
                n = spec.parts[link.obj].holes or 5
                if link.slot is not None and not 0 <= link.slot < n:
                    raise LayoutError(f"{link.obj} has no hole {link.slot + 1}", file=file)
            if kind == "CUBE" and link.slot is not None and not 0 <= link.slot < 4:
                raise LayoutError(f"{link.obj} has no hole {link.slot + 1}", file=file)
            if link.slot is not None:
                key = (link.obj, link.slot)
                if key in used and used[key] != bolt:
                    raise LayoutError(f"{used[key]} and {bolt} both use hole {link.slot + 1} "
                                      f"of {link.obj}", file=file)
                used[key] = bolt
            else:
                users = [b for (o, _), b in used.items() if o == link.obj]
                if kind not in ("BAR", "CUBE") and users and users[0] != bolt:
                    raise LayoutError(f"{link.obj} has one hole but is on {users[0]} and "
                                      f"{bolt}", file=file)
                used[(link.obj, None)] = bolt


def fill_slots(spec: AssemblySpec) -> dict:
    """Slots and sides with defaults filled in: {(bolt, obj): (slot, side)}."""
    out, taken = {}, {}
    for bolt, chain in spec.chains.items():
        for link in chain:
            if link.slot is not None:
                taken.setdefault(link.obj, set()).add(link.slot)
    for bolt, chain in spec.chains.items():
        for link in chain:
            p = spec.parts[link.obj]
            slot, side = link.slot, link.side
            if p.kind in ("BAR", "CUBE") and slot is None:
                n = (p.holes or 5) if p.kind == "BAR" else 4
                order = range(n) if p.kind == "CUBE" else sorted(range(n),
                                                                  key=lambda k: abs(k - (n - 1) / 2))
                slot = next((k for k in order if k not in taken.setdefault(link.obj, set())), 0)
                taken[link.obj].add(slot)
            if p.kind == "BAR" and side is None:
                side = "a"
            out[(bolt, link.obj)] = (slot or 0, side)
    return out
