"""From a parsed plan (:mod:`baufix_kb.plans`) to the :class:`~.layout.AssemblySpec` the
layout works on: the objects with kind, colour and holes, and per bolt its chain with the
hole (0-based) and bar side used.

Examples
--------
>>> spec = spec_from_text("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 "
...                       "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")
>>> [(l.obj, l.slot, l.side) for l in spec.chains["BOLT1"]]
[('BAR1', 0, 'a'), ('CUBE1', 0, None)]
>>> spec.chains["BOLT2"][0].slot
2
"""
from __future__ import annotations

from baufix_kb.plans import format_plan, parse_plan, read_plan

from .specs import AssemblySpec, ChainLink, PartSpec


def spec_from_plan(plan, colours=None) -> AssemblySpec:
    """The :class:`AssemblySpec` of ``plan``; ``colours`` ({name: colour}) overrides."""
    colours = colours or {}
    parts = {}
    for o in plan.objects():
        if o.name in parts:
            continue
        parts[o.name] = PartSpec(o.name, o.kind, colours.get(o.name, o.known_color),
                                 o.holes if o.kind == "BAR" else None)
    chains = {}
    for bolt, chain in plan.chains().items():
        chains[bolt] = [ChainLink(o.name, hole - 1, o.slots[hole - 1].side) for o, hole in chain]
    return AssemblySpec(parts, chains, format_plan(plan))


def spec_from_text(text: str, file=None) -> AssemblySpec:
    """Parse plan text and build its spec."""
    return spec_from_plan(parse_plan(text, file=file))


def spec_from_file(path) -> AssemblySpec:
    """Read a plan file and build its spec (the file name goes into error messages)."""
    return spec_from_plan(read_plan(path))
