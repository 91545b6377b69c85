"""The geometry of oblique views that a region reader may not give: what detection needs of
bolts, cubes and bars in a photograph (docs/vision.md, *Photographs*).

:func:`complete` fills in, for every region that lacks it,

- a bolt's ``head`` and ``tip``: the head at the wider end of the region's principal axis;
- a cube's ``hole_positions``: its four holes around the vertical, turned to the bolt next
  to it (every bolt of a cube enters by a face, so the cube is square to its bolts); with a
  camera they are projected from the table plane at the cube's centre height, so that
  angles are right under perspective; without one they are laid out in the image;
- with a camera, whether a bolt shows its whole shaft (``free_shaft``: a loose bolt, its
  visible length in millimetres);
- with a camera, a bar's ``bar_holes`` and ``hole_positions``: its length in millimetres
  on the table (the 20 mm pitch) and holes equally spaced in the world, projected.

Regions are changed in place; what a reader gave is kept (except bar holes, which a camera
measures better than a reader that assumes a top view).

Examples
--------
>>> data = {"regions": [
...   {"id": 1, "label": "BOLT", "center": [10, 0], "axis": [[0, 0], [20, 0]],
...    "features": {"head": [2, 0], "tip": [20, 0]}, "adjacent": [2]},
...   {"id": 2, "label": "CUBE", "center": [30, 0], "axis": [[20, 0], [40, 0]], "area": 400,
...    "adjacent": [1]}]}
>>> _ = complete(data)
>>> data["regions"][1]["features"]["hole_positions"]
[[40.0, 0.0], [30.0, 10.0], [20.0, 0.0], [30.0, -10.0]]
"""
from __future__ import annotations

import math

import numpy as np

from . import geometry as G
from . import viewcam

CUBE_HALF_MM = 13.0
BAR_PITCH_MM = 20.0
BAR_AXIS_Z_MM = 6.0          # between a bar on edge (8) and a flat one (4)
BAR_HOLES = (3, 5, 7)
BOLT_AXIS_Z_MM = 9.0         # a loose bolt's head rests on the table (Ø18)
#: a bolt whose visible length exceeds this shows its shaft (the shortest is 20 + 8 mm long;
#: an inserted one shows its 8 mm head and perhaps a tip beyond its nut)
FREE_SHAFT_MM = 21.0


def _feats(r) -> dict:
    f = r.get("features")
    if not isinstance(f, dict):
        f = r["features"] = {}
    return f


def _rot(d, k):
    a = k * math.pi / 2
    c, s = math.cos(a), math.sin(a)
    return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])


def bolt_ends(region) -> tuple[list, list]:
    """(head, tip) of a bolt region without them: the principal axis, the head at the end
    the polygon is wider (the head is wider than the shaft)."""
    a0, a1 = (np.asarray(p, float) for p in region["axis"])
    poly = np.asarray(region.get("polygon") or [], float).reshape(-1, 2)
    d = G.unit(a1 - a0)
    n = np.array([-d[1], d[0]])
    head, tip = a0, a1
    if len(poly) >= 3:
        t = (poly - a0) @ d
        s = poly @ n
        L = max(float(np.linalg.norm(a1 - a0)), 1e-6)
        near0, near1 = t < 0.3 * L, t > 0.7 * L
        w0 = float(np.ptp(s[near0])) if near0.sum() >= 2 else 0.0
        w1 = float(np.ptp(s[near1])) if near1.sum() >= 2 else 0.0
        if w1 > w0:
            head, tip = a1, a0
    return [round(float(v), 2) for v in head], [round(float(v), 2) for v in tip]


def visible_length_mm(head, tip, P) -> float:
    """How long the visible bolt is from its head to its tip, in millimetres on a plane
    at the height of a bolt lying on the table (the axis horizontal)."""
    A = viewcam.backproject(P, head, BOLT_AXIS_Z_MM)
    B = viewcam.backproject(P, tip, BOLT_AXIS_Z_MM)
    return float(np.linalg.norm(B - A))


def _bolt_direction(r) -> np.ndarray:
    line = G.bolt_line(r)
    return np.asarray(line.direction, float), np.asarray(line.origin, float)


def cube_holes(cube, bolt, P=None) -> list[list[float]]:
    """Image points of the cube's four holes around the vertical (cyclic order), square to
    ``bolt`` (a bolt region next to it; None: the cube's principal axis)."""
    c = G.center(cube)
    if bolt is not None:
        d, origin = _bolt_direction(bolt)
    else:
        a0, a1 = (np.asarray(p, float) for p in cube["axis"])
        d, origin = G.unit(a1 - a0), c - G.unit(a1 - a0)
    if P is not None:
        C = viewcam.backproject(P, c, CUBE_HALF_MM)
        A = viewcam.backproject(P, origin, CUBE_HALF_MM)
        B = viewcam.backproject(P, origin + 10 * d, CUBE_HALF_MM)
        dw = B - A
        dw[2] = 0.0
        if np.linalg.norm(dw) > 1e-9:
            dw /= np.linalg.norm(dw)
            pts = [C + CUBE_HALF_MM * np.array([*_rot(dw[:2], k), 0.0]) for k in range(4)]
            return [[round(float(x), 2) for x in q] for q in viewcam.project(P, pts)]
    half = 0.5 * G.size(cube)
    return [[round(float(x), 2) for x in c + half * _rot(d, k)] for k in range(4)]


def bar_holes_mm(bar, P) -> tuple[int, list[list[float]]]:
    """Hole count and image hole positions of a bar from its length on the table."""
    a0, a1 = (np.asarray(p, float) for p in bar["axis"])
    A = viewcam.backproject(P, a0, BAR_AXIS_Z_MM)
    B = viewcam.backproject(P, a1, BAR_AXIS_Z_MM)
    length = float(np.linalg.norm(B - A))
    n = min(BAR_HOLES, key=lambda k: (abs(k * BAR_PITCH_MM - length), k))
    mid, e = (A + B) / 2, (B - A) / max(length, 1e-9)
    pts = [mid + e * (k - (n - 1) / 2) * BAR_PITCH_MM for k in range(n)]
    return n, [[round(float(x), 2) for x in q] for q in viewcam.project(P, pts)]


def complete(data: dict, P=None) -> dict:
    """Fill in the geometry of oblique views (module docstring); returns ``data``."""
    regions = data.get("regions") or []
    measured = data.get("source") in ("truth", "photo truth")   # corrected input: keep its holes
    by_id = {str(r["id"]): r for r in regions}
    for r in regions:
        labels = {r["label"], *(a for a, _ in (r.get("alternatives") or []))}
        f = _feats(r)
        if "BOLT" in labels and (f.get("head") is None or f.get("tip") is None):
            head, tip = bolt_ends(r)
            f.setdefault("head", head)
            f.setdefault("tip", tip)
        if "BOLT" in labels and P is not None and not measured and f.get("free_shaft") is None:
            f["free_shaft"] = visible_length_mm(f["head"], f["tip"], P) >= FREE_SHAFT_MM
        if "BAR" in labels and P is not None and not measured:
            try:
                f["bar_holes"], f["hole_positions"] = bar_holes_mm(r, P)
            except (ValueError, np.linalg.LinAlgError, FloatingPointError):
                pass
    bolts = [r for r in regions if r["label"] == "BOLT"]
    for r in regions:
        f = _feats(r)
        if r["label"] != "CUBE" and "CUBE" not in {a for a, _ in (r.get("alternatives") or [])}:
            continue
        if f.get("hole_positions") and len(f["hole_positions"]) == 4:
            continue
        near = [by_id[str(q)] for q in (r.get("adjacent") or ()) if str(q) in by_id
                and by_id[str(q)]["label"] == "BOLT"]
        if not near and bolts:
            near = sorted(bolts, key=lambda b: float(np.linalg.norm(G.center(b) - G.center(r))))[:1]
        ref = min(near, key=lambda b: str(b["id"])) if near else None
        f["hole_positions"] = cube_holes(r, ref, P)
    return data
