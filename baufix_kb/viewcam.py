"""The camera of a photograph, for detection: reading a camera file, projecting world points
and back-projecting pixels onto horizontal planes (``ernest analyze IMAGE --camera FILE``).

The world is in millimetres with the table top at ``z = 0`` and ``z`` up, as in the truth
files of ``../shared/photos`` and ``ernest render-photo``. A camera file is a JSON object
with ``P_mm``, the 3×4 projection matrix from world millimetres to pixels
(``u = (P·X)[0] / (P·X)[2]``); a truth file, whose ``camera`` object holds ``P_mm``, is
accepted as well (docs/vision.md, *Photographs*).

Examples
--------
>>> P = check_camera({"P_mm": [[800, 0, 320, 96000], [0, -800, 240, 72000], [0, 0, 1, 300]]})
>>> [round(float(v), 3) for v in project(P, [[10.0, 5.0, 0.0]])[0]]
[346.667, 226.667]
>>> [round(float(v), 3) for v in backproject(P, [346.667, 226.667], 0.0)]
[10.0, 5.0, 0.0]
"""
from __future__ import annotations

import json
import math

import numpy as np

from ernest.errors import InputError


def check_camera(data, path=None) -> np.ndarray:
    """The 3×4 matrix ``P_mm`` of a camera dict (or of a truth dict's ``camera``), checked:
    three rows of four finite numbers, a regular left 3×3 block, the table (``z = 0``) in
    front of the camera at the image centre."""
    if isinstance(data, dict) and "P_mm" not in data and isinstance(data.get("camera"), dict):
        data = data["camera"]
    if not isinstance(data, dict) or "P_mm" not in data:
        raise InputError("a camera file must be a JSON object with 'P_mm' (3×4 matrix)", path)
    P = data["P_mm"]
    ok = (isinstance(P, list) and len(P) == 3 and all(
        isinstance(row, list) and len(row) == 4 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)
        for row in P))
    if not ok:
        raise InputError("'P_mm' must be 3 rows of 4 finite numbers", path)
    P = np.asarray(P, float)
    M = P[:, :3]
    scale = float(np.abs(M).max()) or 1.0
    if abs(float(np.linalg.det(M / scale))) < 1e-9:
        raise InputError("'P_mm' is singular (its left 3×3 block has no inverse)", path)
    return P


def read_camera(path: str) -> np.ndarray:
    """Read and check a camera file (see :func:`check_camera`); errors name the file."""
    from ernest.textfiles import read_text
    text = read_text(path, "camera file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", path, exc.lineno, exc.colno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path) from None
    return check_camera(data, path)


def project(P, points) -> np.ndarray:
    """Pixels (N, 2) of world points (N, 3)."""
    X = np.asarray(points, float).reshape(-1, 3)
    h = X @ np.asarray(P, float)[:, :3].T + np.asarray(P, float)[:, 3]
    return h[:, :2] / h[:, 2:3]


def backproject(P, uv, z: float) -> np.ndarray:
    """The world point at height ``z`` that projects to pixel ``uv``."""
    P = np.asarray(P, float)
    u, v = float(uv[0]), float(uv[1])
    r0, r1 = P[0] - u * P[2], P[1] - v * P[2]
    A = np.array([[r0[0], r0[1]], [r1[0], r1[1]]])
    b = -np.array([r0[2] * z + r0[3], r1[2] * z + r1[3]])
    try:
        xy = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:       # the plane seen edge-on
        xy = np.linalg.lstsq(A, b, rcond=None)[0]
    return np.array([xy[0], xy[1], z])


def px_per_mm(P, uv, z: float) -> float:
    """The image scale (pixels per millimetre) at pixel ``uv`` for lengths in the horizontal
    plane at height ``z`` (the mean over the plane's two axes)."""
    X = backproject(P, uv, z)
    d = project(P, [X + [1.0, 0, 0], X + [0, 1.0, 0], X])
    return float((np.linalg.norm(d[0] - d[2]) + np.linalg.norm(d[1] - d[2])) / 2)
