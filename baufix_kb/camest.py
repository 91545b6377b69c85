"""A camera for a photograph that comes without one (``ernest analyze IMAGE --kb baufix``
with no ``--camera``): the geometry of oblique views (:mod:`baufix_kb.photogeom`) needs a
projection matrix to measure bars in millimetres, to tell parts apart by size and to choose
bolt axes on the table.

One view of a few small parts does not fix a camera. What it does fix well enough is the
scale: every part of the kit has a known size, so the areas of the labelled regions say how
far away the table is. The rest is assumed, and the assumptions are those a tripod over a
table gives (docs/vision.md, *A camera estimated from the parts*):

- a lens of :data:`FOCAL_PER_WIDTH` times the image width (45 mm on a 36 mm sensor, a
  normal lens), the principal point at the image centre, square pixels, no roll;
- an elevation of :data:`ELEVATION_DEG` (the middle of the 40–90° that photographs of
  assemblies on a table are taken at). On the tuning renders, the detector's results with
  the true camera and with the true one at 60° elevation are the same
  (``benchmarks/photos.py``); a wrong distance costs more;
- the distance: the one at which the regions' areas, measured on the table at the height
  of a part's centre (:func:`baufix_kb.photogeom.area_mm2`), are those of the parts they are
  labelled as (:data:`AREA_MM2`, medians over renders the segmenter was not tuned on;
  ``tools/camera_sizes.py``). The median over the regions of the ratio decides, each region
  weighted by its label's confidence and by how well its kind's area is known
  (:data:`AREA_SPREAD`). Pieces of a part (a region under :data:`PIECE_FRACTION` of the
  largest of its label) are left out: they would push the table away.

The world frame is the table (``z = 0``, ``z`` up) with the camera on the ``-y`` side, so
image right is world ``+x``. Only directions and distances on the table matter to detection,
so the azimuth is free.

Examples
--------
>>> from baufix_kb.viewcam import px_per_mm
>>> regions = [{"label": "CUBE", "center": [320.0, 240.0], "area": AREA_MM2["CUBE"] * 4.0}]
>>> cam = estimate_camera({"image": {"width": 640, "height": 480}, "regions": regions})
>>> round(cam.elevation_deg), round(px_per_mm(cam.P_mm(), [320.0, 240.0], 10.0), 2)
(60, 2.0)
>>> estimate_camera({"image": {"width": 640, "height": 480}, "regions": []}) is None
True
"""
from __future__ import annotations

import math

import numpy as np

from .photo.camera import Camera
from .photogeom import area_mm2

#: the assumed focal length in pixels per pixel of image width (45 mm over 36 mm)
FOCAL_PER_WIDTH = 45.0 / 36.0
#: the assumed camera elevation (degrees above the table)
ELEVATION_DEG = 60.0
#: per label, the median area (mm² on the table at a part's centre height, 10 mm) of the photo
#: segmenter's regions of that label, over renders with their true cameras
#: (``python tools/camera_sizes.py``; seeds 9 600 000+ and 9 700 000+, presets a, b, c)
AREA_MM2 = {"BOLT": 330.0, "CUBE": 1070.0, "BAR": 880.0, "RNUT": 280.0, "RING": 90.0,
            "FELLY": 750.0, "SOCKET": 310.0}
#: per label, the spread of log(area / AREA_MM2) (half the interquartile range) over those
#: renders: a region's weight in the median is 1 / spread²
AREA_SPREAD = {"BOLT": 0.57, "CUBE": 0.23, "BAR": 0.72, "RNUT": 0.48, "RING": 0.4,
               "FELLY": 0.11, "SOCKET": 0.38}
#: a region smaller than this fraction of the largest region of its label is a piece of a
#: part (a bar in three regions), not a part
PIECE_FRACTION = 0.1
#: distances the estimate is kept within (mm)
DISTANCE_MM = (80.0, 5000.0)


def camera_at(distance_mm: float, width: int, height: int,
              elevation_deg: float = ELEVATION_DEG) -> Camera:
    """The assumed camera (module docstring) at ``distance_mm`` from the table point it
    looks at."""
    return Camera(elevation_deg, 270.0, float(distance_mm), (0.0, 0.0, 0.0),
                  focal_mm=FOCAL_PER_WIDTH * 36.0, sensor_mm=36.0, width=int(width),
                  height=int(height))


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    order = np.argsort(values, kind="stable")
    v, w = values[order], weights[order]
    c = np.cumsum(w)
    return float(v[int(np.searchsorted(c, c[-1] / 2.0))])


def estimate_camera(data: dict, rounds: int = 4) -> Camera | None:
    """The camera of a photograph's regions (module docstring), or None when no region is
    of a kind whose size is known."""
    img = data.get("image") or {}
    width, height = int(img.get("width") or 0), int(img.get("height") or 0)
    regions = [r for r in data.get("regions", ())
               if r.get("label") in AREA_MM2 and float(r.get("area") or 0) > 0 and r.get("center")]
    largest: dict[str, float] = {}
    for r in regions:
        largest[r["label"]] = max(largest.get(r["label"], 0.0), float(r["area"]))
    regions = [r for r in regions if float(r["area"]) >= PIECE_FRACTION * largest[r["label"]]]
    if width <= 0 or height <= 0 or not regions:
        return None
    weights = np.array([max(float(r.get("confidence", 1.0)), 1e-3) / AREA_SPREAD[r["label"]] ** 2
                        for r in regions])
    d = 0.5 * (DISTANCE_MM[0] * DISTANCE_MM[1]) ** 0.5
    for _ in range(rounds):   # areas go with 1/d² near the centre; perspective moves that a little
        P = camera_at(d, width, height).P_mm()
        logs = np.array([math.log(area_mm2(r, P) / AREA_MM2[r["label"]]) for r in regions])
        d = float(np.clip(d * math.exp(-_weighted_median(logs, weights) / 2.0), *DISTANCE_MM))
    return camera_at(d, width, height)
