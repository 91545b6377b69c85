"""Poses, virtual mating features and boxes of pieces of furniture (thesis 3.4.2).

Small pure functions over numbers and numpy arrays. Object coordinates: ``x`` forward (a
chair faces ``+x``), ``y`` to the left, ``z`` up, origin at the centre of the object's
footprint on the floor. A pose is a position (the origin in world coordinates) and a yaw
(degrees, counter-clockwise about ``z``).

Examples
--------
>>> to_world([1.0, 0.0, 0.5], position=[2.0, 0.0, 0.0], yaw=90.0)
[2.0, 1.0, 0.5]
>>> round(feature_distance([0, 0, 0], [0.3, 0.4, 0]), 6)
0.5
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def rotation(yaw: float) -> np.ndarray:
    """The 3x3 rotation about ``z`` by ``yaw`` degrees (counter-clockwise seen from above)."""
    a = math.radians(yaw)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def to_world(point: Sequence[float], position: Sequence[float], yaw: float,
             scale: Sequence[float] = (1.0, 1.0, 1.0)) -> list[float]:
    """A point in object coordinates (scaled per axis by ``scale``) in world coordinates,
    rounded to 1e-9 so that results are reproducible across platforms."""
    p = np.asarray(point, dtype=float) * np.asarray(scale, dtype=float)
    w = rotation(yaw) @ p + np.asarray(position, dtype=float)
    return [round(float(v), 9) + 0.0 for v in w]


def feature_distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Euclidean distance in R^3 between two virtual mating features (thesis 3.4.2 uses
    exactly this measure)."""
    return float(math.dist(a, b))


def box_corners(position: Sequence[float], yaw: float, size: Sequence[float]) -> np.ndarray:
    """The 8 corners (8x3 array) of an object's bounding box in world coordinates; corners
    0-3 are the bottom face counter-clockwise from (-x, -y), 4-7 the top face above them."""
    lx, ly, lz = float(size[0]) / 2, float(size[1]) / 2, float(size[2])
    local = np.array([[-lx, -ly, 0], [lx, -ly, 0], [lx, ly, 0], [-lx, ly, 0],
                      [-lx, -ly, lz], [lx, -ly, lz], [lx, ly, lz], [-lx, ly, lz]], dtype=float)
    return local @ rotation(yaw).T + np.asarray(position, dtype=float)


#: the 6 faces of :func:`box_corners` as corner indexes (bottom, top, 4 sides)
BOX_FACES = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))
#: the 12 edges of :func:`box_corners`
BOX_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7))
