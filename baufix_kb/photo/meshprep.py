"""From a :class:`~baufix_kb.scene3d.model.Mesh` to what a renderer needs: world positions,
smooth normals that keep sharp edges (a crease angle), and texture coordinates.

Vertices are split per face corner, so a cube keeps flat faces while a bolt's shaft and a
bar's round ends shade smoothly. Texture coordinates are a box projection in the part's own
frame: a face takes the two part axes its normal is most perpendicular to, in millimetres;
``grain_axis`` (the part's longest axis, for wood) always maps to ``u`` when it lies in the
face.

Examples
--------
>>> import numpy as np
>>> v = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
>>> f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
>>> pos, nrm, uv, faces = prepare(v, f, np.eye(4))
>>> pos.shape, nrm.shape, uv.shape, faces.shape
((12, 3), (12, 3), (12, 2), (4, 3))
>>> bool(np.allclose(np.linalg.norm(nrm, axis=1), 1))
True
"""
from __future__ import annotations

import numpy as np

CREASE_DEG = 35.0


def face_normals(v, f):
    """Area-weighted (unnormalised) face normals."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return np.cross(b - a, c - a)


def crease_normals(v, f, crease_deg: float = CREASE_DEG) -> np.ndarray:
    """One normal per face corner (3·M, 3): the mean of the normals of the faces around the
    corner's vertex that bend less than ``crease_deg`` from its face, weighted by their
    angles at the vertex (so a triangulation's diagonals do not tilt it)."""
    fn = face_normals(v, f)
    area = np.linalg.norm(fn, axis=1)
    fu = fn / np.maximum(area, 1e-12)[:, None]
    cv = f.ravel()
    cf = np.repeat(np.arange(len(f)), 3)
    order = np.argsort(cv, kind="stable")
    counts = np.bincount(cv, minlength=len(v))
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = counts[cv]                                   # group size of each corner's vertex
    c_idx = np.repeat(np.arange(len(cv)), k)
    offs = np.arange(len(c_idx)) - np.repeat(np.cumsum(k) - k, k)
    partner = order[start[cv[c_idx]] + offs]
    keep = np.einsum("ij,ij->i", fu[cf[c_idx]], fu[cf[partner]]) > np.cos(np.radians(crease_deg))
    tri = v[f]                                           # (M, 3, 3)
    e1 = np.roll(tri, -1, axis=1) - tri
    e2 = np.roll(tri, 1, axis=1) - tri
    cosang = np.einsum("ijk,ijk->ij", e1, e2) / np.maximum(
        np.linalg.norm(e1, axis=2) * np.linalg.norm(e2, axis=2), 1e-12)
    angle = np.arccos(np.clip(cosang, -1, 1)).ravel()   # per corner
    out = np.zeros((len(cv), 3))
    np.add.at(out, c_idx[keep], fu[cf[partner[keep]]] * angle[partner[keep]][:, None])
    norm = np.linalg.norm(out, axis=1)
    bad = norm < 1e-12
    out[bad] = fu[cf[bad]]
    norm[bad] = 1.0
    return out / norm[:, None]


def box_uv(local_v, f, local_normals, grain_axis: int | None = None) -> np.ndarray:
    """Per-corner texture coordinates (3·M, 2) in millimetres (box projection)."""
    fn = face_normals(local_v, f)
    dom = np.argmax(np.abs(fn), axis=1)
    corners = local_v[f.ravel()]
    dom_c = np.repeat(dom, 3)
    if grain_axis is None:
        pairs = {0: (1, 2), 1: (0, 2), 2: (0, 1)}
    else:
        g = grain_axis
        others = [a for a in range(3) if a != g]
        pairs = {g: (others[0], others[1])}
        for a in others:
            pairs[a] = (g, [o for o in others if o != a][0])
    uv = np.zeros((len(corners), 2))
    for axis, (i, j) in pairs.items():
        sel = dom_c == axis
        uv[sel, 0] = corners[sel, i]
        uv[sel, 1] = corners[sel, j] + 1000.0 * axis      # faces of different axes differ
    return uv


def prepare(vertices, faces, pose, grain_axis: int | None = None, crease_deg: float = CREASE_DEG):
    """World positions, normals, uv (mm) per face corner, and the faces indexing them."""
    v = np.asarray(vertices, float)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    pose = np.asarray(pose, float)
    n_local = crease_normals(v, f, crease_deg)
    uv = box_uv(v, f, n_local, grain_axis)
    pos = v[f.ravel()] @ pose[:3, :3].T + pose[:3, 3]
    nrm = n_local @ pose[:3, :3].T
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-12)[:, None]
    return pos, nrm, uv, np.arange(len(pos)).reshape(-1, 3)


def longest_axis(vertices) -> int:
    """The part-frame axis along which the mesh is longest (a bar's grain)."""
    v = np.asarray(vertices, float)
    return int(np.argmax(v.max(axis=0) - v.min(axis=0)))
