"""Closed triangle meshes of the baufix parts, with their mating features and an exact
inside test.

Pure numpy. Every part is built from three constructions that give closed, consistently
oriented (outward) surfaces by design: a *revolved* profile (bolts, rings, sockets), an
*extruded* planar region with holes (bars, rhomb-nuts, and the felly, whose extruded strip
is then bent onto its rim), and the cube, a bevelled shell whose six face holes are
tunnels into a small central cavity (so every cube hole goes through, a bolt can pass a
cube, and bolts in neighbouring holes meet only in the cavity).

Sizes (mm) are those of ``/work/shared/photos/README.md`` and ``docs/baufix-parts.md``
(section *3-D*): bolt shaft Ø7 with a helical thread, domed slotted head Ø18 or hex head
20 across corners; cube 26 bevelled; bar section 16 × 8 with holes at a pitch of 20,
round ends and rounded long edges (r 1.5; its inside test keeps the sharp box);
rhomb-nut diagonals 24 × 14, 10 thick; ring Ø18 × 4; felly an annulus sector radii 38–48
over ±28°, 12 high; socket a sleeve Ø12 with a collar Ø16, 14 long. Holes are
Ø7.5, a little wider than the shaft, so a bolt in a hole touches nothing.

Part frames: every part's mounting hole axis is its local ``z``. A bolt's axis runs from
the head to the tip along ``+z``; its origin is the middle of its total length. A bar's
long axis is ``x``, its width ``y`` (16), its thickness ``z`` (8); hole ``k`` is at
``x = (k - (n-1)/2) * 20``. A cube's slots 0..3 face ``-y, +x, +y, -x`` (as in the flat
layout), holes 4 and 5 face ``+z`` and ``-z``. A felly's wheel centre lies at
``(0, 0, -43)``: a bolt through it points away from the wheel centre, its head on the
concave side.

Examples
--------
>>> g = part_geometry("BAR", holes=3)
>>> check_closed(g.mesh)
>>> round(float(np.ptp(g.mesh.vertices[:, 0])), 1), round(float(np.ptp(g.mesh.vertices[:, 1])), 1)
(60.0, 16.0)
>>> sorted(g.features)[:2]
['hole0', 'hole1']
>>> bool(g.inside(np.array([[0.0, 6.0, 0.0], [0.0, 0.0, 0.0]]))[0])
True
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from matplotlib.path import Path as _MplPath

from .model import Mesh

# ------------------------------------------------------------------ proportions (mm)
SHAFT_RADIUS = 3.5            # thread crest
THREAD_CORE = 3.0
THREAD_PITCH = 2.5
HOLE_RADIUS = 3.75            # every hole: a shaft passes it without touching
HEAD_RADIUS = 9.0             # domed head Ø18
HEAD_HEIGHT = 8.0
HEX_CORNER_RADIUS = 10.0      # hex head 20 across corners
SLOT_WIDTH = 2.4
SLOT_DEPTH = 2.5
CUBE_SIZE = 26.0
CUBE_BEVEL = 2.0
CUBE_CAVITY = 5.5             # half size of the central cavity the six holes open into
BAR_WIDTH = 16.0
BAR_THICKNESS = 8.0
#: the radius of a bar's rounded edges (the kit's bars and the reference photographs have
#: them; between two bars side by side they leave a dark groove)
BAR_BEVEL = 1.5
BAR_PITCH = 20.0
RNUT_LONG = 24.0
RNUT_SHORT = 14.0
RNUT_THICKNESS = 10.0
RING_OUTER = 9.0
RING_THICKNESS = 4.0
FELLY_INNER = 38.0
FELLY_OUTER = 48.0
FELLY_HALF_ANGLE = 28.0       # degrees
FELLY_HEIGHT = 12.0
FELLY_HOLE = 4.2              # in arc length: the hole is still > 3.5 wide at the inner rim
SOCKET_RADIUS = 6.0
SOCKET_COLLAR_RADIUS = 8.0
SOCKET_COLLAR = 3.5
SOCKET_LENGTH = 14.0

#: extent of a part along the bolt that carries it (bars are crossed through their
#: thickness, fellies radially)
AXIAL_EXTENT = {"BAR": BAR_THICKNESS, "CUBE": CUBE_SIZE, "RNUT": RNUT_THICKNESS,
                "RING": RING_THICKNESS, "FELLY": FELLY_OUTER - FELLY_INNER,
                "SOCKET": SOCKET_LENGTH}
#: how deep a bolt reaches into the cube that ends its chain (it stops short of the axis
#: of a bolt in a neighbouring hole: 13 - 8 = 5 > 3.5)
CUBE_REACH = 8.0
#: the least a bolt reaches into the cube it ends in, and the kit's shaft lengths
CUBE_ENGAGEMENT = 6.0
BOLT_LENGTHS = (20.0, 30.0, 40.0, 50.0, 60.0, 70.0)

_N = 48                       # angular resolution of round things


@dataclass
class PartGeometry:
    """A part's mesh in its own frame, its mating features and an inside test.

    ``features`` maps a name (``head``, ``tip``, ``hole0`` ...) to ``(point, axis)``: a
    point of the part frame and a unit direction (a hole's axis, a bolt's axis from head to
    tip). ``inside(points)`` says which points (N, 3) lie in the solid (holes excluded).
    ``info`` holds the rest (``length_mm``, ``hex_head``, ``holes``).
    """
    kind: str
    mesh: Mesh
    features: dict
    inside: object
    info: dict = field(default_factory=dict)


# ------------------------------------------------------------------ mesh checks

def edge_problems(mesh: Mesh) -> list:
    """Directed edges that are not matched by exactly one opposite edge (empty for a
    closed, consistently oriented surface)."""
    f = np.asarray(mesh.faces)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1
    key = e[:, 0].astype(np.int64) * n + e[:, 1]
    rev = e[:, 1].astype(np.int64) * n + e[:, 0]
    uniq, counts = np.unique(key, return_counts=True)
    bad = set(uniq[counts != 1].tolist())
    present = set(uniq.tolist())
    bad |= {int(r) for r in rev if int(r) not in present}
    return sorted((k // n, k % n) for k in bad)


def volume(mesh: Mesh) -> float:
    """Signed volume (positive for outward-oriented closed meshes)."""
    v = np.asarray(mesh.vertices, float)[np.asarray(mesh.faces)]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def centroid(mesh: Mesh) -> np.ndarray:
    """Centre of mass of the solid (uniform density)."""
    v = np.asarray(mesh.vertices, float)[np.asarray(mesh.faces)]
    vol = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])) / 6.0
    return (vol[:, None] * v.sum(axis=1) / 4.0).sum(axis=0) / vol.sum()


def check_closed(mesh: Mesh) -> None:
    """Raise ``ValueError`` unless the mesh is closed, consistently oriented and has
    positive volume; no degenerate faces."""
    f = np.asarray(mesh.faces)
    if (f[:, 0] == f[:, 1]).any() or (f[:, 1] == f[:, 2]).any() or (f[:, 0] == f[:, 2]).any():
        raise ValueError("degenerate face")
    bad = edge_problems(mesh)
    if bad:
        raise ValueError(f"{len(bad)} unmatched edges, e.g. {bad[:3]}")
    if volume(mesh) <= 0:
        raise ValueError("non-positive volume")


# ------------------------------------------------------------------ constructions

def _weld(tris: np.ndarray, decimals: int = 6):
    """Vertices and faces from a (M, 3, D) array of triangle corners, merging equal points;
    degenerate triangles are dropped."""
    pts = tris.reshape(-1, tris.shape[-1])
    key = np.round(pts, decimals)
    uniq, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    faces = inv.reshape(-1, 3)
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return pts[first], faces[ok]


def _outward(vertices, faces) -> Mesh:
    m = Mesh(np.asarray(vertices, float), np.asarray(faces, np.int64))
    if volume(m) < 0:
        m = Mesh(m.vertices, m.faces[:, ::-1].copy())
    return m


def revolve(profile, n: int = _N, closed: bool = False) -> Mesh:
    """Revolve a profile of ``(r, z)`` about the ``z`` axis.

    ``r`` and ``z`` may be scalars or arrays of ``n`` values (one per angle ``2πj/n``), for
    threads and hexagons. An open profile must start and end on the axis (``r = 0``); a
    closed one is a loop (a ring, a sleeve).
    """
    phi = 2 * np.pi * np.arange(n) / n
    rings = []
    for r, z in profile:
        r = np.broadcast_to(np.asarray(r, float), (n,))
        z = np.broadcast_to(np.asarray(z, float), (n,))
        rings.append(np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1))
    rings = np.array(rings)                                   # (K, n, 3)
    K = len(rings)
    pairs = [(i, i + 1) for i in range(K - 1)] + ([(K - 1, 0)] if closed else [])
    j = np.arange(n)
    tris = []
    for a, b in pairs:
        A0, A1, B0, B1 = rings[a][j], rings[a][(j + 1) % n], rings[b][j], rings[b][(j + 1) % n]
        tris.append(np.stack([A0, A1, B1], axis=1))
        tris.append(np.stack([A0, B1, B0], axis=1))
    v, f = _weld(np.concatenate(tris))
    return _outward(v, f)


def _ring_cell(centre, boundary, r):
    """Triangles (M, 3, 2) filling the region between a closed boundary (CCW about
    ``centre``) and a hole of radius ``r`` at ``centre`` (hole points on the rays)."""
    c = np.asarray(centre, float)
    B = np.asarray(boundary, float)
    d = B - c
    H = c + r * d / np.linalg.norm(d, axis=1, keepdims=True)
    B1, H1 = np.roll(B, -1, axis=0), np.roll(H, -1, axis=0)
    return np.concatenate([np.stack([B, B1, H1], axis=1), np.stack([B, H1, H], axis=1)])


def _fan(centre, boundary):
    B = np.asarray(boundary, float)
    c = np.broadcast_to(np.asarray(centre, float), B.shape)
    return np.stack([c, B, np.roll(B, -1, axis=0)], axis=1)


def _grid(us, vs):
    """Triangles of a rectangular grid over the sorted coordinates ``us`` × ``vs``."""
    U, V = np.meshgrid(us, vs, indexing="ij")
    P = np.stack([U, V], axis=-1)
    a, b, c, d = P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]
    return np.concatenate([np.stack([a, b, c], axis=-2).reshape(-1, 3, 2),
                           np.stack([a, c, d], axis=-2).reshape(-1, 3, 2)])


def _ray_boundary(centre, dist, n=32, corners=()):
    """Boundary points at ``n`` uniform angles about ``centre`` (distance ``dist(phi)``)
    plus the given corner points, sorted by angle."""
    phi = 2 * np.pi * np.arange(n) / n
    pts = np.asarray(centre, float) + dist(phi)[:, None] * np.stack([np.cos(phi), np.sin(phi)], 1)
    if len(corners):
        pts = np.concatenate([pts, np.asarray(corners, float)])
    ang = np.mod(np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0]), 2 * np.pi)
    ang = np.round(ang, 9)
    _, idx = np.unique(ang, return_index=True)
    return pts[idx]


def _box_dist(a, b):
    def dist(phi):
        c, s = np.abs(np.cos(phi)), np.abs(np.sin(phi))
        with np.errstate(divide="ignore"):
            return np.minimum(np.where(c > 1e-12, a / c, np.inf), np.where(s > 1e-12, b / s, np.inf))
    return dist


def extrude(tris2d, z0: float, z1: float, bevel: float = 0.0, steps: int = 3) -> tuple:
    """Vertices and faces of a planar triangulated region (triangles (M, 3, 2), any
    winding) extruded from ``z0`` to ``z1``: caps and a wall on every boundary edge.

    With ``bevel`` > 0 the outer boundary's top and bottom edges are rounded with that
    radius (a quarter circle of ``steps`` facets each; holes keep sharp rims): the caps
    shrink by ``bevel`` and the wall bulges to the full outline at mid-height, so the
    solid stays inside the straight extrusion and its silhouette along ``z`` is the same.

    >>> sq = np.array([[[0, 0], [10, 0], [10, 10]], [[0, 0], [10, 10], [0, 10]]], float)
    >>> v, f = extrude(sq, 0.0, 4.0, bevel=1.0)
    >>> m = _outward(v, f); check_closed(m)
    >>> [round(float(x), 3) for x in (np.ptp(v[:, 0]), v[:, 2].max(), volume(m))]
    [10.0, 4.0, 380.976]
    """
    v2, f = _weld(np.asarray(tris2d, float))
    p = v2[f]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - \
        (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    f = np.where((area < 0)[:, None], f[:, ::-1], f)
    n = len(v2)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    key = e[:, 0] * n + e[:, 1]
    rev = set((e[:, 1] * n + e[:, 0]).tolist())
    boundary = e[[int(k) not in rev for k in key]]
    a, b = boundary[:, 0], boundary[:, 1]
    if bevel <= 0:
        top = np.concatenate([v2, np.full((n, 1), z1)], axis=1)
        bot = np.concatenate([v2, np.full((n, 1), z0)], axis=1)
        verts = np.concatenate([bot, top])
        faces = np.concatenate([f + n, f[:, ::-1],
                                np.stack([b + n, a + n, a], 1), np.stack([b + n, a, b], 1)])
        return verts, faces
    miter, cap = _bevel_offsets(v2, boundary, bevel)
    t = np.linspace(0.0, np.pi / 2, steps + 1)
    # the wall's profile from the top cap's rim down to the bottom cap's: (inset, z)
    prof = [(bevel * (1 - np.sin(x)), z1 - bevel + bevel * np.cos(x)) for x in t] + \
           [(bevel * (1 - np.sin(x)), z0 + bevel - bevel * np.cos(x)) for x in t[::-1]]
    layers = [np.concatenate([v2 + (cap if k in (0, len(prof) - 1) else d * miter),
                              np.full((n, 1), z)], axis=1) for k, (d, z) in enumerate(prof)]
    verts = np.concatenate(layers)
    L = len(layers)
    faces = [f, f[:, ::-1] + (L - 1) * n]       # the top cap is layer 0, the bottom the last
    for k in range(L - 1):
        up, lo = k * n, (k + 1) * n
        faces += [np.stack([b + up, a + up, a + lo], 1), np.stack([b + up, a + lo, b + lo], 1)]
    faces = np.concatenate(faces)
    used = np.unique(faces)                        # the layers' interior vertices are unused
    remap = np.full(len(verts), -1, np.int64)
    remap[used] = np.arange(len(used))
    verts, faces = verts[used], remap[faces]
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return verts, faces[ok]


def _outer_loop(v2, boundary) -> list:
    """The outer boundary loop (vertex indices, solid on the left: the loop of largest
    signed area) of a planar triangulation's directed ``boundary`` edges."""
    nxt = {int(i): int(j) for i, j in boundary}
    loops, seen = [], set()
    for s in nxt:
        if s in seen:
            continue
        loop, k = [], s
        while k not in seen:
            seen.add(k)
            loop.append(k)
            k = nxt[k]
        loops.append(loop)

    def signed(loop):
        q = v2[loop]
        return float(np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1]))
    return max(loops, key=signed)


def _bevel_offsets(v2, boundary, bevel):
    """Per 2-D vertex: the miter into the solid on the outer boundary loop (0 elsewhere;
    moving every loop vertex by ``d`` times it moves each edge by ``d``), and the cap's
    displacement: the loop moves ``bevel`` inwards and vertices within ``2 * bevel`` of it
    are pressed into the band between (their order across the band kept, so no cap
    triangle folds over)."""
    outer = _outer_loop(v2, boundary)
    q = v2[outer]
    d_out = np.roll(q, -1, axis=0) - q                  # edge k -> k+1
    n_out = np.stack([-d_out[:, 1], d_out[:, 0]], 1)
    n_out /= np.linalg.norm(n_out, axis=1, keepdims=True)
    n_in = np.roll(n_out, 1, axis=0)                   # the edge ending at vertex k
    miter = np.zeros_like(v2)
    miter[outer] = (n_out + n_in) / np.maximum(1.0 + np.einsum("ij,ij->i", n_out, n_in), 1e-6)[:, None]
    # every vertex's nearest point on the loop's segments
    a, d = q[None, :, :], d_out[None, :, :]
    t = np.clip(np.einsum("vsk,vsk->vs", v2[:, None, :] - a, d) / np.einsum("vsk,vsk->vs", d, d), 0, 1)
    near = a + t[..., None] * d
    dist = np.linalg.norm(v2[:, None, :] - near, axis=2)
    j = dist.argmin(axis=1)
    s = dist[np.arange(len(v2)), j]
    nearest = near[np.arange(len(v2)), j]
    cap = np.zeros_like(v2)
    band = (s < 2 * bevel) & (s > 1e-9)
    away = (v2[band] - nearest[band]) / s[band, None]
    cap[band] = nearest[band] + away * (bevel + s[band, None] / 2) - v2[band]
    cap[outer] = bevel * miter[outer]
    return miter, cap


# ------------------------------------------------------------------ inside tests

def _in_profile(profile_rz):
    """Inside test of a solid of revolution about ``z`` given by a closed (r, z) polygon."""
    path = _MplPath(np.asarray(profile_rz, float))

    def inside(p):
        p = np.asarray(p, float).reshape(-1, 3)
        rz = np.stack([np.hypot(p[:, 0], p[:, 1]), p[:, 2]], axis=1)
        return path.contains_points(rz)
    return inside


# ------------------------------------------------------------------ parts

def bolt_geometry(length: float, hex_head: bool = False) -> PartGeometry:
    """A bolt with a shaft of ``length`` mm under the head, the axis along ``+z``."""
    L, H = float(length), HEAD_HEIGHT
    z_top = -(L + H) / 2
    zb = z_top + H                       # bearing face of the head
    tip = (L + H) / 2
    n = _N
    phi = 2 * np.pi * np.arange(n) / n
    prof = [(0.0, z_top)]
    if hex_head:
        apothem = HEX_CORNER_RADIUS * np.cos(np.pi / 6)
        rh = apothem / np.cos(np.mod(phi + np.pi / 6, np.pi / 3) - np.pi / 6)
        prof += [(rh * 0.88, z_top), (rh, z_top + 1.0), (rh, zb)]
    else:
        t = np.linspace(np.pi / 2, 0, 9)[1:]
        dome = [(HEAD_RADIUS * np.cos(a), zb - 2.0 - (H - 2.0) * np.sin(a)) for a in t]
        # the slot: lower the dome where |y| < SLOT_WIDTH / 2 (across the whole head)
        y = np.sin(phi)
        for r, z in dome:
            zz = np.where(np.abs(r * y) < SLOT_WIDTH / 2, np.maximum(z, z_top + SLOT_DEPTH), z)
            prof.append((r, zz))
        prof[0] = (0.0, z_top + SLOT_DEPTH)
        prof.append((HEAD_RADIUS, zb))
    prof.append((SHAFT_RADIUS, zb))
    # the thread: a helical ridge, radius a triangle wave of (z / pitch - phi / 2pi)
    zs = np.arange(zb + THREAD_PITCH / 4, tip - 1.0, THREAD_PITCH / 4)
    for z in zs:
        u = np.mod(z / THREAD_PITCH - phi / (2 * np.pi), 1.0)
        wave = 1.0 - 2.0 * np.abs(u - 0.5)                 # 0..1..0
        prof.append((THREAD_CORE + (SHAFT_RADIUS - THREAD_CORE) * wave, z))
    prof += [(THREAD_CORE, tip - 0.6), (THREAD_CORE - 0.6, tip), (0.0, tip)]
    mesh = revolve(prof, n)
    if hex_head:
        apothem = HEX_CORNER_RADIUS * np.cos(np.pi / 6)

        def head_in(p):
            a = np.mod(np.arctan2(p[:, 1], p[:, 0]) + np.pi / 6, np.pi / 3) - np.pi / 6
            return (np.hypot(p[:, 0], p[:, 1]) * np.cos(a) <= apothem) & \
                (p[:, 2] >= z_top) & (p[:, 2] <= zb)
    else:
        t = np.linspace(np.pi / 2, 0, 17)
        head_poly = [(0.0, z_top)] + [(HEAD_RADIUS * np.cos(a), zb - 2 - (H - 2) * np.sin(a))
                                      for a in t] + [(HEAD_RADIUS, zb), (0.0, zb)]
        head_in = _in_profile(head_poly)

    def inside(p):
        p = np.asarray(p, float).reshape(-1, 3)
        shaft = (np.hypot(p[:, 0], p[:, 1]) <= SHAFT_RADIUS) & (p[:, 2] >= zb) & (p[:, 2] <= tip)
        return shaft | head_in(p)
    z = np.array([0.0, 0.0, 1.0])
    feats = {"head": (np.array([0.0, 0.0, z_top + H / 2]), z), "tip": (np.array([0.0, 0.0, tip]), z),
             "bearing": (np.array([0.0, 0.0, zb]), z)}
    return PartGeometry("BOLT", mesh, feats, inside, {"length_mm": L, "hex_head": bool(hex_head)})


def _bar_tris(holes: int):
    n = holes
    xs = (np.arange(n) - (n - 1) / 2) * BAR_PITCH
    a, b = BAR_PITCH / 2, BAR_WIDTH / 2
    tris = []
    for k, x in enumerate(xs):
        corners = []
        if k > 0:
            corners += [(x - a, -b), (x - a, b)]
        if k < n - 1:
            corners += [(x + a, -b), (x + a, b)]
        end = -1 if k == 0 else (1 if k == n - 1 else 0)

        def dist(phi, end=end):
            d = _box_dist(a, b)(phi)
            if end == 0:
                return d
            c, s = np.cos(phi) * end, np.sin(phi)
            e = a - b                              # the round end's centre from the hole
            circ = e * c + np.sqrt(e * e * c * c + b * b - e * e)
            flat_ok = (c <= 0) | (np.abs(s) > 1e-12) & (b / np.maximum(np.abs(s), 1e-12) * c <= e)
            flat = np.where(np.abs(s) > 1e-12, b / np.maximum(np.abs(s), 1e-12), np.inf)
            square = np.where(c <= 0, d, np.inf)
            return np.where(c <= 0, square, np.where(flat_ok, flat, circ))
        tris.append(_ring_cell((x, 0.0), _ray_boundary((x, 0.0), dist, 40, corners), HOLE_RADIUS))
    return np.concatenate(tris), xs


def bar_geometry(holes: int = 5) -> PartGeometry:
    """A bar with ``holes`` holes (3, 5 or 7) through its 8 mm thickness."""
    tris, xs = _bar_tris(holes)
    v, f = extrude(tris, -BAR_THICKNESS / 2, BAR_THICKNESS / 2, bevel=BAR_BEVEL)
    mesh = _outward(v, f)
    half = holes * BAR_PITCH / 2
    e = half - BAR_WIDTH / 2

    def inside(p):
        p = np.asarray(p, float).reshape(-1, 3)
        dx = np.maximum(np.abs(p[:, 0]) - e, 0.0)
        body = (np.hypot(dx, p[:, 1]) <= BAR_WIDTH / 2) & (np.abs(p[:, 2]) <= BAR_THICKNESS / 2)
        hole = np.zeros(len(p), bool)
        for x in xs:
            hole |= np.hypot(p[:, 0] - x, p[:, 1]) < HOLE_RADIUS
        return body & ~hole
    z = np.array([0.0, 0.0, 1.0])
    feats = {f"hole{k}": (np.array([x, 0.0, 0.0]), z) for k, x in enumerate(xs)}
    return PartGeometry("BAR", mesh, feats, inside, {"holes": int(holes)})


#: cube hole normals: slots 0..3 as in the flat layout, then top and bottom
CUBE_NORMALS = np.array([[0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1]], float)


def _face_frame(nrm):
    nrm = np.asarray(nrm, float)
    u = np.array([0.0, 0.0, 1.0]) if abs(nrm[2]) < 0.5 else np.array([1.0, 0.0, 0.0])
    u = u - nrm * (u @ nrm)
    u /= np.linalg.norm(u)
    return u, np.cross(nrm, u)


def cube_geometry() -> PartGeometry:
    """A bevelled cube with a hole through each face (tunnels into a central cavity)."""
    h, bv, c, r = CUBE_SIZE / 2, CUBE_BEVEL, CUBE_CAVITY, HOLE_RADIUS
    f_out = h - bv                               # half size of a flat face
    tris = []
    outer_edges = []
    for nrm in CUBE_NORMALS:
        u, w = _face_frame(nrm)
        outer = _ray_boundary((0, 0), _box_dist(f_out, f_out), 32)
        inner = _ray_boundary((0, 0), _box_dist(c, c), 32)
        to3 = lambda q, d: d * nrm + q[..., :1] * u + q[..., 1:2] * w
        t_out = _ring_cell((0, 0), outer, r)
        tris.append(to3(t_out, h))
        t_in = _ring_cell((0, 0), inner, r)
        tris.append(to3(t_in, c)[:, ::-1])      # faces the cavity
        H = r * outer / np.linalg.norm(outer, axis=1, keepdims=True)
        Hi = r * inner / np.linalg.norm(inner, axis=1, keepdims=True)
        A0, A1 = to3(H, h), to3(np.roll(H, -1, 0), h)
        B0, B1 = to3(Hi, c), to3(np.roll(Hi, -1, 0), c)
        tris.append(np.stack([A0, B1, A1], 1))
        tris.append(np.stack([A0, B0, B1], 1))
        outer_edges.append(to3(outer, h))
    # bevel strips between neighbouring faces and triangles at the corners
    pts = np.concatenate(outer_edges)
    for i in range(6):
        for j in range(i + 1, 6):
            ni, nj = CUBE_NORMALS[i], CUBE_NORMALS[j]
            if abs(ni @ nj) > 0.5:
                continue
            e = np.cross(ni, nj)
            Pi = outer_edges[i][np.isclose(outer_edges[i] @ nj, f_out)]
            Pj = outer_edges[j][np.isclose(outer_edges[j] @ ni, f_out)]
            Pi, Pj = Pi[np.argsort(Pi @ e)], Pj[np.argsort(Pj @ e)]
            assert len(Pi) == len(Pj)
            for k in range(len(Pi) - 1):
                tris.append(np.array([[Pi[k], Pi[k + 1], Pj[k + 1]], [Pi[k], Pj[k + 1], Pj[k]]]))
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                s = np.array([sx, sy, sz], float)
                corner = [s * np.array([h if k == i else f_out for k in range(3)]) for i in range(3)]
                tris.append(np.array([corner]))
    tris = np.concatenate(tris)
    # orient: outer surface outwards, tunnel walls towards their axis, cavity inwards
    v, f = _weld(tris)
    p = v[f]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    ctr = p.mean(axis=1)
    m = np.abs(ctr).max(axis=1)
    ax = np.argmax(np.abs(ctr), axis=1)
    radial = ctr.copy()
    radial[np.arange(len(ctr)), ax] = 0.0
    tunnel = (m > c + 1e-6) & (m < h - 1e-6) & (np.linalg.norm(radial, axis=1) < r + 1e-6)
    cavity = m <= c + 1e-6
    want = np.where(tunnel[:, None], -radial, np.where(cavity[:, None], -ctr, ctr))
    flip = np.einsum("ij,ij->i", nrm, want) < 0
    f = np.where(flip[:, None], f[:, ::-1], f)
    mesh = _outward(v, f)

    def inside(q):
        q = np.asarray(q, float).reshape(-1, 3)
        a = np.abs(q)
        box = (a <= h).all(axis=1) & (a[:, 0] + a[:, 1] <= 2 * h - bv) & \
            (a[:, 1] + a[:, 2] <= 2 * h - bv) & (a[:, 0] + a[:, 2] <= 2 * h - bv) & \
            (a.sum(axis=1) <= 3 * h - 2 * bv)
        holes = (np.hypot(q[:, 1], q[:, 2]) < r) | (np.hypot(q[:, 0], q[:, 2]) < r) | \
            (np.hypot(q[:, 0], q[:, 1]) < r) | (a <= c).all(axis=1)
        return box & ~holes
    feats = {f"hole{k}": (h * CUBE_NORMALS[k], -CUBE_NORMALS[k]) for k in range(6)}
    feats["centre"] = (np.zeros(3), np.array([0.0, 0.0, 1.0]))
    return PartGeometry("CUBE", mesh, feats, inside, {})


def rnut_geometry() -> PartGeometry:
    """A rhomb-nut: diagonals 24 (x) × 14 (y), 10 thick, a hole along z."""
    a, b = RNUT_LONG / 2, RNUT_SHORT / 2
    dist = lambda phi: 1.0 / (np.abs(np.cos(phi)) / a + np.abs(np.sin(phi)) / b)
    tris = _ring_cell((0, 0), _ray_boundary((0, 0), dist, 40), HOLE_RADIUS)
    v, f = extrude(tris, -RNUT_THICKNESS / 2, RNUT_THICKNESS / 2)

    def inside(p):
        p = np.asarray(p, float).reshape(-1, 3)
        return (np.abs(p[:, 0]) / a + np.abs(p[:, 1]) / b <= 1) & \
            (np.abs(p[:, 2]) <= RNUT_THICKNESS / 2) & (np.hypot(p[:, 0], p[:, 1]) >= HOLE_RADIUS)
    return PartGeometry("RNUT", _outward(v, f), {"hole": (np.zeros(3), np.array([0.0, 0, 1]))},
                        inside)


def ring_geometry() -> PartGeometry:
    """A ring (washer) Ø18 × 4."""
    t = RING_THICKNESS / 2
    prof = [(HOLE_RADIUS, -t), (RING_OUTER, -t), (RING_OUTER, t), (HOLE_RADIUS, t)]
    mesh = revolve(prof, _N, closed=True)
    return PartGeometry("RING", mesh, {"hole": (np.zeros(3), np.array([0.0, 0, 1]))},
                        _in_profile(prof))


def socket_geometry() -> PartGeometry:
    """A socket: a sleeve Ø12 × 14 with a collar Ø16 on the head side (``-z``)."""
    t = SOCKET_LENGTH / 2
    prof = [(HOLE_RADIUS, -t), (SOCKET_COLLAR_RADIUS, -t), (SOCKET_COLLAR_RADIUS, -t + SOCKET_COLLAR),
            (SOCKET_RADIUS, -t + SOCKET_COLLAR), (SOCKET_RADIUS, t), (HOLE_RADIUS, t)]
    mesh = revolve(prof, _N, closed=True)
    return PartGeometry("SOCKET", mesh, {"hole": (np.zeros(3), np.array([0.0, 0, 1]))},
                        _in_profile(prof))


def felly_geometry() -> PartGeometry:
    """A felly: an annulus sector, radii 38–48 over ±28°, 12 high (``y``), with a radial
    hole along ``z``. The wheel centre is at ``(0, 0, -43)``: the concave side faces the
    bolt's head, the convex side what follows on the bolt."""
    mid = (FELLY_INNER + FELLY_OUTER) / 2
    half_u = mid * np.radians(FELLY_HALF_ANGLE)
    hv = FELLY_HEIGHT / 2
    a = hv                                         # the hole cell: a square of side 12
    cell = _ray_boundary((0, 0), _box_dist(a, hv), 40)
    tris = [_ring_cell((0, 0), cell, FELLY_HOLE)]
    vs = np.unique(np.round(cell[np.isclose(cell[:, 0], a)][:, 1], 9))
    steps = int(np.ceil((half_u - a) / 1.5))
    us = np.linspace(a, half_u, steps + 1)
    tris.append(_grid(us, vs))
    tris.append(_grid(-us[::-1], vs))
    v, f = extrude(np.concatenate(tris), -(FELLY_OUTER - FELLY_INNER) / 2,
                   (FELLY_OUTER - FELLY_INNER) / 2)
    u, hgt, w = v[:, 0], v[:, 1], v[:, 2]
    rho = mid + w
    alpha = u / mid
    verts = np.stack([rho * np.sin(alpha), hgt, rho * np.cos(alpha) - mid], axis=1)
    mesh = _outward(verts, f)
    lim = np.radians(FELLY_HALF_ANGLE)

    def inside(p):
        p = np.asarray(p, float).reshape(-1, 3)
        rho = np.hypot(p[:, 0], p[:, 2] + mid)
        al = np.arctan2(p[:, 0], p[:, 2] + mid)
        return (rho >= FELLY_INNER) & (rho <= FELLY_OUTER) & (np.abs(al) <= lim) & \
            (np.abs(p[:, 1]) <= hv) & (np.hypot(al * mid, p[:, 1]) >= FELLY_HOLE)
    return PartGeometry("FELLY", mesh, {"hole": (np.zeros(3), np.array([0.0, 0, 1]))}, inside)


def felly_gap(half_width: float) -> float:
    """How far an object ``half_width`` wide (across the felly's arc) must stay from the
    felly's concave side, measured on the axis, so that its rim just touches it."""
    r = FELLY_INNER
    w = min(float(half_width), r * np.sin(np.radians(FELLY_HALF_ANGLE)))
    return float(r - np.sqrt(r * r - w * w))


#: half width across a felly's arc of what may come before it on a bolt (a bolt head, hex
#: corners included; a bar turned along the felly's height; a cube face on)
BEFORE_FELLY = {"BOLT": HEX_CORNER_RADIUS, "BAR": BAR_WIDTH / 2, "CUBE": CUBE_SIZE / 2,
                "RNUT": RNUT_LONG / 2, "RING": RING_OUTER, "SOCKET": SOCKET_RADIUS,
                "FELLY": FELLY_OUTER * np.sin(np.radians(FELLY_HALF_ANGLE))}


_BY_MESH: dict = {}


def geometry_of_mesh(mesh: Mesh):
    """The :class:`PartGeometry` a mesh of :func:`part_geometry` belongs to, else None."""
    return _BY_MESH.get(id(mesh))


@lru_cache(maxsize=None)
def part_geometry(kind: str, holes: int | None = None, length: float | None = None,
                  hex_head: bool = False) -> PartGeometry:
    """The geometry of a part of ``kind`` (cached; treat it as read-only).

    ``holes`` for bars (default 5), ``length`` (shaft, mm) and ``hex_head`` for bolts.
    """
    if kind == "BOLT":
        g = bolt_geometry(30.0 if length is None else float(length), hex_head)
    elif kind == "BAR":
        g = bar_geometry(5 if holes is None else int(holes))
    else:
        builders = {"CUBE": cube_geometry, "RNUT": rnut_geometry, "RING": ring_geometry,
                    "SOCKET": socket_geometry, "FELLY": felly_geometry}
        if kind not in builders:
            raise ValueError(f"unknown part kind {kind!r}")
        g = builders[kind]()
    _BY_MESH[id(g.mesh)] = g
    return g
