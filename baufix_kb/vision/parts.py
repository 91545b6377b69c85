"""Geometry of the elementary baufix parts as seen in the image plane.

Every part is described in its own local frame, in millimetres: for parts that sit on a
bolt the local ``y`` axis is the bolt axis (pointing from the head towards the tip) and
``x`` is perpendicular to it; for a bar ``x`` is its principal axis (holes at ``y = 0``)
and ``y`` the direction the bolts run through it. A :class:`Shape` holds the outline
polygons, the *insets* (holes and threads, drawn dark but belonging to the part) and the
named feature points. The proportions are documented in ``docs/baufix-parts.md``.

Examples
--------
>>> s = bar_shape(5)
>>> round(s.length, 1), len(s.features["holes"])
(100.0, 5)
>>> bolt_shape(30).features["head"]
(0.0, -4.0)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# ---------------------------------------------------------------- proportions (mm)
BOLT_HEAD_WIDTH = 18.0
BOLT_HEAD_HEIGHT = 8.0
BOLT_SHAFT_WIDTH = 7.0
BOLT_NECK = 4.0                      # visible thread between head and first object
BOLT_LENGTHS = (20.0, 30.0, 40.0, 50.0, 60.0, 70.0)   # shaft lengths under the head
BAR_PITCH = 20.0
BAR_WIDTH = 12.0
BAR_HOLE_RADIUS = 3.2
BAR_HOLES = (3, 5, 7)
CUBE_SIZE = 26.0
CUBE_HOLE_RADIUS = 5.0
CUBE_ENGAGEMENT = 6.0                # how deep a bolt must reach into a cube
RNUT_WIDTH = 22.0                    # across the bolt axis
RNUT_DEPTH = 10.0                    # along the bolt axis
RING_WIDTH = 18.0
RING_DEPTH = 5.0
FELLY_INNER = 38.0
FELLY_OUTER = 48.0
FELLY_HALF_ANGLE = 28.0              # degrees
SOCKET_WIDTH = 12.0
SOCKET_DEPTH = 14.0
SOCKET_COLLAR = 16.0

KINDS = ("BOLT", "BAR", "CUBE", "RNUT", "RING", "FELLY", "SOCKET")

#: extent of a part along the bolt axis it sits on (a cube's is its size)
AXIAL_EXTENT = {"BAR": BAR_WIDTH, "CUBE": CUBE_SIZE, "RNUT": RNUT_DEPTH, "RING": RING_DEPTH,
                "FELLY": FELLY_OUTER - FELLY_INNER, "SOCKET": SOCKET_DEPTH}

#: the kit's colours per kind (the first is the default)
KIND_COLOURS = {
    "BOLT": ("red", "yellow", "blue", "green", "orange"),
    "CUBE": ("red", "yellow", "green", "blue"),
    "BAR": ("wood",),
    "RNUT": ("orange",),
    "RING": ("purple",),
    "FELLY": ("red",),
    "SOCKET": ("ivory",),
}

#: display colours, BGR
PALETTE = {
    "red": (40, 38, 205),
    "orange": (25, 125, 245),
    "yellow": (35, 215, 240),
    "green": (60, 165, 40),
    "blue": (200, 95, 25),
    "purple": (165, 60, 150),
    "wood": (110, 170, 218),
    "ivory": (200, 232, 244),
}
COLOURS = tuple(PALETTE)


@dataclass
class Shape:
    """Outline of a part in its local frame (mm).

    Attributes
    ----------
    kind : str
    polygons : list of (N, 2) arrays, filled (their union is the part)
    insets : list of (N, 2) arrays, drawn dark inside the part (holes, threads)
    features : dict name -> point (x, y) or list of points
    length : float, extent along the principal axis
    """
    kind: str
    polygons: list
    insets: list = field(default_factory=list)
    features: dict = field(default_factory=dict)
    length: float = 0.0


def _arc(cx, cy, rx, ry, a0, a1, n=12):
    t = np.radians(np.linspace(a0, a1, n))
    return np.stack([cx + rx * np.cos(t), cy + ry * np.sin(t)], axis=1)


def _circle(cx, cy, r, n=16):
    return _arc(cx, cy, r, r, 0, 360, n + 1)[:-1]


def _rounded_rect(x0, y0, x1, y1, r, n=5):
    r = min(r, (x1 - x0) / 2, (y1 - y0) / 2)
    return np.concatenate([
        _arc(x1 - r, y0 + r, r, r, -90, 0, n), _arc(x1 - r, y1 - r, r, r, 0, 90, n),
        _arc(x0 + r, y1 - r, r, r, 90, 180, n), _arc(x0 + r, y0 + r, r, r, 180, 270, n)])


def bolt_shape(shaft: float) -> Shape:
    """A bolt: a domed head above ``y = 0`` and the shaft of length ``shaft`` below it."""
    hw, hh, sw = BOLT_HEAD_WIDTH / 2, BOLT_HEAD_HEIGHT, BOLT_SHAFT_WIDTH / 2
    head = np.concatenate([_arc(0, -hh * 0.35, hw, hh * 0.65, 180, 360, 14),
                           [[hw, 0.0], [-hw, 0.0]]])
    shaft_poly = np.array([[-sw, -0.5], [sw, -0.5], [sw, shaft], [-sw, shaft]])
    return Shape("BOLT", [head, shaft_poly],
                 features={"head": (0.0, -hh / 2), "tip": (0.0, float(shaft)),
                           "axis": [(0.0, -hh), (0.0, float(shaft))]},
                 length=shaft + hh)


def bar_shape(holes: int, used=()) -> Shape:
    """A bar with ``holes`` holes at :data:`BAR_PITCH`; holes in ``used`` (0-based) are
    filled by a bolt and not drawn."""
    length = holes * BAR_PITCH
    w = BAR_WIDTH / 2
    outline = _rounded_rect(-length / 2, -w, length / 2, w, w, 7)
    xs = [(k - (holes - 1) / 2) * BAR_PITCH for k in range(holes)]
    insets = [_circle(x, 0.0, BAR_HOLE_RADIUS) for k, x in enumerate(xs) if k not in used]
    return Shape("BAR", [outline], insets,
                 features={"holes": [(x, 0.0) for x in xs],
                           "axis": [(-length / 2, 0.0), (length / 2, 0.0)]}, length=length)


def cube_shape() -> Shape:
    """A cube seen from above: a rounded square with its threaded top hole; the four
    side holes (slots 0..3) are the midpoints of the faces ``-y, +x, +y, -x``."""
    h = CUBE_SIZE / 2
    return Shape("CUBE", [_rounded_rect(-h, -h, h, h, 3.0)], [_circle(0, 0, CUBE_HOLE_RADIUS)],
                 features={"holes": [(0.0, -h), (h, 0.0), (0.0, h), (-h, 0.0)],
                           "centre": (0.0, 0.0), "axis": [(-h, 0.0), (h, 0.0)]},
                 length=CUBE_SIZE)


def rnut_shape() -> Shape:
    """A rhomb-nut: a rhombus, long diagonal across the bolt axis."""
    w, d = RNUT_WIDTH / 2, RNUT_DEPTH / 2
    return Shape("RNUT", [np.array([[0, -d], [w, 0], [0, d], [-w, 0]], float)],
                 features={"hole": (0.0, 0.0), "axis": [(-w, 0.0), (w, 0.0)]},
                 length=RNUT_WIDTH)


def ring_shape() -> Shape:
    """A ring (washer) seen slightly tilted: a flat ellipse across the bolt axis."""
    return Shape("RING", [_arc(0, 0, RING_WIDTH / 2, RING_DEPTH / 2, 0, 360, 25)[:-1]],
                 features={"hole": (0.0, 0.0),
                           "axis": [(-RING_WIDTH / 2, 0.0), (RING_WIDTH / 2, 0.0)]},
                 length=RING_WIDTH)


def felly_shape() -> Shape:
    """A felly (rim segment): an annular sector centred on the bolt axis."""
    mid = (FELLY_INNER + FELLY_OUTER) / 2
    a = FELLY_HALF_ANGLE

    def pts(r, a0, a1):
        t = np.radians(np.linspace(a0, a1, 15))
        return np.stack([r * np.sin(t), mid - r * np.cos(t)], axis=1)
    poly = np.concatenate([pts(FELLY_OUTER, -a, a), pts(FELLY_INNER, a, -a)])
    half = FELLY_OUTER * np.sin(np.radians(a))
    return Shape("FELLY", [poly], features={"hole": (0.0, 0.0), "axis": [(-half, 0.0), (half, 0.0)]},
                 length=2 * half)


def socket_shape() -> Shape:
    """A socket: a sleeve along the bolt axis with a collar on the head side."""
    w, d, c = SOCKET_WIDTH / 2, SOCKET_DEPTH / 2, SOCKET_COLLAR / 2
    body = np.array([[-w, -d], [w, -d], [w, d], [-w, d]], float)
    collar = np.array([[-c, -d], [c, -d], [c, -d + 3.5], [-c, -d + 3.5]], float)
    return Shape("SOCKET", [body, collar], features={"hole": (0.0, 0.0), "axis": [(0.0, -d), (0.0, d)]},
                 length=SOCKET_DEPTH)


def make_shape(kind: str, *, holes: int | None = None, shaft: float | None = None,
               used=()) -> Shape:
    """The :class:`Shape` of a part of ``kind``."""
    if kind == "BOLT":
        return bolt_shape(BOLT_LENGTHS[2] if shaft is None else shaft)
    if kind == "BAR":
        return bar_shape(5 if holes is None else holes, used)
    return {"CUBE": cube_shape, "RNUT": rnut_shape, "RING": ring_shape,
            "FELLY": felly_shape, "SOCKET": socket_shape}[kind]()


def bolt_length_for(carried: float, nut: str | None) -> float:
    """Shaft length of a bolt carrying ``carried`` mm of parts before its nut.

    A bolt ending in a cube gets the shortest standard length that reaches
    :data:`CUBE_ENGAGEMENT` into it (the rest is hidden in the cube); one ending in a
    rhomb-nut (or in nothing) is drawn exactly as long as its chain.

    >>> bolt_length_for(BAR_WIDTH, "CUBE")
    30.0
    """
    need = BOLT_NECK + carried
    if nut == "CUBE":
        need += CUBE_ENGAGEMENT
        for length in BOLT_LENGTHS:
            if length >= need:
                return length
        return float(np.ceil(need / 10.0) * 10.0)
    return float(need)


def transform(points, origin, e2) -> np.ndarray:
    """Map local points to a frame with origin ``origin`` and local ``y`` axis ``e2``
    (unit vector); local ``x`` is ``(e2[1], -e2[0])``."""
    p = np.asarray(points, float).reshape(-1, 2)
    e2 = np.asarray(e2, float)
    e1 = np.array([e2[1], -e2[0]])
    return np.asarray(origin, float) + p[:, :1] * e1 + p[:, 1:] * e2
