"""Laying an assembly out in the image plane from its plan.

Thesis 3.3.1: the objects on a bolt lie on a line (the bolt axis) in chain order; a bar
lies perpendicular to its bolts with its holes equally spaced on its principal axis, the
side flag ``a``/``b`` telling from which side of that axis a bolt comes; a cube has four
threaded holes on its four sides, so bolts in neighbouring holes enclose 90 degrees and
bolts in opposite holes 180 degrees (4.2.2). :func:`layout_assembly` propagates poses from
the first bolt through the shared objects (a breadth-first walk over the bolt/object
incidence graph) and refuses, with a reason, a plan whose constraints contradict each
other in the plane or whose parts would overlap.

The input is an :class:`AssemblySpec` -- objects and per-bolt chains -- which
:func:`spec_from_plan` builds from a parsed plan.

:func:`layout_drawing` is what the renderer uses: the flat layout where the plan lies flat,
else the plan's 3-D layout seen from above (:mod:`baufix_kb.scene3d.project`).

Examples
--------
>>> spec = AssemblySpec(
...     parts={"BOLT1": PartSpec("BOLT1", "BOLT", "red"), "BAR1": PartSpec("BAR1", "BAR", holes=3),
...            "CUBE1": PartSpec("CUBE1", "CUBE", "yellow")},
...     chains={"BOLT1": [ChainLink("BAR1", 0, "a"), ChainLink("CUBE1", 0)]})
>>> [p.name for p in layout_assembly(spec)]
['BOLT1', 'BAR1', 'CUBE1']
"""
from __future__ import annotations

from collections import deque

import cv2
import numpy as np

from . import parts as P
from .specs import (AssemblySpec, ChainLink, LayoutError, PartSpec, Placed,  # noqa: F401 (re-exported)
                    check_spec as _check_spec, fill_slots as _fill_slots)


def _e1(e2):
    return np.array([e2[1], -e2[0]])


def _rot90(v, k):
    v = np.asarray(v, float)
    for _ in range(k % 4):
        v = np.array([-v[1], v[0]])
    return v


_CUBE_NORMALS = [(0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)]


def _cube_normal(e2, slot):
    n = _CUBE_NORMALS[slot % 4]
    return n[0] * _e1(e2) + n[1] * np.asarray(e2)


def _hole_x(holes, k):
    return (k - (holes - 1) / 2) * P.BAR_PITCH


def spec_from_plan(plan, colours=None) -> AssemblySpec:
    """Build an :class:`AssemblySpec` from a parsed plan (``baufix_kb.plans.Plan``)."""
    from .plan_adapter import spec_from_plan as adapt
    return adapt(plan, colours)


def layout_assembly(spec: AssemblySpec, file=None, check_overlap: bool = True) -> list:
    """Place every part of ``spec`` in a common frame (mm).

    Returns
    -------
    list of :class:`Placed`, in drawing order (bolts first: their shafts run under the
    objects they carry).

    Raises
    ------
    LayoutError
        If the chains contradict each other in the plane (a shared object would have to be
        in two places) or parts would overlap.
    """
    _check_spec(spec, file)
    slots = _fill_slots(spec)
    offsets, lengths = _offsets_and_lengths(spec)
    poses = _Poses(spec, slots, offsets)
    poses.propagate(file)
    out = _placed_parts(spec, slots, lengths, poses)
    loose = [n for n in spec.parts if n not in poses.obj_pose and n not in poses.bolt_pose]
    if loose:
        raise LayoutError(f"{', '.join(loose)} not on any bolt", file=file)
    if check_overlap:
        _check_overlap(out, spec, file)
    return out


def _offsets_and_lengths(spec: AssemblySpec):
    """Where each object sits along its bolt (mm from the head), and each bolt's length."""
    offsets = {}
    lengths = {}
    for bolt, chain in spec.chains.items():
        s = P.BOLT_NECK
        carried = 0.0
        for i, link in enumerate(chain):
            kind = spec.parts[link.obj].kind
            offsets[(bolt, link.obj)] = s
            if kind == "CUBE" and i == len(chain) - 1:
                break
            s += P.AXIAL_EXTENT[kind]
            carried += P.AXIAL_EXTENT[kind]
        nut = spec.parts[chain[-1].obj].kind if chain else None
        lengths[bolt] = P.bolt_length_for(carried, nut)

    return offsets, lengths


class _Poses:
    """Poses of bolts (origin, direction) and objects (origin, e2), propagated breadth-first
    from the first bolt over the bolt/object incidence graph."""

    def __init__(self, spec: AssemblySpec, slots: dict, offsets: dict):
        self.spec, self.slots, self.offsets = spec, slots, offsets
        self.bolt_pose: dict = {}
        self.obj_pose: dict = {}
        self.placed_from: dict = {}

    def obj_from_bolt(self, bolt, obj):
        spec, offsets, slots = self.spec, self.offsets, self.slots
        o, d = self.bolt_pose[bolt]
        kind = spec.parts[obj].kind
        s = offsets[(bolt, obj)]
        slot, side = slots[(bolt, obj)]
        if kind == "BAR":
            e2 = d if side == "a" else -d
            hole = o + (s + P.BAR_WIDTH / 2) * d
            return hole - _hole_x(spec.parts[obj].holes or 5, slot) * _e1(e2), e2
        if kind == "CUBE":
            centre = o + (s + P.CUBE_SIZE / 2) * d
            for k in range(4):
                e2 = _rot90(d, k)
                if np.allclose(_cube_normal(e2, slot), -d, atol=1e-6):
                    return centre, e2
            raise AssertionError("no cube orientation")  # pragma: no cover
        ext = P.AXIAL_EXTENT[kind]
        return o + (s + ext / 2) * d, d.copy()

    def bolt_from_obj(self, obj, bolt):
        spec, offsets, slots = self.spec, self.offsets, self.slots
        origin, e2 = self.obj_pose[obj]
        kind = spec.parts[obj].kind
        s = offsets[(bolt, obj)]
        slot, side = slots[(bolt, obj)]
        if kind == "BAR":
            d = e2 if side == "a" else -e2
            hole = origin + _hole_x(spec.parts[obj].holes or 5, slot) * _e1(e2)
            return hole - (s + P.BAR_WIDTH / 2) * d, d
        if kind == "CUBE":
            d = -_cube_normal(e2, slot)
            return origin - (s + P.CUBE_SIZE / 2) * d, d
        ext = P.AXIAL_EXTENT[kind]
        return origin - (s + ext / 2) * e2, e2.copy()

    @staticmethod
    def same(a, b):
        return np.linalg.norm(a[0] - b[0]) < 0.5 and float(np.dot(a[1], b[1])) > 0.999


    def propagate(self, file=None) -> None:
        """Every pose from the first bolt's; a contradiction is a :class:`LayoutError`."""
        spec, bolt_pose, obj_pose, placed_from = self.spec, self.bolt_pose, self.obj_pose, self.placed_from
        obj_from_bolt, bolt_from_obj, same = self.obj_from_bolt, self.bolt_from_obj, self.same
        bolts_on = {}
        for bolt, chain in spec.chains.items():
            for link in chain:
                bolts_on.setdefault(link.obj, []).append(bolt)

        for start in spec.chains:
            if start in bolt_pose:
                continue
            if bolt_pose:   # a second, unconnected group: put it beside the first
                raise LayoutError(f"{start} is not connected to {next(iter(bolt_pose))}: "
                                  "a plan describes one assembly", file=file)
            bolt_pose[start] = (np.zeros(2), np.array([0.0, 1.0]))
            queue = deque([start])
            while queue:
                bolt = queue.popleft()
                for link in spec.chains[bolt]:
                    pose = obj_from_bolt(bolt, link.obj)
                    if link.obj in obj_pose:
                        if not same(obj_pose[link.obj], pose):
                            raise LayoutError(
                                f"cannot be laid out in the plane: {link.obj} would have to be in "
                                f"two places (from {placed_from[link.obj]} and from {bolt})",
                                file=file)
                        continue
                    obj_pose[link.obj] = pose
                    placed_from[link.obj] = bolt
                    for other in bolts_on[link.obj]:
                        if other == bolt:
                            continue
                        bpose = bolt_from_obj(link.obj, other)
                        if other in bolt_pose:
                            if not same(bolt_pose[other], bpose):
                                raise LayoutError(
                                    f"cannot be laid out in the plane: {other} would have to lie on "
                                    f"two different axes (through {link.obj} and through "
                                    f"{placed_from.get(link.obj)})", file=file)
                            continue
                        bolt_pose[other] = bpose
                        queue.append(other)


def _placed_parts(spec: AssemblySpec, slots: dict, lengths: dict, poses: "_Poses") -> list:
    """The :class:`Placed` parts in drawing order: bolts, then objects by kind."""
    bolt_pose, obj_pose, placed_from = poses.bolt_pose, poses.obj_pose, poses.placed_from
    used_holes: dict = {}
    for (bolt, obj), (slot, _side) in slots.items():
        used_holes.setdefault(obj, set()).add(slot)
    out = []
    for bolt in spec.chains:
        p = spec.parts[bolt]
        o, d = bolt_pose[bolt]
        out.append(Placed(bolt, "BOLT", p.colour or "red", P.bolt_shape(lengths[bolt]), o, d,
                          chain=[link.obj for link in spec.chains[bolt]]))
    order = {"BAR": 0, "SOCKET": 1, "RING": 2, "FELLY": 3, "RNUT": 4, "CUBE": 5}
    names = sorted(obj_pose, key=lambda n: (order[spec.parts[n].kind], list(spec.parts).index(n)))
    for name in names:
        p = spec.parts[name]
        holes = (p.holes or 5) if p.kind == "BAR" else None
        shape = P.make_shape(p.kind, holes=holes, used=used_holes.get(name, ()))
        colour = p.colour or P.KIND_COLOURS[p.kind][0]
        origin, e2 = obj_pose[name]
        out.append(Placed(name, p.kind, colour, shape, origin, e2, holes=holes,
                          bolt=placed_from[name]))
    return out


def _check_overlap(placed, spec, file):
    """Refuse parts that would overlap although they are not mated."""
    mated = set()
    for bolt, chain in spec.chains.items():
        names = [bolt] + [link.obj for link in chain]
        for a in names[1:]:
            mated.add(frozenset((bolt, a)))
        for a, b in zip(names[1:], names[2:]):
            mated.add(frozenset((a, b)))
    on = {}
    for bolt, chain in spec.chains.items():
        for link in chain:
            on.setdefault(link.obj, []).append(bolt)
    for bolts in on.values():     # bolts meeting in one object may touch inside it
        for a in bolts:
            for b in bolts:
                mated.add(frozenset((a, b)))
    scale = 2.0
    allpts = np.concatenate([q for p in placed for q in p.polygons()])
    lo = allpts.min(axis=0) - 5
    size = np.ceil((allpts.max(axis=0) - lo + 5) * scale).astype(int)
    masks = []
    for p in placed:
        m = np.zeros((size[1], size[0]), np.uint8)
        for q in p.polygons():
            cv2.fillPoly(m, [np.round((q - lo) * scale * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        masks.append(m.astype(bool))
    for i in range(len(placed)):
        for j in range(i + 1, len(placed)):
            a, b = placed[i], placed[j]
            if frozenset((a.name, b.name)) in mated:
                continue
            inter = np.count_nonzero(masks[i] & masks[j])
            small = min(masks[i].sum(), masks[j].sum())
            if inter > 0.08 * small:
                raise LayoutError(f"cannot be laid out in the plane: {a.name} and {b.name} "
                                  "would overlap", file=file)


#: how deep parts of a 3-D layout drawn flat may interpenetrate (mm): a cube beside a bolt
#: head in the neighbouring bar hole overlaps it by 2 mm (13 + 9 > 20), as in the reference
#: photographs; the flat layout likewise lets unmated parts overlap by 8 % of their area
DRAWING_TOLERANCE_MM = 2.5


def layout_drawing(spec: AssemblySpec, file=None) -> tuple:
    """Placed parts to draw a plan: ``(placed, how)``, ``how`` being ``"plane"`` (the flat
    layout of :func:`layout_assembly`) or ``"3d"`` (the 3-D layout resting on the table,
    seen from above, where the flat one refuses the plan; parts may interpenetrate by
    :data:`DRAWING_TOLERANCE_MM`).

    Raises
    ------
    LayoutError
        If the plan can be laid out neither in the plane nor in 3-D; the message names the
        part.
    """
    try:
        return layout_assembly(spec, file=file), "plane"
    except LayoutError as flat:
        if "cannot be laid out in the plane" not in flat.message:
            raise
        from baufix_kb.scene3d.layout3d import Layout3DError
        from baufix_kb.scene3d.project import placed_from_3d
        try:
            try:       # with the flat drawing's neck (4 mm of thread under the head) ...
                return placed_from_3d(spec, file=file, tolerance_mm=DRAWING_TOLERANCE_MM), "3d"
            except Layout3DError:       # ... or, where that does not fit, without
                return placed_from_3d(spec, file=file, neck=0.0,
                                      tolerance_mm=DRAWING_TOLERANCE_MM), "3d"
        except Layout3DError as exc:
            why = flat.message.split("cannot be laid out in the plane: ", 1)[-1]
            raise LayoutError(f"{exc.message} (flat: {why})", file=file) from None
