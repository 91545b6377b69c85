"""The geometry of oblique views that a region reader may not give: what detection needs of
bolts, cubes and bars in a photograph (docs/vision.md, *Photographs*).

:func:`complete` fills in, for every region that lacks it,

- a bolt's ``head`` and ``tip``: for a bolt touching a cube, towards the cube's centre
  (:func:`bolt_towards`; it enters the cube, so this holds in any view and pose); else with
  a camera, for a bolt touching a bar, square to the nearest bar on the table
  (:func:`bolt_across_bar`); else from its shape (:func:`bolt_ends`). With a camera, a
  bolt touching cubes and bars has these as candidates (:func:`axis_candidates`), and the
  cluster's analysis chooses among them (:func:`choose_axes`: the axes under which it
  explains most of the cluster);
- a cube's ``hole_positions``: its four holes around the vertical, turned to the bolt next
  to it (every bolt of a cube enters by a face, so the cube is square to its bolts); with a
  camera they are projected from the table plane at the cube's centre height, so that
  angles are right under perspective; without one they are laid out in the image;
- with a camera, whether a bolt shows its whole shaft (``free_shaft``: a loose bolt, its
  visible length in millimetres);
- with a camera, a bar's ``bar_holes`` and ``hole_positions``: its length in millimetres
  on the table (the 20 mm pitch) and holes equally spaced in the world, projected.

Regions are changed in place; what a reader gave is kept (except bar holes, which a camera
measures better than a reader that assumes a top view). A cube whose holes were turned to
a bolt names it in ``features.holes_from``.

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

from . import geometry as geo
from . import viewcam

CUBE_HALF_MM = 13.0
BAR_PITCH_MM = 20.0
BAR_AXIS_Z_MM = 6.0          # between a bar on edge (8) and a flat one (4)
BAR_EDGE_Z_MM = 8.0          # the axis of a bar standing on edge (16 mm wide)
BAR_HOLES = (3, 5, 7)
BOLT_AXIS_Z_MM = 9.0         # a loose bolt's head rests on the table (Ø18)
#: candidate bolt axes closer than this (degrees) are one (:func:`axis_candidates`)
AXIS_DISTINCT_DEG = 20.0
#: a bolt head's radius and half its height (mm)
HEAD_RADIUS_MM = 9.0
HEAD_HALF_MM = 4.0
#: a bolt may stand upright when an upright head explains its shape at most this much worse
#: than a lying one (:func:`upright_cost`)
UPRIGHT_COST = 0.02
#: at most this many analyses per cluster to choose bolt axes (:func:`choose_axes`)
MAX_AXIS_TRIALS = 24
#: a bolt whose visible length exceeds this shows its shaft (the shortest is 20 + 8 mm long;
#: an inserted one shows its 8 mm head and perhaps a tip beyond its nut)
FREE_SHAFT_MM = 21.0
#: without a camera, a bolt region at least this much longer (along its axis) than wide
#: shows its shaft (:func:`shaft_shows`)
FREE_SHAFT_RATIO = 1.3
#: with a camera, a region the photo segmenter calls CUBE (BOLT its alternative) smaller than
#: this (mm², :func:`relabel_by_size`) is a bolt head: measured on the tuning renders
#: and photographs, visible cubes 475-1508 mm² (5-95 %), bolts 70-700, and of CUBE-labelled
#: regions under 250 mm² 9 bolt heads, 2 cubes (mostly hidden), 11 spurious; 0 turns it off
CUBE_MIN_MM2 = 250.0
#: ... and one it calls FELLY (BOLT its alternative) smaller than this: a whole felly is an
#: annulus sector of about 420 mm² (radii 38-48 mm, 56°), a bolt head seen side-on 18 × 8 mm.
#: The crop classifier (partcrops) reads such heads as fellies; on the tuning renders the
#: FELLY regions under 250 mm² were 2 bolt heads and 1 spurious region, the fellies 667 and
#: 945 mm²; 0 turns it off
FELLY_MIN_MM2 = 250.0
#: ... and a region labelled BOLT larger than this (mm²), not lying free, less sure than
#: BOLT_MAX_CONF, is its first alternative if that is CUBE or FELLY (measured on the same
#: set: such regions 8 cubes and 4 fellies, 1 bolt); 0 turns it off
BOLT_MAX_MM2 = 600.0
BOLT_MAX_CONF = 0.65
#: with a camera, a region narrower than this (mm, the short side of its least-area
#: rectangle on the table at 10 mm) is a sliver of a shaded edge, not a part: the narrowest
#: part seen from any side is a ring edge-on (4 mm). Rings are exempt (measured on the tuning
#: and camera-fit renders, 84 images: under 3 mm 4 regions, all pieces of a part's edge, and
#: a whole ring at 3.3 mm); :func:`mark_sliver`; 0 turns it off
SLIVER_MM = 3.0
#: with a camera, BAR regions that are pieces of one bar are joined (:func:`join_bar_pieces`):
#: a piece lies within this many times the largest piece's width of its axis ...
JOIN_STRIP = 1.0
#: ... all pieces together no longer than this on the table (mm; the longest bar is 140) ...
JOIN_MAX_MM = 150.0
#: ... and what lies between them at most this long (mm), with at least this share of it
#: covered by a region of these labels (what can lie in front of a bar; not a cube: two bars
#: may end at a cube's faces, in line); 0 turns it off
JOIN_GAP_MM = 30.0
JOIN_COVERED = 0.7
#: ... and a piece that lies beside the others along the bar for more than this many times
#: the bar's width is a piece split lengthwise only if the two together are at most
#: JOIN_WIDEN times as wide as the bar (else a bar beside it: bars stacked on a bolt)
JOIN_OVERLAP = 0.3
JOIN_WIDEN = 1.2
JOIN_OCCLUDERS = ("BOLT", "RNUT", "RING", "BAR", "FELLY", "SOCKET")
#: an orange region is a bolt rather than a rhomb-nut when b0 + b1·(p(BOLT) − p(RNUT)) +
#: b2·ln(elongation) > 0 (:func:`bolt_or_nut`): a logistic regression on the photo
#: segmenter's orange regions read BOLT or RNUT with the other as an alternative, on the
#: camera-fit renders (seeds 9 600 000+ and 9 700 000+, 58 regions); argmax alone would be
#: b = (0, 1, 0)
ORANGE_RULE = (-0.338, 1.87, 0.608)
#: the ``source`` of regions made by the photo segmenter (:mod:`.vision.photoseg`)
PHOTO_SOURCE = "photo segmenter"


def _feats(r) -> dict:
    f = r.get("features")
    if not isinstance(f, dict):
        f = r["features"] = {}
    return f


def _rot(d, k):
    a = k * math.pi / 2
    c, s = math.cos(a), math.sin(a)
    return np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])


def _pixels(region) -> np.ndarray | None:
    """Pixel centres inside the region's polygon (None without a polygon)."""
    import cv2
    poly = np.asarray(region.get("polygon") or [], float).reshape(-1, 2)
    if len(poly) < 3:
        return None
    lo = np.floor(poly.min(axis=0)).astype(int)
    hi = np.ceil(poly.max(axis=0)).astype(int) + 1
    m = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    cv2.fillPoly(m, [np.round(poly - lo).astype(np.int32)], 1)
    ys, xs = np.nonzero(m)
    if len(xs) < 5:
        return None
    return np.stack([xs + lo[0] + 0.5, ys + lo[1] + 0.5], axis=1)


def _contact_side(pts, c, n, neighbours) -> float:
    """+1 / -1: on which side of the centre along ``n`` the region touches its neighbours
    (0 when it touches none)."""
    import cv2
    near = []
    for q in neighbours:
        poly = np.asarray(q.get("polygon") or [], np.float32).reshape(-1, 1, 2)
        if len(poly) < 3:
            continue
        for p in pts[:: max(1, len(pts) // 400)]:
            if cv2.pointPolygonTest(poly, (float(p[0]), float(p[1])), True) > -3.0:
                near.append(p)
    if not near:
        return 0.0
    return 1.0 if float(np.mean((np.asarray(near) - c) @ n)) >= 0 else -1.0


def bolt_ends(region, neighbours=()) -> tuple[list, list]:
    """(head, tip) of a bolt region without them, from its shape.

    A bolt lying free shows head and shaft, longer than wide and tapering (one end much
    wider than the other): the axis is the principal axis, the head at the wider end. A bolt in an assembly shows its head and perhaps a
    short neck, about as wide as long: the axis is across the principal axis, towards the
    side where it touches its ``neighbours`` (the objects on it; without any, the side the
    region's mass is skewed to, the neck), the head at the other side."""
    pts = _pixels(region)
    a0, a1 = (np.asarray(p, float) for p in region["axis"])
    if pts is None:
        return [round(float(v), 2) for v in a0], [round(float(v), 2) for v in a1]
    c = pts.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((pts - c).T))
    e, n = v[:, 1], v[:, 0]
    t, s = (pts - c) @ e, (pts - c) @ n
    length, width = float(np.ptp(t)) + 1, float(np.ptp(s)) + 1
    lo_end, hi_end = t < t.min() + 0.25 * length, t > t.max() - 0.25 * length
    w0, w1 = float(np.ptp(s[lo_end])) + 1, float(np.ptp(s[hi_end])) + 1
    if length >= 1.3 * width and max(w0, w1) >= 1.6 * min(w0, w1):
        head_end, tip = (c + e * t.min(), c + e * t.max()) if w0 >= w1 else (c + e * t.max(), c + e * t.min())
        d = geo.unit(tip - head_end)
        head = head_end + d * min(0.25 * width, 0.5 * float(np.linalg.norm(tip - head_end)))
    else:
        side = _contact_side(pts, c, n, neighbours)
        if side == 0.0:
            side = 1.0 if float(np.mean(s ** 3)) >= 0 else -1.0
        d = n * side
        ss = s * side
        head, tip = c + d * ss.min() * 0.5, c + d * ss.max()
    return [round(float(x), 2) for x in head], [round(float(x), 2) for x in tip]


def is_nail(region) -> bool:
    """A bolt region longer than wide and tapering (head at one end): a bolt lying free."""
    pts = _pixels(region)
    if pts is None:
        return False
    c = pts.mean(axis=0)
    w, v = np.linalg.eigh(np.cov((pts - c).T))
    t, s = (pts - c) @ v[:, 1], (pts - c) @ v[:, 0]
    length, width = float(np.ptp(t)) + 1, float(np.ptp(s)) + 1
    lo_end, hi_end = t < t.min() + 0.25 * length, t > t.max() - 0.25 * length
    w0, w1 = float(np.ptp(s[lo_end])) + 1, float(np.ptp(s[hi_end])) + 1
    return length >= 1.3 * width and max(w0, w1) >= 1.6 * min(w0, w1)


def nail_length_mm(region, P) -> float:
    """The length in millimetres of a bolt region's principal axis (at the height of a bolt
    lying on the table): a loose bolt is at least 28 mm long, so a small region that
    happens to taper is no bolt lying free (its shape says nothing at a few dozen pixels)."""
    pts = _pixels(region)
    if pts is None:
        return 0.0
    c = pts.mean(axis=0)
    _, v = np.linalg.eigh(np.cov((pts - c).T))
    t = (pts - c) @ v[:, 1]
    return visible_length_mm(c + v[:, 1] * float(t.min()), c + v[:, 1] * float(t.max()), P)


def _segment_distance(point, bar) -> float:
    """Image distance from ``point`` to the bar's axis segment: a bolt in a bar's hole sits on
    that segment; a bar it only touches in the image (one lying behind or beside it) runs
    past at a distance.

    >>> _segment_distance([5, 3], {"axis": [[0, 0], [10, 0]]}), _segment_distance([14, 0], {"axis": [[0, 0], [10, 0]]})
    (3.0, 4.0)
    """
    a0, a1 = (np.asarray(p, float) for p in bar["axis"])
    p = np.asarray(point, float)
    d = a1 - a0
    t = float(np.clip(np.dot(p - a0, d) / max(float(np.dot(d, d)), 1e-9), 0.0, 1.0))
    return float(np.linalg.norm(p - (a0 + t * d)))


def bolt_across_bar(bolt, bar, P) -> tuple[list, list] | None:
    """(head, tip) of a bolt that touches a bar in an assembly: its axis is horizontal and
    square to the bar (it goes through one of the bar's holes), pointing towards the bar."""
    pts = _pixels(bolt)
    if pts is None:
        return None
    a0, a1 = (np.asarray(p, float) for p in bar["axis"])
    A = viewcam.backproject(P, a0, BAR_EDGE_Z_MM)
    B = viewcam.backproject(P, a1, BAR_EDGE_Z_MM)
    u = B - A
    u[2] = 0.0
    if np.linalg.norm(u) < 1e-6:
        return None
    u /= np.linalg.norm(u)
    wd = np.array([-u[1], u[0], 0.0])
    c = pts.mean(axis=0)
    H = viewcam.backproject(P, c, BAR_EDGE_Z_MM)
    Q = A + float(np.dot(H - A, u)) * u
    if float(np.dot(wd, Q - H)) < 0:
        wd = -wd
    h2, t2 = viewcam.project(P, [H, H + 10.0 * wd])
    d = geo.unit(t2 - h2)
    s = (pts - c) @ d
    head, tip = c + d * float(s.min()) * 0.5, c + d * float(s.max())
    return [round(float(x), 2) for x in head], [round(float(x), 2) for x in tip]


def bolt_towards(bolt, point) -> tuple[list, list] | None:
    """(head, tip) of a bolt whose axis runs towards ``point`` (the centre of the cube it
    touches: a bolt of a cube points at the cube's centre in any view)."""
    pts = _pixels(bolt)
    if pts is None:
        return None
    c = pts.mean(axis=0)
    if np.linalg.norm(np.asarray(point, float) - c) < 1.0:
        return None
    d = geo.unit(np.asarray(point, float) - c)
    s = (pts - c) @ d
    head, tip = c + d * float(s.min()) * 0.5, c + d * float(s.max())
    return [round(float(x), 2) for x in head], [round(float(x), 2) for x in tip]


def shaft_shows(region, head, tip) -> bool:
    """Without a camera: does a bolt region show its shaft? Its extent along the bolt's axis
    (``head`` to ``tip``) is at least :data:`FREE_SHAFT_RATIO` times its extent across (the
    head's diameter, 18 mm, in any view where the axis is parallel to the table; an inserted
    bolt shows its 8 mm head and a short neck, a loose one 28 mm or more).

    >>> r = {"polygon": [[0, 0], [40, 0], [40, 12], [0, 12]], "axis": [[0, 6], [40, 6]]}
    >>> shaft_shows(r, [2, 6], [40, 6]), shaft_shows(r, [20, 0], [20, 12])
    (True, False)
    """
    pts = _pixels(region)
    if pts is None:
        return False
    d = geo.unit(np.asarray(tip, float) - np.asarray(head, float))
    along = float(np.ptp(pts @ d)) + 1
    across = float(np.ptp(pts @ np.array([-d[1], d[0]]))) + 1
    return along >= FREE_SHAFT_RATIO * across


def visible_length_mm(head, tip, P) -> float:
    """How long the visible bolt is from its head to its tip, in millimetres on a plane
    at the height of a bolt lying on the table (the axis horizontal)."""
    A = viewcam.backproject(P, head, BOLT_AXIS_Z_MM)
    B = viewcam.backproject(P, tip, BOLT_AXIS_Z_MM)
    return float(np.linalg.norm(B - A))


def _bolt_direction(r) -> np.ndarray:
    line = geo.bolt_line(r)
    return np.asarray(line.direction, float), np.asarray(line.origin, float)


def cube_holes(cube, bolt, P=None) -> list[list[float]]:
    """Image points of the cube's four holes around the vertical (cyclic order), square to
    ``bolt`` (a bolt region next to it; None: the cube's principal axis)."""
    c = geo.center(cube)
    if bolt is not None:
        d, origin = _bolt_direction(bolt)
    else:
        a0, a1 = (np.asarray(p, float) for p in cube["axis"])
        d, origin = geo.unit(a1 - a0), c - geo.unit(a1 - a0)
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
    half = 0.5 * geo.size(cube)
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


def area_mm2(region, P) -> float:
    """The region's area in square millimetres at the height of a cube's or bolt's centre
    (the image scale of the horizontal plane at 10 mm there)."""
    s = viewcam.px_per_mm(P, geo.center(region), 10.0)
    return float(region.get("area") or 0) / max(s * s, 1e-9)


def _relabel(region, label: str) -> None:
    """Give ``region`` its alternative ``label`` (in place): the old reading becomes its first
    alternative, the colour the one the new kind would have (``features.alt_colors``, else
    the old colour if the kind comes in it, else the kind's only colour)."""
    from .vision.parts import KIND_COLOURS
    alts = [(str(a), float(p)) for a, p in (region.get("alternatives") or [])]
    p_new = next(p for a, p in alts if a == label)
    old, old_colour = region["label"], region.get("color")
    region["alternatives"] = [[old, float(region.get("confidence") or 0)]] + \
        [[a, p] for a, p in alts if a != label]
    region["confidence"] = p_new
    f = _feats(region)
    alt_colors = dict(f.get("alt_colors") or {})
    kinds = KIND_COLOURS.get(label, ())
    colour = alt_colors.pop(label, old_colour if (old_colour in kinds or not kinds) else kinds[0])
    if colour != old_colour and old in ("BOLT", "CUBE"):
        alt_colors[old] = old_colour
    if alt_colors:
        f["alt_colors"] = alt_colors
    else:
        f.pop("alt_colors", None)
    region["label"], region["color"] = label, colour
    for k in ("hole_positions", "head", "tip", "direction", "bar_holes", "free_shaft"):
        f.pop(k, None)


def relabel_by_size(region, P) -> str | None:
    """With a camera, sizes the network cannot see (it works at one scale) decide between
    readings it confuses; returns the new label or None (``region`` changed in place):

    - a region labelled CUBE, BOLT among its alternatives, smaller than :data:`CUBE_MIN_MM2`
      is a bolt head (a head seen side-on, 18 × 8 mm, read as a cube face); so is one
      labelled FELLY smaller than :data:`FELLY_MIN_MM2` (read as a felly's arc);
    - a region labelled BOLT that is not a bolt lying free (:func:`is_nail`), larger than
      :data:`BOLT_MAX_MM2` and not sure of it (confidence below :data:`BOLT_MAX_CONF`), whose
      first alternative is CUBE or FELLY, is that (a bolt in an assembly shows its head,
      Ø18 mm, and a short neck).

    >>> P = [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 0, 1]]          # 2 px per mm, from above
    >>> r = {"label": "CUBE", "color": "red", "confidence": 0.5, "center": [10, 10],
    ...      "alternatives": [["BOLT", 0.4]], "area": 600, "features": {}}
    >>> relabel_by_size(r, P), r["label"], r["alternatives"]      # 150 mm²
    ('BOLT', 'BOLT', [['CUBE', 0.5]])
    >>> r = dict(r, label="CUBE", area=4000, alternatives=[["BOLT", 0.4]])
    >>> relabel_by_size(r, P), r["label"]                         # 1000 mm²
    (None, 'CUBE')
    >>> f = dict(r, label="FELLY", area=600, alternatives=[["BOLT", 0.3]])
    >>> g = dict(f, area=2800)                                     # 700 mm²: a felly
    >>> relabel_by_size(f, P), relabel_by_size(g, P), g["label"]
    ('BOLT', None, 'FELLY')
    """
    alts = [str(a) for a, _ in (region.get("alternatives") or [])]
    head_max = {"CUBE": CUBE_MIN_MM2, "FELLY": FELLY_MIN_MM2}.get(region.get("label"), 0)
    if head_max > 0 and "BOLT" in alts and area_mm2(region, P) < head_max:
        _relabel(region, "BOLT")
        return "BOLT"
    if BOLT_MAX_MM2 > 0 and region.get("label") == "BOLT" and alts and alts[0] in ("CUBE", "FELLY") \
            and float(region.get("confidence") or 0) < BOLT_MAX_CONF \
            and area_mm2(region, P) > BOLT_MAX_MM2 and not is_nail(region):
        _relabel(region, alts[0])
        return alts[0]
    return None


def bolt_or_nut(region) -> str | None:
    """An orange region read as BOLT or RHOMB-NUT, the other its alternative: the two
    readings decided by :data:`ORANGE_RULE` (the network's two probabilities and the
    region's elongation; a bolt head with its neck is longer than a rhomb-nut seen from any
    side); returns the new label or None (``region`` changed in place).

    >>> r = {"label": "RNUT", "color": "orange", "confidence": 0.45,
    ...      "alternatives": [["BOLT", 0.40]], "features": {"elongation": 2.6}}
    >>> bolt_or_nut(r), r["label"], r["alternatives"][0]
    ('BOLT', 'BOLT', ['RNUT', 0.45])
    >>> bolt_or_nut(dict(r, label="BOLT", confidence=0.5, alternatives=[["RNUT", 0.45]],
    ...                  features={"elongation": 1.2}))
    'RNUT'
    """
    if region.get("color") != "orange" or region.get("label") not in ("BOLT", "RNUT"):
        return None
    probs = {str(a): float(p) for a, p in (region.get("alternatives") or [])}
    probs[region["label"]] = float(region.get("confidence") or 0)
    if "BOLT" not in probs or "RNUT" not in probs:
        return None
    b0, b1, b2 = ORANGE_RULE
    elong = max(float(_feats(region).get("elongation") or 1.0), 1e-3)
    want = "BOLT" if b0 + b1 * (probs["BOLT"] - probs["RNUT"]) + b2 * math.log(elong) > 0 else "RNUT"
    if want == region["label"]:
        return None
    _relabel(region, want)
    return want


def mark_sliver(region, P) -> bool:
    """With a camera, a region too narrow for any part (:data:`SLIVER_MM`; not a ring) is
    made ``SHADOW``, which the analysis leaves out; its reading is kept in
    ``features.sliver_of``. Returns whether it was.

    >>> P = [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 0, 1]]          # 2 px per mm, from above
    >>> r = {"label": "BOLT", "confidence": 0.3, "alternatives": [["BAR", 0.5]],
    ...      "center": [10, 10], "features": {"width": 4.0}}   # 2 mm wide
    >>> mark_sliver(r, P), r["label"], r["alternatives"], r["features"]["sliver_of"]
    (True, 'SHADOW', [], 'BOLT')
    >>> mark_sliver({"label": "BOLT", "center": [10, 10], "features": {"width": 14.0}}, P)
    False
    """
    f = _feats(region)
    width = f.get("width")
    if SLIVER_MM <= 0 or width is None or region.get("label") in ("RING", "SHADOW"):
        return False
    if float(width) / max(viewcam.px_per_mm(P, geo.center(region), 10.0), 1e-9) >= SLIVER_MM:
        return False
    f["sliver_of"] = region["label"]
    region["label"], region["alternatives"] = "SHADOW", []
    return True


def _strip(pts, c, e):
    """Coordinates of points along (``t``) and across (``n``) the line through ``c`` along
    the unit vector ``e``."""
    d = np.asarray(pts, float) - c
    return d @ e, d @ np.array([-e[1], e[0]])


def _polygons(regions) -> list[np.ndarray]:
    """The regions' polygons as OpenCV contours (those with at least three points)."""
    polys = [np.asarray(q.get("polygon") or [], np.float32).reshape(-1, 1, 2) for q in regions]
    return [p for p in polys if len(p) >= 3]


def _covered(points, polys) -> float:
    """The fraction of ``points`` inside one of the polygons (:func:`_polygons`)."""
    import cv2
    if not len(points):
        return 1.0
    inside = sum(any(cv2.pointPolygonTest(p, (float(x), float(y)), False) >= 0 for p in polys)
                 for x, y in points)
    return inside / len(points)


def bar_pieces(data: dict, P) -> list[list]:
    """Groups of BAR regions that are pieces of one bar a part in front of it cuts
    (:func:`join_bar_pieces`), each group largest piece first."""
    regions = data.get("regions") or []
    bars = [r for r in regions if r.get("label") == "BAR" and r.get("polygon") and r.get("axis")]
    bars.sort(key=lambda r: -float(r.get("area") or 0))
    pixels = {str(r["id"]): _pixels(r) for r in bars}
    group_of = {str(r["id"]): [r] for r in bars}
    in_front = _polygons([q for q in regions if q.get("label") in JOIN_OCCLUDERS])
    for big in bars:
        if group_of[str(big["id"])][0] is not big:
            continue                      # already a piece of a larger bar
        a0, a1 = (np.asarray(q, float) for q in big["axis"])
        e = (a1 - a0) / max(float(np.linalg.norm(a1 - a0)), 1e-9)
        c = (a0 + a1) / 2
        width = max(float(_feats(big).get("width") or 0), 1.0)
        half = JOIN_STRIP * width / 2
        if pixels[str(big["id"])] is None:
            continue
        group = group_of[str(big["id"])]
        for piece in bars:
            pid = str(piece["id"])
            if piece is big or len(group_of[pid]) > 1 or group_of[pid][0] is not piece \
                    or piece.get("cluster") != big.get("cluster") or pixels[pid] is None:
                continue
            t, n = _strip(pixels[pid], c, e)
            if float(np.quantile(np.abs(n), 0.95)) > half + 1.0:
                continue                  # not within the bar's strip: another bar
            members = group + [piece]
            ts = np.concatenate([_strip(pixels[str(m["id"])], c, e)[0] for m in members])
            lo, hi = float(ts.min()), float(ts.max())
            A = viewcam.backproject(P, c + lo * e, BAR_AXIS_Z_MM)
            B = viewcam.backproject(P, c + hi * e, BAR_AXIS_Z_MM)
            if float(np.linalg.norm(B - A)) > JOIN_MAX_MM:
                continue                  # longer than the longest bar
            # the stretch between the piece and the group: covered by what lies in front
            own = np.concatenate([_strip(pixels[str(m["id"])], c, e)[0] for m in group])
            if t.min() > own.max():
                g0, g1 = float(own.max()), float(t.min())
            elif t.max() < own.min():
                g0, g1 = float(t.max()), float(own.min())
            else:   # side by side along the bar: a piece split lengthwise, or a bar beside it
                t0 = max(float(t.min()), float(own.min()))
                t1 = min(float(t.max()), float(own.max()))
                if t1 - t0 > JOIN_OVERLAP * width:
                    gt, gn = (np.concatenate(v) for v in zip(*(
                        _strip(pixels[str(m["id"])], c, e) for m in group)))
                    ns = np.concatenate([gn[(gt >= t0) & (gt <= t1)], n[(t >= t0) & (t <= t1)]])
                    if float(np.quantile(ns, 0.98) - np.quantile(ns, 0.02)) > JOIN_WIDEN * width:
                        continue          # together wider than a bar: two bars
                g0 = g1 = 0.0
            if g1 > g0:
                G0 = viewcam.backproject(P, c + g0 * e, BAR_AXIS_Z_MM)
                G1 = viewcam.backproject(P, c + g1 * e, BAR_AXIS_Z_MM)
                if float(np.linalg.norm(G1 - G0)) > JOIN_GAP_MM:
                    continue
                k = max(2, int(g1 - g0))
                pts = [c + (g0 + (g1 - g0) * (i + 0.5) / k) * e for i in range(k)]
                if _covered(pts, in_front) < JOIN_COVERED:
                    continue              # table between them: two bars
            group.append(piece)
            group_of[pid] = group
    seen, out = set(), []
    for r in bars:
        g = group_of[str(r["id"])]
        if len(g) > 1 and id(g) not in seen:
            seen.add(id(g))
            out.append(g)
    return out


def join_bar_pieces(data: dict, P) -> list[list]:
    """With a camera, BAR regions that are pieces of one bar, cut by a bolt head, a nut or a
    cube in front of it, become one region (the largest keeps its id; ``features.joined``
    names the pieces). Pieces lie within the largest piece's strip (:data:`JOIN_STRIP` times
    its width), together no longer than the longest bar (:data:`JOIN_MAX_MM`), and what lies
    between a piece and the rest is at most :data:`JOIN_GAP_MM` on the table and covered by
    another region (:data:`JOIN_COVERED` of it). Returns the groups joined.

    >>> P = [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 0, 1]]          # 2 px per mm, from above
    >>> def bar(i, x0, x1):
    ...     return {"id": i, "label": "BAR", "cluster": 0, "area": (x1 - x0) * 30,
    ...             "center": [(x0 + x1) / 2, 50], "axis": [[x0, 50], [x1, 50]],
    ...             "polygon": [[x0, 35], [x1, 35], [x1, 65], [x0, 65]],
    ...             "features": {"width": 30}, "adjacent": [3]}
    >>> head = {"id": 3, "label": "BOLT", "cluster": 0, "area": 900, "center": [110, 50],
    ...         "polygon": [[95, 30], [125, 30], [125, 70], [95, 70]], "adjacent": [1, 2]}
    >>> data = {"regions": [bar(1, 0, 100), bar(2, 120, 180), head],
    ...         "clusters": [[1, 2, 3]], "adjacency": [[1, 3], [2, 3]]}
    >>> [[r["id"] for r in g] for g in join_bar_pieces(data, P)]
    [[1, 2]]
    >>> [r["id"] for r in data["regions"]], data["regions"][0]["axis"], data["clusters"]
    ([1, 3], [[0.5, 50.0], [180.5, 50.0]], [[1, 3]])
    """
    groups = bar_pieces(data, P)
    if not groups:
        return []
    gone = {}
    for g in groups:
        keep, rest = g[0], g[1:]
        pts = np.concatenate([_pixels(m) for m in g])
        a0, a1 = (np.asarray(q, float) for q in keep["axis"])
        e = (a1 - a0) / max(float(np.linalg.norm(a1 - a0)), 1e-9)
        c = (a0 + a1) / 2
        t, _ = _strip(pts, c, e)
        # the polygon stays the largest piece's: what lies in front keeps its own pixels
        keep["axis"] = [[round(float(v), 2) for v in c + t.min() * e],
                        [round(float(v), 2) for v in c + t.max() * e]]
        keep["center"] = [round(float(v), 2) for v in c + (t.min() + t.max()) / 2 * e]
        keep["area"] = int(sum(int(m.get("area") or 0) for m in g))
        keep["confidence"] = max(float(m.get("confidence") or 0) for m in g)
        f = _feats(keep)
        f["joined"] = [m["id"] for m in g]
        f["length"] = round(float(t.max() - t.min()), 3)
        for m in rest:
            gone[str(m["id"])] = keep["id"]
        keep["adjacent"] = sorted({q for m in g for q in (m.get("adjacent") or ())
                                   if str(q) not in gone and str(q) != str(keep["id"])}, key=str)
    data["regions"] = [r for r in data["regions"] if str(r["id"]) not in gone]
    for r in data["regions"]:
        if r.get("adjacent"):
            adj = []
            for q in r["adjacent"]:
                q = gone.get(str(q), q)
                if str(q) != str(r["id"]) and q not in adj:
                    adj.append(q)
            r["adjacent"] = adj
    if data.get("adjacency"):
        pairs = []
        for a, b in data["adjacency"]:
            a, b = gone.get(str(a), a), gone.get(str(b), b)
            if str(a) != str(b) and [a, b] not in pairs and [b, a] not in pairs:
                pairs.append([a, b])
        data["adjacency"] = pairs
    if data.get("clusters"):
        data["clusters"] = [[q for q in cl if str(q) not in gone] for cl in data["clusters"]]
    return groups


def _distinct(cands, min_deg: float = AXIS_DISTINCT_DEG) -> list:
    """Candidates whose directions differ by at least ``min_deg`` from every earlier one."""
    out = []
    for c in cands:
        d = geo.unit(np.subtract(c[2], c[1]))
        if all(math.degrees(math.acos(float(np.clip(np.dot(d, geo.unit(np.subtract(o[2], o[1]))), -1, 1))))
               >= min_deg for o in out):
            out.append(c)
    return out


def bolt_along(bolt, d) -> tuple[list, list] | None:
    """(head, tip) of a bolt whose image axis runs along ``d`` from the region's centre."""
    pts = _pixels(bolt)
    if pts is None or np.linalg.norm(d) < 1e-9:
        return None
    c = pts.mean(axis=0)
    d = geo.unit(d)
    s = (pts - c) @ d
    head, tip = c + d * float(s.min()) * 0.5, c + d * float(s.max())
    return [round(float(x), 2) for x in head], [round(float(x), 2) for x in tip]


def vertical_px(P, point, z: float = CUBE_HALF_MM) -> np.ndarray:
    """The image direction of the world's downward vertical at ``point``."""
    X = viewcam.backproject(P, point, z)
    a, b = viewcam.project(P, [X, X - [0.0, 0.0, 10.0]])
    return geo.unit(b - a)


def _shape(pts) -> np.ndarray:
    """The covariance of pixel positions, scaled to trace 1 (a shape without its size)."""
    C = np.cov((pts - pts.mean(axis=0)).T)
    return C / max(float(np.trace(C)), 1e-9)


def head_shape(P, X, a) -> np.ndarray | None:
    """:func:`_shape` of the silhouette of a bolt head (Ø18 × 8 mm) centred at world point
    ``X`` with its axis along ``a``."""
    import cv2
    a = np.asarray(a, float) / np.linalg.norm(a)
    u = np.cross(a, [0.0, 0.0, 1.0])
    if np.linalg.norm(u) < 1e-6:
        u = np.array([1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    th = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    rim = [X + HEAD_RADIUS_MM * (math.cos(t) * u + math.sin(t) * v) + h * a
           for t in th for h in (-HEAD_HALF_MM, HEAD_HALF_MM)]
    uv = viewcam.project(P, rim)
    if not np.all(np.isfinite(uv)):
        return None
    hull = cv2.convexHull(uv.astype(np.float32)).reshape(-1, 2)
    lo = np.floor(hull.min(axis=0)).astype(int)
    hi = np.ceil(hull.max(axis=0)).astype(int) + 1
    if np.any(hi - lo > 4000):
        return None
    m = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
    cv2.fillPoly(m, [np.round(hull - lo).astype(np.int32)], 1)
    ys, xs = np.nonzero(m)
    if len(xs) < 5:
        return None
    return _shape(np.stack([xs, ys], axis=1).astype(float))


def upright_cost(region, P) -> float | None:
    """How much worse an upright bolt head explains the region's shape than the best lying
    one (head silhouettes at its centre, 13 mm up, axes vertical or horizontal every 15°;
    distances between :func:`_shape` matrices). At or below :data:`UPRIGHT_COST` the bolt
    may stand upright (measured on the tuning renders: 20 of 35 upright bolts in
    assemblies, 8 of 131 lying ones); None without pixels."""
    pts = _pixels(region)
    if pts is None or len(pts) < 5:
        return None
    R = _shape(pts)
    X = viewcam.backproject(P, pts.mean(axis=0), CUBE_HALF_MM)
    costs = []
    for k in range(13):
        a = [0.0, 0.0, 1.0] if k == 12 else [math.cos(k * math.pi / 12), math.sin(k * math.pi / 12), 0.0]
        H = head_shape(P, X, a)
        costs.append(float(np.linalg.norm(R - H)) if H is not None else math.inf)
    if not math.isfinite(costs[12]) or not any(math.isfinite(c) for c in costs[:12]):
        return None
    return costs[12] - min(costs[:12])


def axis_candidates(r, by_id, P=None) -> list[tuple[str, list, list]]:
    """Candidate axes ``(source, head, tip)`` of a bolt region, the default first.

    The default is what one view suggests most often: towards the cube it touches (it
    enters it, and the cube's centre lies on its axis in any view and pose); else with a
    camera square to the nearest bar it touches (a horizontal bolt through a bar on edge);
    else its shape (:func:`bolt_ends`). A bolt not lying free that touches cubes and bars
    (with a camera) also gets the others, distinct by at least :data:`AXIS_DISTINCT_DEG`:
    towards every cube, square to every bar it touches (the cube may only touch its head,
    the bar may be the bolt's or lie beside it); one whose shape an upright head explains
    (:func:`upright_cost`) also upright, head up or down (through bars lying flat, a
    tower). Which of them holds is for the analysis to say (:func:`choose_axes`)."""
    near = [by_id[str(q)] for q in (r.get("adjacent") or ()) if str(q) in by_id
            and by_id[str(q)]["label"] not in ("BOLT", "SHADOW")]
    nail = is_nail(r) and (P is None or nail_length_mm(r, P) >= FREE_SHAFT_MM)
    shape = bolt_ends(r, near)
    if nail:
        return [("shape", *shape)]
    c = geo.center(r)
    cubes = sorted((q for q in near if q["label"] == "CUBE"),
                   key=lambda q: (float(np.linalg.norm(geo.center(q) - c)), str(q["id"])))
    bars = sorted((q for q in near if q["label"] == "BAR"),
                  key=lambda q: (round(_segment_distance(c, q), 3), str(q["id"])))
    out = []
    for q in cubes:
        e = bolt_towards(r, geo.center(q))
        if e is not None:
            out.append((f"cube {q['id']}", *e))
    if P is not None:
        for q in bars:
            e = bolt_across_bar(r, q, P)
            if e is not None:
                out.append((f"bar {q['id']}", *e))
    if not out:
        return [("shape", *shape)]
    # a bolt touching a cube and a bar: it enters the cube, or it goes through the bar and
    # the cube only touches its head (or lies beyond the bar); one view does not say which
    cands = out if (cubes and bars and P is not None) else out[:1]
    if P is not None:
        try:
            cost = upright_cost(r, P)
            v = vertical_px(P, c) if cost is not None and cost <= UPRIGHT_COST else None
        except (np.linalg.LinAlgError, FloatingPointError, ValueError):
            v = None
        if v is not None:       # standing upright through bars lying flat, head up or down
            ends = (("down", bolt_along(r, v)), ("up", bolt_along(r, -v)))
            cands = cands + [(name, *e) for name, e in ends if e is not None]
    return _distinct(cands)


def complete(data: dict, P=None, refine: bool | None = None) -> dict:
    """Fill in the geometry of oblique views (module docstring); returns ``data``. With
    ``refine`` (default: with a camera) the bolts' axes are chosen among their candidates by
    the analysis (:func:`choose_axes`)."""
    regions = data.get("regions") or []
    measured = data.get("source") in ("truth", "photo truth")   # corrected input: keep its holes
    # a camera image without a camera file (the photo segmenter's regions; they alone give
    # ``color_confidence``, kept when ``ernest segment`` names the image as the source)
    photo = data.get("source") == PHOTO_SOURCE
    if photo and not measured and ORANGE_RULE != (0.0, 1.0, 0.0):
        for r in regions:
            bolt_or_nut(r)
    if P is not None and not measured:
        for r in regions:
            if photo or "color_confidence" in _feats(r):
                if not mark_sliver(r, P):
                    relabel_by_size(r, P)
        if photo and JOIN_GAP_MM > 0:
            join_bar_pieces(data, P)
            regions = data.get("regions") or []
    by_id = {str(r["id"]): r for r in regions}
    for r in regions:
        labels = {r["label"], *(a for a, _ in (r.get("alternatives") or []))}
        f = _feats(r)
        # corrected input with a head and no tip: the truth's principal axis is the bolt's
        # line (geometry.bolt_line); a tip guessed from the neighbours would only be worse
        guess_tip = f.get("tip") is None and not (measured and f.get("head") is not None)
        if "BOLT" in labels and (f.get("head") is None or guess_tip):
            cands = axis_candidates(r, by_id, P)
            head, tip = cands[0][1], cands[0][2]
            f.setdefault("head", head)
            f.setdefault("tip", tip)
            if len(cands) > 1 and r["label"] == "BOLT":
                f["axes"] = [[src, h, t] for src, h, t in cands]
        if "BOLT" in labels and P is not None and not measured and f.get("free_shaft") is None:
            f["free_shaft"] = visible_length_mm(f["head"], f["tip"], P) >= FREE_SHAFT_MM
        elif ("BOLT" in labels and (photo or "color_confidence" in f) and f.get("free_shaft") is None
              and f.get("head") is not None and f.get("tip") is not None):
            f["free_shaft"] = shaft_shows(r, f["head"], f["tip"])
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
        if r["label"] == "BAR" and f.get("hole_positions"):
            continue                 # a bar's own holes, not a cube's (an alternative)
        if f.get("hole_positions") and len(f["hole_positions"]) == 4:
            continue
        near = [by_id[str(q)] for q in (r.get("adjacent") or ()) if str(q) in by_id
                and by_id[str(q)]["label"] == "BOLT"]
        if not near and bolts:
            near = sorted(bolts, key=lambda b: float(np.linalg.norm(geo.center(b) - geo.center(r))))[:1]
        ref = min(near, key=lambda b: str(b["id"])) if near else None
        f["hole_positions"] = cube_holes(r, ref, P)
        if ref is not None:
            f["holes_from"] = ref["id"]      # turned to this bolt (choose_axes turns it again)
    if refine is None:
        refine = P is not None
    if refine:
        choose_axes(data, P)
    return data


def _score(kb, data: dict, cluster: list, strategy: str) -> tuple:
    """How well the analysis of a cluster (its regions as they are; the control variant
    ``strategy``, as :func:`baufix_kb.detect.analyze_cluster`) explains it: its degree of
    assemblage α (thesis 3.3.3: the share of objects assembled over the number of
    assemblies), then more objects assembled, then more bolt-object links (the objects on
    the bolts' chains)."""
    from ernest.analysis import analyze
    from ernest.job import kb_for_variant
    from .clusters import cluster_dataset
    from .parsing import features
    ds = cluster_dataset(data, cluster)
    prims = ds.primitives
    vkb = kb_for_variant(kb, kb.control, kb.control.variant(strategy))[0]
    best = analyze(vkb, ds).best
    roots = [r for r in (best.roots if best else ()) if r.concept == kb.goal]
    assembled = len(set().union(*(r.primitives for r in roots))) if roots else 0
    alpha = assembled / max(len(prims), 1) / len(roots) if roots else 0.0
    links = sum(len(ch) for a in roots for ch in (features(a) or {}).get("chains", {}).values())
    return (round(alpha, 9), assembled, links)


def _set_axis(bolt, cand, cubes, P) -> None:
    f = _feats(bolt)
    f["head"], f["tip"] = cand[1], cand[2]
    for c in cubes:
        c["features"]["hole_positions"] = cube_holes(c, bolt, P)


def choose_axes(data: dict, P=None, kb=None, max_trials: int = MAX_AXIS_TRIALS, passes: int = 2,
                strategy: str = "discourse") -> dict:
    """Per cluster, the candidate axes of its bolts (``features.axes``,
    :func:`axis_candidates`) that let the analysis explain most of it: one view rarely says
    which of the objects a bolt touches it goes through (a cube beside its head, a bar it
    lies along, a bar under an upright bolt), but a wrong axis leaves objects off its line.
    Greedily, bolt by bolt (in file order, up to ``passes`` times round while anything
    changes), an alternative replaces the axis a bolt has when the cluster's analysis
    (:func:`_score`, control variant ``strategy``) then has a higher degree of assemblage
    (more of the cluster in fewer assemblies); an upright axis must also assemble more
    objects; ties keep the default. Then pairs of bolts that touch one object change
    together (two wrong bolts, each alone changed, may explain no more). At most
    ``max_trials`` analyses per cluster. Regions
    are changed in place (the cubes turned to a bolt follow it); ``features.axes`` is
    removed."""
    regions = data.get("regions") or []
    by_id = {str(r["id"]): r for r in regions}
    if kb is None:
        from ernest import load_kb
        kb = load_kb("baufix")
    from .clusters import clusters_of
    for cluster in clusters_of(data):
        members = [by_id[str(i)] for i in cluster if str(i) in by_id]
        bolts = [r for r in members if r["label"] == "BOLT" and len(_feats(r).get("axes") or ()) > 1
                 and not _feats(r).get("free_shaft")]
        if not bolts:
            continue
        cands = [[tuple(c) for c in _feats(b)["axes"]] for b in bolts]
        cubes = [[r for r in members if str(_feats(r).get("holes_from")) == str(b["id"])] for b in bolts]
        pick = [0] * len(bolts)
        seen = {}

        def score(choice):
            key = tuple(choice)
            if key not in seen:
                for k, b in enumerate(bolts):
                    _set_axis(b, cands[k][choice[k]], cubes[k], P)
                seen[key] = _score(kb, data, cluster, strategy)
            return seen[key]

        best = score(pick)
        for _pass in range(passes):
            changed = False
            for k in range(len(bolts)):
                for j in range(len(cands[k])):
                    trial = pick[:k] + [j] + pick[k + 1:]
                    if j == pick[k] or (tuple(trial) not in seen and len(seen) >= max_trials):
                        continue
                    s = score(trial)
                    # standing upright is the rarer pose (and a head seen from above or from
                    # the side look alike at 45°): it has to assemble more, not only join
                    # two assemblies that touch
                    upright = cands[k][j][0] in ("up", "down")
                    if s > best and (not upright or s[1] > best[1]):
                        best, pick, changed = s, trial, True
            if not changed:
                break
        # two bolts through one object may be wrong together: neither alone, changed,
        # explains more (both into one cube's hole, or each into the other's cube)
        near = [{str(q) for q in (b.get("adjacent") or ())} for b in bolts]
        for k1 in range(len(bolts)):
            for k2 in range(k1 + 1, len(bolts)):
                if not near[k1] & near[k2]:
                    continue
                for j1 in range(len(cands[k1])):
                    for j2 in range(len(cands[k2])):
                        trial = list(pick)
                        trial[k1], trial[k2] = j1, j2
                        if j1 == pick[k1] or j2 == pick[k2] or len(seen) >= max_trials:
                            continue
                        s = score(trial)
                        upright = {cands[k1][j1][0], cands[k2][j2][0]} & {"up", "down"}
                        if s > best and (not upright or s[1] > best[1]):
                            best, pick = s, trial
        for k, b in enumerate(bolts):
            _set_axis(b, cands[k][pick[k]], cubes[k], P)
    for r in regions:
        _feats(r).pop("axes", None)
    return data
