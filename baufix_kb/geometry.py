"""Image geometry of labeled regions for sequential cluster analysis (thesis 3.2.1, 3.3.1).

Objects put onto a bolt lie on a line in the image: the bolt's axis from its head towards
its tip. Rhomb-nuts, rings, fellies and sockets are represented by their centres; a bar by
its holes, equally spaced on its principal axis; a cube by the points where the line meets
its border (Fig. 3.11, 3.18(a)). Small pure functions over the region dicts of
``regions.json``.

Examples
--------
>>> bolt = {"label": "BOLT", "center": [10, 0], "axis": [[0, 0], [20, 0]], "features": {"head": [0, 0]}}
>>> line = bolt_line(bolt)
>>> [round(v, 3) for v in line.direction], line.along([30, 2]), line.off([30, 2])
([1.0, 0.0], 30.0, 2.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Kinds whose holes a bolt can pass or end in, and how many holes they have.
HOLES = {"CUBE": 4, "RNUT": 1, "RING": 1, "FELLY": 1, "SOCKET": 1}


def center(region) -> np.ndarray:
    return np.asarray(region["center"], float)


def size(region) -> float:
    """A characteristic size: the square root of the region's area."""
    return math.sqrt(max(float(region.get("area") or 100.0), 1.0))


def width(region) -> float:
    f = region.get("features") or {}
    return float(f.get("width") or size(region) / 2)


@dataclass(frozen=True)
class Line:
    """A search line: a point and a unit direction."""

    origin: tuple[float, float]
    direction: tuple[float, float]

    def along(self, p) -> float:
        o, d = np.asarray(self.origin), np.asarray(self.direction)
        return float(np.dot(np.asarray(p, float) - o, d))

    def off(self, p) -> float:
        o, d = np.asarray(self.origin), np.asarray(self.direction)
        v = np.asarray(p, float) - o
        return float(abs(v[0] * d[1] - v[1] * d[0]))

    def angle(self) -> float:
        return math.degrees(math.atan2(self.direction[1], self.direction[0]))


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    n = float(np.hypot(v[0], v[1]))
    return v / n if n > 1e-9 else np.array([1.0, 0.0])


def bolt_head(region) -> np.ndarray:
    f = region.get("features") or {}
    if f.get("head") is not None:
        return np.asarray(f["head"], float)
    return np.asarray(region["axis"][0], float)


def bolt_tip(region) -> np.ndarray | None:
    f = region.get("features") or {}
    return np.asarray(f["tip"], float) if f.get("tip") is not None else None


def bolt_line(region) -> Line:
    """The bolt's axis, from the head towards the tip (the thread direction): head and tip
    features where the reader gives them (photographs: the projected axis), else the end of
    the principal axis farther from the head."""
    head = bolt_head(region)
    tip = bolt_tip(region)
    if tip is None or np.linalg.norm(tip - head) < 1.0:
        a0, a1 = (np.asarray(p, float) for p in region["axis"])
        # the axis end farther from the head is the tip
        tip = a1 if np.linalg.norm(a1 - head) >= np.linalg.norm(a0 - head) else a0
    d = unit(tip - head)
    if np.linalg.norm(tip - head) < 1e-6:
        d = unit(center(region) - head)
    return Line(tuple(head), tuple(d))


def bar_holes(region) -> list[np.ndarray]:
    """Hole positions of a bar: given, else its principal axis divided equally."""
    f = region.get("features") or {}
    pts = f.get("hole_positions")
    n = int(f.get("bar_holes") or (len(pts) if pts else 3))
    if pts and len(pts) == n:
        return [np.asarray(p, float) for p in pts]
    a0, a1 = (np.asarray(p, float) for p in region["axis"])
    return [a0 + (a1 - a0) * (k + 0.5) / n for k in range(n)]


def bar_hole_count(region) -> int:
    return len(bar_holes(region))


def holes_of(region) -> int:
    if region["label"] == "BAR":
        return bar_hole_count(region)
    return HOLES.get(region["label"], 0)


def reference_point(region, line: Line) -> tuple[np.ndarray, int]:
    """Where ``line`` meets the object: (point, hole index).

    Bars: the hole nearest the line; cubes: the centre, with the hole on the side the line
    enters from (0..3, see :func:`cube_side`); others: their hole (``features.hole``, where
    the reader knows it: a part seen from the side or partly hidden), else the centre."""
    label = region["label"]
    if label == "BAR":
        holes = bar_holes(region)
        k = min(range(len(holes)), key=lambda i: (line.off(holes[i]), i))
        return holes[k], k
    if label == "CUBE":
        return center(region), cube_side(region, line)
    f = region.get("features") or {}
    if f.get("hole") is not None:
        return np.asarray(f["hole"], float), 0
    return center(region), 0


def cube_side(region, line: Line) -> int:
    """Which of the cube's four threaded holes faces the incoming bolt (0..3).

    With ``features.hole_positions`` (the four holes around the cube's vertical in cyclic
    order, as projected into a photograph): the hole whose direction from the centre is
    nearest the direction towards the bolt head -- right under perspective, where angles in
    the image are not angles on the table. Else the direction towards the head, counted in
    quarter turns from the direction of the cube's sides (:func:`side_angle`; a square's
    principal axis is any direction, and two bolts at 90 degrees counted from an axis near
    45 degrees to the sides could fall into one quarter), or from the region's principal
    axis where it has no outline (a top view)."""
    f = region.get("features") or {}
    holes = f.get("hole_positions")
    d = np.asarray(line.direction)
    if holes and len(holes) == 4:
        pts = np.asarray(holes, float)
        c = pts.mean(axis=0)
        score = [float(np.dot(unit(p - c), -d)) for p in pts]
        return int(max(range(4), key=lambda k: (score[k], -k)))
    base = side_angle(region.get("polygon"))
    if base is None:
        a0, a1 = (np.asarray(p, float) for p in region["axis"])
        base = math.atan2(a1[1] - a0[1], a1[0] - a0[0])
    come_from = math.atan2(-d[1], -d[0])  # direction from the cube towards the bolt head
    k = round((come_from - base) / (math.pi / 2)) % 4
    return int(k)


def side_angle(polygon) -> float | None:
    """The direction (radians, modulo 90 degrees) of the sides of a square outline: the
    mean of the edge directions taken four times, weighted by edge length; None without
    an outline or for one with no such direction (a circle).

    >>> round(math.degrees(side_angle([[0, 0], [10, 1], [9, 11], [-1, 10]])), 1)
    5.7
    """
    if not polygon or len(polygon) < 3:
        return None
    pts = np.asarray(polygon, float).reshape(-1, 2)
    e = np.roll(pts, -1, axis=0) - pts
    length = np.hypot(e[:, 0], e[:, 1])
    theta = np.arctan2(e[:, 1], e[:, 0])
    s, c = float((length * np.sin(4 * theta)).sum()), float((length * np.cos(4 * theta)).sum())
    if math.hypot(s, c) < 0.2 * float(length.sum()):
        return None
    return math.atan2(s, c) / 4


def side_of(region, line: "Line") -> int:
    """+1 / -1: from which side of a bar's principal axis the bolt on ``line`` comes."""
    a0, a1 = (np.asarray(p, float) for p in region["axis"])
    d = a1 - a0
    v = np.asarray(line.direction, float)
    return 1 if d[0] * v[1] - d[1] * v[0] >= 0 else -1


def tolerance(region_on_line, bolt_region=None, along: float = 0.0) -> float:
    """How far from the line an object's reference point may lie: a fraction of the bolt's
    width, growing with the distance from the head (the axis direction estimated from a
    region is a few degrees off); a cube only has to be crossed by the line."""
    if region_on_line["label"] == "CUBE":
        return 0.55 * size(region_on_line)
    base = width(bolt_region) if bolt_region is not None else 8.0
    tol = max(4.0, 0.9 * base + 0.05 * max(along, 0.0))
    if region_on_line["label"] == "BAR":
        # a line crossing a bar passes one of its holes: the nearest hole is at most half
        # the holes' spacing off, however far the estimated hole positions have drifted
        # (at 0.9 px/mm a bar's face is its length less the outline, a spacing 15 % short)
        tol = max(tol, BAR_HALF_SPACING * hole_spacing(region_on_line))
    return tol


#: how far (in hole spacings) from a bar's nearest hole a line crossing the bar may pass
BAR_HALF_SPACING = 0.5


def hole_spacing(region) -> float:
    """The distance between neighbouring holes of a bar (0 for one with fewer than two).

    >>> hole_spacing({"label": "BAR", "axis": [[0, 0], [50, 0]], "features": {"bar_holes": 5}})
    10.0
    """
    holes = bar_holes(region)
    if len(holes) < 2:
        return 0.0
    return float(np.linalg.norm(holes[-1] - holes[0])) / (len(holes) - 1)


def polygon_hull(points) -> list[list[float]]:
    """Convex hull of a set of points (for outlining an assembly)."""
    import cv2
    pts = np.asarray(points, np.float32).reshape(-1, 2)
    if len(pts) < 3:
        return pts.tolist()
    return cv2.convexHull(pts).reshape(-1, 2).tolist()
