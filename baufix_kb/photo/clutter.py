"""Things on the table that are not baufix parts: coins, paper scraps, a pencil, an eraser.

They are rendered like everything else but belong to the background (0 in the mask), and
they keep clear of the parts (at least ``CLEARANCE_MM`` between footprints). Positions are
drawn inside the camera's view of the table.

Examples
--------
>>> import numpy as np
>>> from baufix_kb.photo.camera import Camera
>>> cam = Camera(60.0, 0.0, 400.0, width=160, height=120)
>>> items = place_clutter(np.random.default_rng(0), cam, [], 3)
>>> len(items), {i["kind"] for i in items} <= set(KINDS)
(3, True)
"""
from __future__ import annotations

import numpy as np

KINDS = ("coin", "paper", "pencil", "eraser")
CLEARANCE_MM = 12.0


def _box(sx, sy, sz):
    v = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (0.0, 1.0)]) * [sx, sy, sz]
    f = np.array([[0, 3, 1], [0, 2, 3], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4], [2, 6, 7],
                  [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])
    return v, f


def _prism(r, h, n):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    v = np.concatenate([np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, h)], [[0, 0, 0], [0, 0, h]]])
    f = []
    for i in range(n):
        j = (i + 1) % n
        f += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return v, np.array(f)


def _outward(v, f):
    """Faces of a convex mesh turned to face away from its centroid."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    inward = np.einsum("ij,ij->i", n, (a + b + c) / 3 - v.mean(axis=0)) < 0
    f = f.copy()
    f[inward] = f[inward][:, ::-1]
    return f


def clutter_mesh(kind: str, rng):
    """(vertices, faces, bsdf dict, footprint radius mm) of a clutter object in its own
    frame, resting on z = 0."""
    if kind == "coin":
        r = float(rng.uniform(9, 13))
        v, f = _prism(r, float(rng.uniform(1.4, 2.2)), 40)
        tint = [(0.95, 0.64, 0.54), (0.91, 0.78, 0.42), (0.85, 0.85, 0.85)][int(rng.integers(3))]
        bsdf = {"type": "roughconductor", "distribution": "ggx", "alpha": float(rng.uniform(0.15, 0.35)),
                "specular_reflectance": {"type": "rgb", "value": list(tint)}}
        return v, f, bsdf, r
    if kind == "paper":
        sx, sy = float(rng.uniform(30, 70)), float(rng.uniform(20, 50))
        v, f = _box(sx, sy, 0.3)
        g = float(rng.uniform(0.7, 0.85))
        bsdf = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [g, g, g * rng.uniform(0.9, 1.0)]}}
        return v, f, bsdf, 0.5 * float(np.hypot(sx, sy))
    if kind == "pencil":
        length = float(rng.uniform(90, 170))
        v, f = _prism(3.6, length, 6)
        v = v[:, [2, 0, 1]] - [length / 2, 0, -3.6]          # lying along x
        col = [(0.85, 0.6, 0.05), (0.1, 0.3, 0.1), (0.6, 0.05, 0.05), (0.05, 0.05, 0.05)][int(rng.integers(4))]
        bsdf = {"type": "roughplastic", "distribution": "ggx", "alpha": 0.2,
                "diffuse_reflectance": {"type": "rgb", "value": list(col)}}
        return v, f, bsdf, length / 2
    sx, sy, sz = float(rng.uniform(30, 50)), float(rng.uniform(15, 22)), float(rng.uniform(7, 11))
    v, f = _box(sx, sy, sz)
    col = [(0.85, 0.55, 0.55), (0.85, 0.85, 0.8), (0.3, 0.45, 0.8)][int(rng.integers(3))]
    bsdf = {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(col)}}
    return v, f, bsdf, 0.5 * float(np.hypot(sx, sy))


def _footprints(parts):
    out = []
    for p in parts:
        xy = p.world_vertices()[:, :2]
        c = (xy.min(0) + xy.max(0)) / 2
        out.append((c, float(np.linalg.norm(xy - c, axis=1).max())))
    return out


def place_clutter(rng, camera, parts, count: int) -> list:
    """Up to ``count`` clutter objects: dicts with ``kind``, ``center_mm``, ``angle_deg``,
    ``radius_mm`` and the mesh (``vertices`` in the world, ``faces``) and ``bsdf``."""
    P = camera.P_mm()
    H = np.linalg.inv(P[:, [0, 1, 3]])                    # pixels -> table plane
    taken = _footprints(parts)
    items = []
    for _ in range(count * 20):
        if len(items) >= count:
            break
        kind = KINDS[int(rng.integers(len(KINDS)))]
        v, f, bsdf, radius = clutter_mesh(kind, rng)
        f = _outward(v, f)
        uv = np.array([rng.uniform(0.1, 0.9) * camera.width, rng.uniform(0.1, 0.9) * camera.height, 1.0])
        xy = H @ uv
        xy = xy[:2] / xy[2]
        if any(np.linalg.norm(xy - c) < r + radius + CLEARANCE_MM for c, r in taken):
            continue
        a = float(rng.uniform(0, 2 * np.pi))
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        world = v @ R.T + [xy[0], xy[1], 0.0]
        taken.append((xy, radius))
        items.append({"kind": kind, "center_mm": [round(float(xy[0]), 2), round(float(xy[1]), 2), 0.0],
                      "angle_deg": round(float(np.degrees(a)), 1), "radius_mm": round(radius, 1),
                      "vertices": world, "faces": f, "bsdf": bsdf})
    return items
