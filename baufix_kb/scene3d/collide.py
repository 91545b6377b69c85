"""Interpenetration of placed parts: surface samples of one part tested against the other's
solid.

Each part's surface is sampled (area-weighted, a fixed seed, about
:data:`SAMPLES_PER_MM2` points per mm² plus the mesh vertices), and every sample is moved
:data:`INSET` mm into its own part along the face normal. Two parts interpenetrate when
samples of one lie in the other's solid (its exact inside test, holes excluded, see
:mod:`.meshes`). Parts that only touch (a bolt head on a bar, a nut on a cube face, a
shaft in a hole, which is wider than the shaft) do not count: their surfaces meet, the
inset samples stay outside. The result is the sampled surface area (mm²) of each part
that lies inside the other.

:func:`winding_number` is the mesh-only test (generalised winding number), used to check
the inside tests against the meshes.

Examples
--------
>>> from .meshes import part_geometry
>>> cube = part_geometry("CUBE")
>>> a = np.eye(4); b = np.eye(4); b[0, 3] = 20.0          # 26 mm cubes 20 mm apart
>>> round(penetration(cube, a, cube, b)) > 0
True
>>> b[0, 3] = 26.0                                       # face to face: touching only
>>> penetration(cube, a, cube, b)
0.0
"""
from __future__ import annotations

import numpy as np

from .model import Mesh

INSET = 0.2
SAMPLES_PER_MM2 = 0.5


def winding_number(mesh: Mesh, points) -> np.ndarray:
    """Generalised winding number of ``points`` (N, 3) with respect to a closed mesh:
    about 1 inside, 0 outside (Jacobson et al. 2013; the solid angle of every triangle)."""
    p = np.asarray(points, float).reshape(-1, 3)
    tri = np.asarray(mesh.vertices, float)[np.asarray(mesh.faces)]
    out = np.zeros(len(p))
    for s in range(0, len(p), 256):
        q = p[s:s + 256, None, None, :]
        d = tri[None, :, :, :] - q                          # (n, F, 3, 3)
        ln = np.linalg.norm(d, axis=-1)
        a, b, c = d[..., 0, :], d[..., 1, :], d[..., 2, :]
        det = np.einsum("...i,...i->...", a, np.cross(b, c))
        la, lb, lc = ln[..., 0], ln[..., 1], ln[..., 2]
        den = la * lb * lc + np.einsum("...i,...i->...", a, b) * lc + \
            np.einsum("...i,...i->...", b, c) * la + np.einsum("...i,...i->...", c, a) * lb
        out[s:s + 256] = (2 * np.arctan2(det, den)).sum(axis=1) / (4 * np.pi)
    return out


_CACHE: dict = {}


def _compute_samples(geometry):
    mesh = geometry.mesh
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.faces)
    tri = v[f]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(nrm, axis=1)
    nrm = nrm / np.maximum(area2, 1e-12)[:, None]
    area = area2 / 2
    rng = np.random.default_rng(12345)
    n = int(np.ceil(area.sum() * SAMPLES_PER_MM2))
    idx = rng.choice(len(f), size=n, p=area / area.sum())
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    t = tri[idx]
    pts = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + w[:, None] * (t[:, 2] - t[:, 0])
    # vertices, moved inwards along the mean normal of their faces
    vn = np.zeros_like(v)
    np.add.at(vn, f.ravel(), np.repeat(nrm * area[:, None], 3, axis=0))
    vn /= np.maximum(np.linalg.norm(vn, axis=1), 1e-12)[:, None]
    per = area.sum() / (n + len(v))
    return np.concatenate([pts, v]), np.concatenate([nrm[idx], vn]), per


def samples(geometry, inset: float = INSET):
    """Surface samples of a part (its frame) moved ``inset`` mm inwards, and the area
    (mm²) one stands for."""
    hit = _CACHE.get(id(geometry))
    if hit is None or hit[0] is not geometry:
        hit = _CACHE[id(geometry)] = (geometry, _compute_samples(geometry), {})
    pts, nrm, per = hit[1]
    if inset not in hit[2]:
        hit[2][inset] = pts - inset * nrm
    return hit[2][inset], per


def _aabb(geometry, pose):
    v = np.asarray(geometry.mesh.vertices, float)
    w = v @ pose[:3, :3].T + pose[:3, 3]
    return w.min(axis=0), w.max(axis=0)


def _tree(geometry):
    from scipy.spatial import cKDTree
    hit = _CACHE.get(("tree", id(geometry)))
    if hit is None or hit[0] is not geometry:
        samples(geometry)
        pts = _CACHE[id(geometry)][1][0]          # the samples on the surface
        hit = _CACHE[("tree", id(geometry))] = (geometry, cKDTree(pts))
    return hit[1]


def depth(geometry, points) -> np.ndarray:
    """Distance (mm) of points (part frame) to the part's surface, from its surface samples
    (an overestimate by up to about a sample spacing, 1 mm)."""
    return _tree(geometry).query(np.asarray(points, float).reshape(-1, 3))[0]


def penetration(ga, pose_a, gb, pose_b, box_a=None, box_b=None, tol: float = 0.0) -> float:
    """Surface area (mm²) of each part that lies in the other, summed; 0.0 if they do not
    interpenetrate. With ``tol`` > 0 only samples deeper than ``tol`` mm in the other part
    count (:func:`depth`)."""
    lo_a, hi_a = box_a if box_a is not None else _aabb(ga, pose_a)
    lo_b, hi_b = box_b if box_b is not None else _aabb(gb, pose_b)
    if (lo_a > hi_b + 1e-9).any() or (lo_b > hi_a + 1e-9).any():
        return 0.0
    total = 0.0
    for g1, p1, g2, p2, lo, hi in ((ga, pose_a, gb, pose_b, lo_b, hi_b),
                                   (gb, pose_b, ga, pose_a, lo_a, hi_a)):
        pts, per = samples(g1)
        w = pts @ p1[:3, :3].T + p1[:3, 3]
        keep = ((w >= lo) & (w <= hi)).all(axis=1)
        if not keep.any():
            continue
        rel = (w[keep] - p2[:3, 3]) @ p2[:3, :3]
        inside = g2.inside(rel)
        if tol > 0 and inside.any():
            inside[inside] = depth(g2, rel[inside]) > tol
        total += float(np.count_nonzero(inside)) * per
    return total
