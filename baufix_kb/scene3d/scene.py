"""Scenes on a table: several assemblies and loose parts, placed at random without
interpenetration, and the check for it.

:func:`build_scene` lays out every plan in 3-D (:func:`.layout3d.layout_plan_3d`, resting
pose), turns each assembly and each loose part about the vertical by a random angle and
drops it at a random place of the table (``extent_mm``), drawing again while it would
interpenetrate what is already there. Loose bars lie flat; other loose parts rest on the
face of their convex hull that gives the lowest centre of mass. Everything comes from one
``numpy.random.Generator`` seeded with ``seed``.

:func:`interpenetrations` is the check: every pair of parts whose boxes meet is tested with
the sampled-surface test of :mod:`.collide` (no exclusions: holes are wider than shafts,
so a bolt in its hole does not count; parts that only touch do not count either), and
every part against the table (``z < 0``).

Examples
--------
>>> s = build_scene(["ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()"], loose=2, seed=3)
>>> [(p.id, p.name, p.assembly) for p in s.parts]
[(1, 'BOLT1', 0), (2, 'CUBE1', 0), (3, 'RING-loose-1', None), (4, 'BAR-loose-2', None)]
>>> interpenetrations(s)
[]
"""
from __future__ import annotations

import numpy as np

from ernest.errors import InputError, UsageError

from . import meshes as M
from .collide import INSET, penetration, winding_number
from .layout3d import (DEFAULT_COLOURS, _part3d, geometry_of, layout_plan_3d, move, rest_pose,
                       to_spec)
from .model import Part3D, Scene3D

__all__ = ["build_scene", "interpenetrations", "loose_part", "KIT_COLOURS"]

#: the kit's colours per kind
KIT_COLOURS = {
    "BOLT": ("red", "yellow", "blue", "green", "orange"),
    "CUBE": ("red", "yellow", "green", "blue"),
    "BAR": ("wood",), "RNUT": ("orange",), "RING": ("purple",), "FELLY": ("red",),
    "SOCKET": ("ivory",),
}
LOOSE_WEIGHTS = {"BOLT": 0.34, "CUBE": 0.2, "BAR": 0.14, "RNUT": 0.1, "RING": 0.08,
                 "FELLY": 0.07, "SOCKET": 0.07}
BOLT_LENGTHS = (20.0, 30.0, 40.0, 50.0, 60.0, 70.0)
TABLES = ("grey cloth", "light wood", "dark wood", "white laminate", "green felt")


def _rot_z(a):
    T = np.eye(4)
    c, s = np.cos(a), np.sin(a)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def loose_part(kind, rng, index, colour=None, holes=None, shaft=None, hex_head=None) -> Part3D:
    """One loose part resting on the table at the origin (its name ``KIND-loose-N``)."""
    if kind not in KIT_COLOURS:
        raise UsageError(f"unknown part kind {kind!r}; one of {', '.join(KIT_COLOURS)}")
    opts = KIT_COLOURS[kind]
    colour = colour or opts[int(rng.integers(len(opts)))]
    if kind == "BAR":
        holes = holes or int(rng.choice((3, 5, 7)))
    if kind == "BOLT":
        shaft = shaft or float(rng.choice(BOLT_LENGTHS))
        hex_head = bool(rng.random() < 0.3) if hex_head is None else hex_head
    g = M.part_geometry(kind, holes=holes if kind == "BAR" else None,
                        length=shaft if kind == "BOLT" else None, hex_head=bool(hex_head))
    info = dict(g.info)
    part = _part3d(0, f"{kind}-loose-{index}", kind, colour, g, np.eye(4), info)
    if kind == "BAR":       # flat, holes vertical
        T = np.eye(4)
        T[2, 3] = M.BAR_THICKNESS / 2
    else:
        T = rest_pose([part])
    move(part, T)
    return part


def _loose_items(loose, rng):
    if loose is None:
        return []
    if isinstance(loose, int):
        kinds = list(LOOSE_WEIGHTS)
        w = np.array([LOOSE_WEIGHTS[k] for k in kinds])
        return [dict(kind=kinds[int(rng.choice(len(kinds), p=w / w.sum()))]) for _ in range(loose)]
    if isinstance(loose, str):
        from baufix_kb.vision.render import parse_loose
        items = parse_loose(loose)
        if items and items[0] is None:
            return _loose_items(len(items), rng)
        return [dict(kind=i.kind, colour=i.colour, holes=i.holes, shaft=i.shaft) for i in items]
    out = []
    for it in loose:
        if isinstance(it, str):
            out.append(dict(kind=it))
        elif isinstance(it, dict):
            out.append(dict(it))
        else:      # a LooseItem of the flat renderer
            out.append(dict(kind=it.kind, colour=it.colour, holes=it.holes, shaft=it.shaft))
    return out


def _boxes(parts):
    out = []
    for p in parts:
        v = p.world_vertices()
        out.append((v.min(axis=0), v.max(axis=0)))
    return out


def _clash(new, placed, gap):
    """Whether the parts ``new`` interpenetrate (or come closer than ``gap`` in their
    boxes, if ``gap`` > 0) any of ``placed``."""
    nb = _boxes(new)
    lo = np.min([b[0] for b in nb], axis=0)
    hi = np.max([b[1] for b in nb], axis=0)
    for q, (qlo, qhi) in placed:
        if (qlo[:2] > hi[:2] + gap).any() or (lo[:2] > qhi[:2] + gap).any():
            continue
        for p, b in zip(new, nb):
            if (qlo[:2] > b[1][:2] + gap).any() or (b[0][:2] > qhi[:2] + gap).any():
                continue
            if gap > 0:
                return True
            if penetration(geometry_of(p), p.pose, geometry_of(q), q.pose, b, (qlo, qhi)) > 0:
                return True
    return False


def build_scene(specs, loose=None, seed: int = 0, extent_mm=(400.0, 300.0), *,
                gap_mm: float = 0.0, p_hex: float = 0.3, table: str | None = None,
                attempts: int = 200, tolerance_mm: float = 0.0) -> Scene3D:
    """Several assemblies and loose parts on a table.

    Parameters
    ----------
    specs : list
        Plans (text, parsed ``Plan`` or ``AssemblySpec``), one per assembly.
    loose : None, int, str or list
        Loose parts: a number of random ones, a ``--loose`` string of the flat renderer
        (``"2xBOLT:blue, BAR:7"``), or a list of kinds / dicts (``kind``, ``colour``,
        ``holes``, ``shaft``).
    seed : int
        Seed of the one random generator.
    extent_mm : (width, height)
        The part of the table (centred on the origin) the items go on.
    gap_mm : float
        Keep the boxes of different items at least this far apart (0: they may touch).
    p_hex : float
        Probability that a bolt has a hex head.
    tolerance_mm : float
        Passed to :func:`~.layout3d.layout_plan_3d` (within an assembly only).

    Raises
    ------
    Layout3DError
        If a plan cannot be built in 3-D.
    UsageError
        If the items do not fit on the table.
    """
    rng = np.random.default_rng(seed)
    groups, assemblies = _assembly_groups(specs, rng, p_hex, tolerance_mm)
    loose_groups, loose_info = _loose_groups(loose, rng)
    groups += loose_groups
    _place_on_table(groups, rng, float(extent_mm[0]), float(extent_mm[1]), attempts, gap_mm)
    parts = [p for g in groups for p in g]
    for i, p in enumerate(parts, 1):
        p.id = i
    table = table or TABLES[int(rng.integers(len(TABLES)))]
    return Scene3D(parts, assemblies, loose_info, table)


def _assembly_groups(specs, rng, p_hex, tolerance_mm):
    """Each plan laid out in 3-D, with random hex heads and kit colours where it leaves them open."""
    groups, assemblies = [], []
    for k, plan in enumerate(specs):
        spec = to_spec(plan, file=getattr(plan, "file", None) or f"plan {k + 1}")
        hexes = {n for n, p in spec.parts.items() if p.kind == "BOLT" and rng.random() < p_hex}
        parts = layout_plan_3d(spec, hex_heads=hexes, file=getattr(plan, "file", None),
                               tolerance_mm=tolerance_mm)
        for p in parts:
            p.assembly = k
            sp = spec.parts[p.name]
            if sp.colour is None:
                opts = KIT_COLOURS[p.label]
                p.color = opts[int(rng.integers(len(opts)))]
        groups.append(parts)
        assemblies.append({"index": k, "plan": spec.text, "parts": [p.name for p in parts]})
    return groups, assemblies


def _loose_groups(loose, rng):
    """The loose parts, one group each, and their entries in the scene's truth."""
    groups, info = [], []
    for i, item in enumerate(_loose_items(loose, rng), 1):
        part = loose_part(item["kind"], rng, i, item.get("colour"), item.get("holes"),
                          item.get("shaft"))
        groups.append([part])
        entry = {"name": part.name, "label": part.label, "color": part.color}
        if part.label == "BAR":
            entry["holes"] = part.info["holes"]
        if part.label == "BOLT":
            entry["length_mm"] = part.info["length_mm"]
            entry["hex_head"] = part.info["hex_head"]
        info.append(entry)
    return groups, info


def _place_on_table(groups, rng, w, h, attempts, gap_mm):
    """Turn and move every group to a free random place on the table, the largest first."""
    size = [float(np.ptp(np.concatenate([p.world_vertices()[:, :2] for p in g]), axis=0).max())
            for g in groups]
    placed = []
    for gi in sorted(range(len(groups)), key=lambda i: (-size[i], i)):
        g = groups[gi]
        for _ in range(attempts):
            T = _rot_z(rng.uniform(0, 2 * np.pi))
            pts = np.concatenate([p.world_vertices() for p in g]) @ T[:3, :3].T
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            if hi[0] - lo[0] > w or hi[1] - lo[1] > h:
                continue
            T[0, 3] = rng.uniform(-w / 2 - lo[0], w / 2 - hi[0])
            T[1, 3] = rng.uniform(-h / 2 - lo[1], h / 2 - hi[1])
            trial = [Part3D(p.id, p.name, p.label, p.color, p.mesh, T @ p.pose) for p in g]
            if not _clash(trial, placed, gap_mm):
                break
        else:
            raise UsageError(f"the scene does not fit on {w:g} x {h:g} mm of table: no room "
                             f"for {g[0].name if len(g) == 1 else 'assembly ' + str(g[0].assembly + 1)}")
        for p in g:
            move(p, T)
        placed.extend(zip(g, _boxes(g)))


def _inside_fn(part):
    g = geometry_of(part)
    if g is not None:
        return g.inside
    return lambda q: winding_number(part.mesh, q) > 0.5


class _Wrap:
    """A part's geometry for :func:`~.collide.penetration` (meshes made elsewhere too)."""

    def __init__(self, part):
        self.mesh = part.mesh
        self.inside = _inside_fn(part)


def interpenetrations(scene, table: bool = True, tol: float = 0.0) -> list:
    """Pairs of parts that interpenetrate: ``[(name_a, name_b, area_mm2)]`` sorted, where
    ``area_mm2`` is the surface area of the two parts (sampled) that lies inside the other
    (deeper than about ``tol`` mm); with ``table``, also ``(name, "TABLE", depth_mm)`` for
    parts below ``z = -INSET``. Names are plan names, so parts are ``id:name`` where two
    assemblies use one name."""
    parts = list(scene.parts if isinstance(scene, Scene3D) else scene)
    geo = [geometry_of(p) or _Wrap(p) for p in parts]
    boxes = _boxes(parts)
    names = [p.name for p in parts]
    dup = {n for n in names if names.count(n) > 1}
    names = [f"{p.id}:{p.name}" if p.name in dup else p.name for p in parts]
    out = []
    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            a = penetration(geo[i], parts[i].pose, geo[j], parts[j].pose, boxes[i], boxes[j], tol)
            if a > 0:
                out.append((names[i], names[j], round(a, 3)))
        if table and boxes[i][0][2] < -INSET:
            out.append((names[i], "TABLE", round(float(-boxes[i][0][2]), 3)))
    return sorted(out)
