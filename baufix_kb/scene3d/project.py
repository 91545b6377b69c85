"""A 3-D layout seen from above, as the flat renderer's placed parts.

:func:`placed_from_3d` lays a plan out in 3-D (:func:`.layout3d.layout_plan_3d`, resting on
the table), projects it orthographically onto the table plane and returns the parts as
:class:`baufix_kb.vision.layout.Placed`, so that ``ernest render`` can draw plans that do
not lie flat. Visibility is resolved per pixel (:data:`PX_PER_MM`): the upward-facing
triangles of all parts are painted from the lowest to the highest, so every pixel shows the
part whose surface is highest there. Each part's polygons are the outlines of the region it
shows (one polygon per piece), its insets the holes in that region through which the table
shows (drawn dark, like the free holes of the flat drawing); where another part shows
through a hole, that part is drawn after it. Feature points are the projected 3-D
features: a bolt's ``head``, ``tip`` and ``axis`` (head top to tip), a bar's ``holes`` and
``axis`` (end to end), a cube's ``holes`` (slots 1-4), ``centre`` and ``axis``, the
``hole`` and ``axis`` of the others. A part's ``e2`` is its projected axis (a bolt's from
head to tip), so the truth's bolt ``direction`` is the projected one.

Examples
--------
>>> placed = placed_from_3d("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexNut) BOLT2 "
...                         "CUBE1 (BOLT1) (BOLT2) () ()")
>>> sorted(p.name for p in placed)
['BOLT1', 'BOLT2', 'CUBE1']
>>> all(p.polygons() for p in placed)
True
"""
from __future__ import annotations

import cv2
import numpy as np

from .layout3d import geometry_of, layout_plan_3d, to_spec
from . import meshes as M

PX_PER_MM = 4.0


def _proj(v):
    return np.asarray(v, float)[..., :2]


def _visible_ids(parts, lo, size, s):
    """The id image (0 = table, k + 1 = part k) of the parts seen from above."""
    tris, owner, zkey = [], [], []
    for k, p in enumerate(parts):
        v = p.world_vertices()
        t = v[np.asarray(p.mesh.faces)]
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        up = n[:, 2] > 1e-9
        t = t[up]
        tris.append(t)
        owner.append(np.full(len(t), k + 1, np.int32))
        zkey.append(t[:, :, 2].mean(axis=1))
    tris, owner, zkey = np.concatenate(tris), np.concatenate(owner), np.concatenate(zkey)
    order = np.argsort(zkey, kind="stable")
    pix = np.round((_proj(tris[order]) - lo) * s * 16).astype(np.int32)
    img = np.zeros((size[1], size[0]), np.uint16)
    for tri, k in zip(pix, owner[order]):
        cv2.fillConvexPoly(img, tri, int(k), cv2.LINE_8, 4)
    return img


def _full_mask(part, lo, size, s):
    img = np.zeros((size[1], size[0]), np.uint8)
    t = part.world_vertices()[np.asarray(part.mesh.faces)]
    for tri in np.round((_proj(t) - lo) * s * 16).astype(np.int32):
        cv2.fillConvexPoly(img, tri, 1, cv2.LINE_8, 4)
    return img


def _contours(mask, lo, s):
    """Outer outlines and holes of a binary mask, in mm."""
    cs, hier = cv2.findContours(mask.astype(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    outer, holes = [], []
    if hier is None:
        return outer, holes
    for c, h in zip(cs, hier[0]):
        if cv2.contourArea(c) < 2.0:
            continue
        c = cv2.approxPolyDP(c, 0.6, True).reshape(-1, 2).astype(float)
        if len(c) < 3:
            continue
        pts = (c + 0.5) / s + lo
        (holes if h[3] >= 0 else outer).append((pts, c))
    return outer, holes


def _features(part):
    """The flat renderer's feature points of a 3-D part, projected (mm)."""
    g = geometry_of(part)
    R, t = part.pose[:3, :3], part.pose[:3, 3]
    w = lambda q: tuple(map(float, _proj(R @ np.asarray(q, float) + t)))
    f = {k: p for k, (p, a) in g.features.items()}
    x = np.array([1.0, 0.0, 0.0])
    if part.label == "BOLT":
        bearing = f["bearing"]
        top = bearing - np.array([0.0, 0.0, M.HEAD_HEIGHT])
        return {"head": w(f["head"]), "tip": w(f["tip"]), "axis": [w(top), w(f["tip"])]}
    if part.label == "BAR":
        n = part.info["holes"]
        half = n * M.BAR_PITCH / 2
        return {"holes": [w(f[f"hole{k}"]) for k in range(n)], "axis": [w(-half * x), w(half * x)]}
    if part.label == "CUBE":
        h = M.CUBE_SIZE / 2
        return {"holes": [w(f[f"hole{k}"]) for k in range(4)], "centre": w(f["centre"]),
                "axis": [w(-h * x), w(h * x)]}
    half = float(np.ptp(np.asarray(part.mesh.vertices)[:, 0])) / 2
    return {"hole": w(f["hole"]), "axis": [w(-half * x), w(half * x)]}


def placed_from_3d(plan, file=None, neck: float | None = None, tolerance_mm: float = 0.0):
    """The parts of a plan's 3-D layout seen from above, as
    :class:`~baufix_kb.vision.layout.Placed` (mm, table coordinates), in drawing order.

    Raises :class:`~.layout3d.Layout3DError` if the plan cannot be built in 3-D.
    """
    from baufix_kb.vision import parts as P
    from baufix_kb.vision.specs import Placed

    spec = to_spec(plan, file=file)
    parts = layout_plan_3d(spec, neck=P.BOLT_NECK if neck is None else neck, file=file,
                           tolerance_mm=tolerance_mm)
    shapes, after, hidden = _silhouettes(parts)
    first_bolt = {}
    for bolt, chain in spec.chains.items():
        for link in chain:
            first_bolt.setdefault(link.obj, bolt)
    out = []
    for k in _drawing_order(parts, hidden, after):
        p = parts[k]
        shape, origin, e2 = _local_shape(p, *shapes[k], P.Shape)
        out.append(Placed(p.name, p.label, p.color, shape, origin, e2, holes=p.info.get("holes"),
                          bolt=first_bolt.get(p.name), chain=list(p.info.get("chain", []))))
    return out


def _silhouettes(parts):
    """Each part's outline seen from above (mm): ``shapes[k] = (polygons, insets)``, the
    parts seen through each part's holes (``after``), and which parts are hidden."""
    s = PX_PER_MM
    allv = np.concatenate([p.world_vertices() for p in parts])
    lo = _proj(allv).min(axis=0) - 2.0
    size = (np.ceil((_proj(allv).max(axis=0) + 2.0 - lo) * s)).astype(int) + 1
    ids = _visible_ids(parts, lo, size, s)
    shapes, after, hidden = {}, {}, []
    for k, p in enumerate(parts):
        mine = ids == k + 1
        outer, holes = _contours(mine, lo, s)
        hidden.append(not outer)
        if not outer:              # hidden (or a sliver): its full outline, drawn first
            mine = _full_mask(p, lo, size, s).astype(bool)
            outer, holes = _contours(mine, lo, s)
        if not outer:              # seen edge on: the hull of its vertices
            outer, holes = [(_hull(_proj(p.world_vertices())), None)], []
        insets = []
        for pts, c in holes:
            m = np.zeros_like(ids, np.uint8)
            cv2.fillPoly(m, [np.round(c).astype(np.int32)], 1)
            inside = np.unique(ids[m.astype(bool) & ~mine])
            for j in inside:
                if j and j != k + 1:
                    after.setdefault(k, set()).add(int(j) - 1)
            if (ids[m.astype(bool) & ~mine] == 0).any():
                insets.append(pts)
        shapes[k] = ([q for q, _ in outer], insets)
    return shapes, after, hidden


def _hull(v):
    """The convex hull of 2-D points, or a 1 mm square at their centre if they are degenerate."""
    from scipy.spatial import ConvexHull, QhullError
    try:
        return v[ConvexHull(v).vertices]
    except QhullError:
        c = v.mean(axis=0)
        return c + np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])


def _drawing_order(parts, hidden, after):
    """Low parts first, but a part seen through another's hole after it."""
    top = [float(p.world_vertices()[:, 2].max()) for p in parts]
    rank = sorted(range(len(parts)), key=lambda k: (not hidden[k], top[k], k))
    order, done = [], set()

    def visit(k, stack=()):
        if k in done or k in stack:
            return
        for j, js in after.items():      # parts whose holes show k must come first
            if k in js:
                visit(j, stack + (k,))
        done.add(k)
        order.append(k)
    for k in rank:
        visit(k)
    return order


def _local_shape(p, polys, insets, Shape):
    """A part's outline and features in its local frame (its axis seen from above):
    ``(shape, origin, e2)``."""
    e2 = _proj(p.pose[:3, 2])
    e2 = e2 / np.linalg.norm(e2) if np.linalg.norm(e2) > 1e-6 else np.array([0.0, 1.0])
    origin = _proj(p.center())
    e1 = np.array([e2[1], -e2[0]])

    def to_local(q):
        q = np.asarray(q) - origin
        return np.stack([q @ e1, q @ e2], axis=-1)
    local_feats = {}
    for name, v in _features(p).items():
        if isinstance(v, list):
            local_feats[name] = [tuple(map(float, to_local(np.array(q)))) for q in v]
        else:
            local_feats[name] = tuple(map(float, to_local(np.array(v))))
    length = (p.info["length_mm"] + M.HEAD_HEIGHT if p.label == "BOLT"
              else float(np.ptp(np.asarray(p.mesh.vertices)[:, 0])))
    shape = Shape(p.label, [to_local(q) for q in polys], [to_local(q) for q in insets],
                  local_feats, length)
    return shape, origin, e2
