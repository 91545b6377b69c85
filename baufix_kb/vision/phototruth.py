"""Ground truth of a photograph as recogniser output: the "corrected input" of thesis 6.3
for camera images.

:func:`photo_truth_regions` turns a photo truth dict (format ``photoreal-baufix-truth``:
``../shared/photos/truth/*.json`` or what :func:`baufix_kb.photo.render_photo` returns)
and its instance mask into a ``regions.json`` dict: every visible part is a region with its
true label and colour (confidence 1, no alternatives); centre, area, principal axis and
polygon come from the part's visible pixels; a bolt's ``head`` and ``tip`` are the
projections of its axis ends, a bar's ``hole_positions`` its ``holes_px``, a cube's
``hole_positions`` the projections of its four holes around the vertical (cyclic order), a
ring's, rhomb-nut's, felly's or socket's ``hole`` the projection of its hole centre.
Adjacency: the masks touch (a dilation by ``radius`` pixels); clusters: the connected
components of the adjacency. So detection can be developed and measured independently of
segmentation.

Examples
--------
>>> import numpy as np
>>> mask = np.zeros((40, 60), np.uint8); mask[10:20, 5:30] = 1; mask[8:22, 30:44] = 2
>>> truth = {"image": {"width": 60, "height": 40}, "parts": [
...     {"id": 1, "label": "BOLT", "color": "red", "center_px": [17, 15], "tip_px": [29, 15],
...      "length_mm": 20},
...     {"id": 2, "label": "CUBE", "color": "yellow", "center_px": [37, 15]}]}
>>> r = photo_truth_regions(truth, mask)
>>> [(x["id"], x["label"], x["adjacent"]) for x in r["regions"]], r["clusters"]
([(1, 'BOLT', [2]), (2, 'CUBE', [1])], [[1, 2]])
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from ernest.errors import InputError

from .. import viewcam
from .segment import clusters

#: bolt head height (mm): the head point is the middle of the head (baufix_kb.scene3d.meshes)
HEAD_HEIGHT = 8.0
HEAD_RADIUS = 9.0
CUBE_HALF = 13.0
#: the cube's hole normals in its own frame (baufix_kb.scene3d.meshes.CUBE_NORMALS)
CUBE_NORMALS = np.array([[0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1]], float)
MIN_PIXELS = 12
#: a bolt is loose (carries nothing) when its shaft shows this much (:func:`shaft_visible`)
FREE_SHAFT = 0.8


def _r(v, nd=2):
    return [round(float(x), nd) for x in v]


def pixel_features(sel: np.ndarray) -> dict:
    """Centre, principal axis (its two ends), length, width, area and outline polygon of a
    boolean mask."""
    ys, xs = np.nonzero(sel)
    pts = np.stack([xs + 0.5, ys + 0.5], axis=1)
    c = pts.mean(axis=0)
    if len(pts) > 2:
        cov = np.cov((pts - c).T)
        w, v = np.linalg.eigh(cov)
        e = v[:, int(np.argmax(w))]
    else:
        e = np.array([1.0, 0.0])
    e = e if (e[0] > 1e-9 or (abs(e[0]) <= 1e-9 and e[1] > 0)) else -e
    n = np.array([-e[1], e[0]])
    t, s = (pts - c) @ e, (pts - c) @ n
    length = float(t.max() - t.min() + 1.0)
    width = float(s.max() - s.min() + 1.0)
    contours, _ = cv2.findContours(sel.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    big = max(contours, key=cv2.contourArea)
    poly = cv2.approxPolyDP(big, 1.0, True).reshape(-1, 2)
    return {"center": c, "axis": [c + e * t.min(), c + e * t.max()], "length": length,
            "width": width, "area": int(len(pts)), "polygon": poly}


def shaft_visible(sel: np.ndarray, head, tip, head_radius: float = 0.0) -> float | None:
    """The fraction of the shaft's outer part (40–95 % of the way from head to tip) that
    the piece of the bolt's visible pixels that holds its head covers, counting only points
    farther than ``head_radius`` pixels from the head (nearer ones the head itself may cover): a loose bolt shows its
    whole shaft, an inserted one at most the end sticking out of its nut. None when no
    point is that far (the bolt points at the camera, or is short)."""
    h, w = sel.shape
    head, tip = np.asarray(head, float), np.asarray(tip, float)
    # only the piece of the bolt that holds its head: a tip sticking out of a nut is not shaft
    n, lab = cv2.connectedComponents(sel.astype(np.uint8), connectivity=8)
    if n > 2:
        ys, xs = np.nonzero(lab)
        k = int(np.argmin((xs + 0.5 - head[0]) ** 2 + (ys + 0.5 - head[1]) ** 2))
        sel = lab == lab[ys[k], xs[k]]
    ts = np.linspace(0.4, 0.95, 23)
    pts = [q for q in head + (tip - head) * ts[:, None] if np.linalg.norm(q - head) > head_radius]
    if len(pts) < 4:
        return None
    hits = 0
    for x, y in pts:
        i, j = int(np.floor(x)), int(np.floor(y))
        win = sel[max(j - 1, 0):min(j + 2, h), max(i - 1, 0):min(i + 2, w)]
        hits += bool(win.size and win.any())
    return hits / len(pts)


def _P(truth):
    cam = truth.get("camera") or {}
    return np.asarray(cam["P_mm"], float) if "P_mm" in cam else None


def bolt_axis_mm(part, P):
    """(head point, tip point) of a bolt in world mm, from its pose or, without one, from its
    centre and the tip's pixel (the axis parallel to the table); None if not derivable."""
    L = float(part.get("length_mm") or 20.0)
    c = np.asarray(part.get("center_mm"), float) if part.get("center_mm") is not None else None
    if c is None:
        return None
    if part.get("pose") is not None:
        axis = np.asarray(part["pose"], float)[:3, 2]
    elif part.get("tip_px") is not None and P is not None:
        tip = viewcam.backproject(P, part["tip_px"], float(c[2]))
        d = tip - c
        if np.linalg.norm(d) < 1e-6:
            return None
        axis = d / np.linalg.norm(d)
    else:
        return None
    return c - axis * (L / 2), c + axis * ((L + HEAD_HEIGHT) / 2)


def cube_holes_mm(part, yaw=None):
    """World points of a cube's four holes around the vertical, in cyclic order (by their
    angle around ``z``): from its pose, else from ``yaw`` (radians) about its centre."""
    c = np.asarray(part["center_mm"], float)
    if part.get("pose") is not None:
        R = np.asarray(part["pose"], float)[:3, :3]
        normals = [R @ n for n in CUBE_NORMALS]
        normals = [n for n in normals if abs(n[2]) < 0.5]
    else:
        a = float(yaw or 0.0)
        normals = [np.array([math.cos(a + k * math.pi / 2), math.sin(a + k * math.pi / 2), 0.0])
                   for k in range(4)]
    normals.sort(key=lambda n: math.atan2(n[1], n[0]))
    return [c + CUBE_HALF * n for n in normals]


def _assembly_yaws(parts, P) -> dict:
    """Per assembly the horizontal direction (radians) of one of its bolts: cubes without a
    pose get their holes turned to it (every bolt of a cube enters by a face)."""
    out = {}
    for p in parts:
        if p.get("label") == "BOLT" and p.get("assembly") is not None and p["assembly"] not in out:
            ax = bolt_axis_mm(p, P)
            if ax is not None:
                d = ax[1] - ax[0]
                out[p["assembly"]] = math.atan2(d[1], d[0])
    return out


def adjacency(mask: np.ndarray, ids, radius: int = 2) -> list[tuple[int, int]]:
    """Pairs of part ids whose visible pixels come within ``radius`` pixels of each other."""
    keep = set(ids)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    pairs = set()
    for i in ids:
        grown = cv2.dilate((mask == i).astype(np.uint8), kernel).astype(bool)
        for j in np.unique(mask[grown]):
            j = int(j)
            if j != i and j in keep:
                pairs.add((min(i, j), max(i, j)))
    return sorted(pairs)


def photo_truth_regions(truth: dict, mask: np.ndarray, radius: int = 2,
                        min_pixels: int = MIN_PIXELS, geometry: str = "truth") -> dict:
    """The regions.json dict of a photo's ground truth and instance mask (module docstring).

    ``geometry="labels"`` keeps only what the mask shows besides the true labels and
    colours: no head, tip, holes or loose-bolt flag from the truth (a perfect classifier
    with the detector's own geometry, :func:`baufix_kb.photogeom.complete`, fills them in).

    Raises
    ------
    InputError
        If the mask does not have the truth's image size or the truth lacks parts.
    """
    try:
        w, h = int(truth["image"]["width"]), int(truth["image"]["height"])
        parts = list(truth["parts"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"not a photo truth dict: missing {exc}") from None
    if geometry not in ("truth", "labels"):
        raise InputError(f"geometry must be 'truth' or 'labels', not {geometry!r}")
    mask = np.asarray(mask)
    if mask.ndim == 3:
        mask = mask[..., 0]
    if mask.shape != (h, w):
        raise InputError(f"the mask is {mask.shape[1]}×{mask.shape[0]}, the truth says {w}×{h}")
    P = _P(truth)
    yaws = _assembly_yaws(parts, P)
    regions = []
    for p in sorted(parts, key=lambda q: int(q["id"])):
        pid = int(p["id"])
        sel = mask == pid
        if int(sel.sum()) < min_pixels:
            continue
        f = pixel_features(sel)
        feats = {"area": f["area"], "length": round(f["length"], 2), "width": round(f["width"], 2),
                 "elongation": round(f["length"] / max(f["width"], 1.0), 3)}
        if geometry != "labels":
            feats.update(_truth_geometry(p, sel, f, P, yaws))
        regions.append({
            "id": pid, "label": p["label"], "color": p.get("color"), "confidence": 1.0,
            "alternatives": [], "polygon": [[int(x), int(y)] for x, y in f["polygon"]],
            "center": _r(f["center"]), "area": f["area"], "axis": [_r(q) for q in f["axis"]],
            "features": feats, "truth_id": pid})
    ids = [r["id"] for r in regions]
    pairs = adjacency(mask, ids, radius)
    nb = {i: [] for i in ids}
    for a, b in pairs:
        nb[a].append(b)
        nb[b].append(a)
    groups = clusters(ids, pairs)
    cluster_of = {i: k for k, g in enumerate(groups) for i in g}
    for r in regions:
        r["adjacent"] = sorted(nb[r["id"]])
        r["cluster"] = cluster_of[r["id"]]
    return {"format": "ernest-baufix-regions", "version": 1, "image": {"width": w, "height": h},
            "source": "photo truth" if geometry != "labels" else "photo truth labels",
            "regions": regions, "clusters": groups,
            "adjacency": [list(p) for p in pairs]}


def _truth_geometry(p, sel, f, P, yaws) -> dict:
    """The features of one part the truth knows and a mask does not show: a bolt's head,
    tip and free shaft, a bar's holes, a cube's holes, the hole of a nut, ring or felly."""
    label = p["label"]
    fpx = p.get("features_px") or {}
    feats: dict = {}
    if label == "BOLT":
        ax = bolt_axis_mm(p, P) if P is not None else None
        if ax is not None:
            head, tip = viewcam.project(P, ax)
        else:
            head = np.asarray(fpx.get("head") or p.get("center_px") or f["center"], float)
            tip = np.asarray(p.get("tip_px") or f["axis"][1], float)
        feats["head"], feats["tip"] = _r(head), _r(tip)
        head_px = 0.0
        if ax is not None:
            head_px = (HEAD_RADIUS + HEAD_HEIGHT / 2) * viewcam.px_per_mm(P, head, float(ax[0][2]))
        seen = shaft_visible(sel, head, tip, head_px)
        feats["free_shaft"] = seen is not None and seen >= FREE_SHAFT
    elif label == "BAR":
        holes = p.get("holes_px") or []
        feats["bar_holes"] = int(p.get("holes") or len(holes) or 3)
        if holes:
            feats["hole_positions"] = [_r(q) for q in holes]
    elif label == "CUBE" and P is not None and p.get("center_mm") is not None:
        pts = cube_holes_mm(p, yaws.get(p.get("assembly")))
        feats["hole_positions"] = [_r(q) for q in viewcam.project(P, pts)]
    elif label in ("RNUT", "RING", "FELLY", "SOCKET"):
        hole = fpx.get("hole") or p.get("center_px")
        if hole is not None:
            feats["hole"] = _r(hole)
    return feats
