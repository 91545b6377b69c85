"""A pinhole camera looking at the table, and its projection matrix ``P_mm``.

The world is in millimetres with the table top at ``z = 0`` and ``z`` up. The camera sits
at ``elevation_deg`` above the table plane and ``azimuth_deg`` around ``z`` (0° on the +x
axis), ``distance_mm`` from the point it looks at, with the image's up direction towards
+z. Pixel coordinates are continuous: pixel ``(i, j)`` (column, row) covers
``[i, i+1) × [j, j+1)``, its centre is ``(i + 0.5, j + 0.5)``, ``u`` grows to the right and
``v`` downwards. ``P_mm`` maps homogeneous world points to pixels:
``u = (P·X)[0] / (P·X)[2]``, ``v = (P·X)[1] / (P·X)[2]`` (the convention of
``../shared/photos``).

Examples
--------
>>> cam = Camera(elevation_deg=90.0, azimuth_deg=0.0, distance_mm=300.0, width=640, height=480)
>>> [round(float(c), 6) for c in project(cam.P_mm(), [[0.0, 0.0, 0.0]])[0]]
[320.0, 240.0]
>>> cam.focal_px()
800.0
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Camera:
    """Look-at camera. ``target`` is the world point on the optical axis (mm)."""
    elevation_deg: float
    azimuth_deg: float
    distance_mm: float
    target: tuple = (0.0, 0.0, 0.0)
    focal_mm: float = 45.0
    sensor_mm: float = 36.0          # sensor width (the horizontal field of view)
    width: int = 640
    height: int = 480
    roll_deg: float = 0.0
    extra: dict = field(default_factory=dict)

    def eye(self) -> np.ndarray:
        """The camera centre in the world."""
        el, az = np.radians(self.elevation_deg), np.radians(self.azimuth_deg)
        d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        return np.asarray(self.target, float) + self.distance_mm * d

    def up(self) -> np.ndarray:
        """The world direction that appears upwards in the image (before roll): towards
        the far side of the table; for a camera straight above, towards the azimuth's
        opposite."""
        el, az = np.radians(self.elevation_deg), np.radians(self.azimuth_deg)
        if self.elevation_deg > 89.99:
            up = np.array([-np.cos(az), -np.sin(az), 0.0])
        else:
            up = np.array([0.0, 0.0, 1.0])
        if self.roll_deg:
            f = self.forward()
            r = np.radians(self.roll_deg)
            up = up * np.cos(r) + np.cross(f, up) * np.sin(r) + f * np.dot(f, up) * (1 - np.cos(r))
        return up

    def forward(self) -> np.ndarray:
        f = np.asarray(self.target, float) - self.eye()
        return f / np.linalg.norm(f)

    def fov_x_deg(self) -> float:
        return float(np.degrees(2 * np.arctan(self.sensor_mm / 2 / self.focal_mm)))

    def focal_px(self) -> float:
        return float(self.width * self.focal_mm / self.sensor_mm)

    def rotation(self) -> np.ndarray:
        """World → camera rotation; camera axes: x right, y down, z forward (OpenCV)."""
        f = self.forward()
        right = np.cross(f, self.up())
        right /= np.linalg.norm(right)
        down = np.cross(f, right)
        return np.stack([right, down, f])

    def K(self) -> np.ndarray:
        fp = self.focal_px()
        return np.array([[fp, 0.0, self.width / 2], [0.0, fp, self.height / 2], [0.0, 0.0, 1.0]])

    def P_mm(self) -> np.ndarray:
        """The 3×4 projection matrix, world millimetres → pixels."""
        R = self.rotation()
        t = -R @ self.eye()
        return self.K() @ np.hstack([R, t[:, None]])

    def to_truth(self) -> dict:
        """The truth file's ``camera`` object."""
        return {"elevation_deg": round(float(self.elevation_deg), 2),
                "azimuth_deg": round(float(self.azimuth_deg) % 360.0, 2),
                "distance_mm": round(float(self.distance_mm), 1),
                "focal_mm": float(self.focal_mm), "sensor_mm": float(self.sensor_mm),
                "target_mm": [round(float(c), 2) for c in self.target],
                "roll_deg": round(float(self.roll_deg), 2),
                "P_mm": [[round(float(x), 6) for x in row] for row in self.P_mm()]}


def project(P, points) -> np.ndarray:
    """Pixels (N, 2) of world points (N, 3) under the 3×4 matrix ``P``."""
    X = np.asarray(points, float).reshape(-1, 3)
    h = X @ np.asarray(P, float)[:, :3].T + np.asarray(P, float)[:, 3]
    return h[:, :2] / h[:, 2:3]


def fit_distance(cam: Camera, points, margin: float = 0.08) -> float:
    """The distance at which all ``points`` (world mm) project inside the image, keeping
    ``margin`` (a fraction of each side) free; the camera's direction and target stay."""
    pts = np.asarray(points, float).reshape(-1, 3)
    lo, hi = 1.0, 1e5
    for _ in range(60):           # bisection on the distance (projection is monotone in it)
        mid = (lo * hi) ** 0.5
        c = Camera(cam.elevation_deg, cam.azimuth_deg, mid, cam.target, cam.focal_mm,
                   cam.sensor_mm, cam.width, cam.height, cam.roll_deg)
        R = c.rotation()
        z = (pts - c.eye()) @ R[2]
        ok = bool(np.all(z > 1.0))
        if ok:
            uv = project(c.P_mm(), pts)
            mx, my = margin * cam.width, margin * cam.height
            ok = bool(np.all((uv[:, 0] >= mx) & (uv[:, 0] <= cam.width - mx)
                             & (uv[:, 1] >= my) & (uv[:, 1] <= cam.height - my)))
        if ok:
            hi = mid
        else:
            lo = mid
    return hi
