"""Three-dimensional layout of an assembly from its plan, resting on the table.

The constraints are those of the flat layout (:mod:`baufix_kb.vision.layout`, thesis
3.3.1 and 4.2.2), now in space: the objects on a bolt follow each other along its axis in
chain order without gaps, each crossed through its hole (bars through their thickness,
cubes through the hole of the slot used, fellies radially); bolts through one bar are
parallel (side flags equal) or anti-parallel (different); bolts in neighbouring holes of a
cube enclose 90°, in opposite holes 180°. In the plane these fix everything; in space an
object placed from a bolt may still turn about that bolt's axis. :func:`layout_plan_3d`
walks the bolt/object incidence graph breadth first from the first bolt and searches
(depth first, jumping back to the placements a failure depends on) over the quarter turns
of every such object, taking an
object's pose from all its bolts already placed where they fix it (a cycle of bolts and
bars closes at whatever angle it needs), and keeps a placement only if no two parts
interpenetrate (:mod:`.collide`: no exceptions, holes are real). The first layout found is
then put on the table in a stable pose (:func:`rest_pose`): lying on one of the layout
frame's axis directions where that is stable (cube faces level, bolts flat or upright),
else on the face of its convex hull that gives the lowest centre of mass.

A plan that cannot be built in space ends in :class:`Layout3DError` naming the part.

Bolt lengths (:func:`bolt_lengths`): a bolt ending in a cube has the shortest standard
length that reaches 6 mm into it, unless that would reach the axis of a bolt in a
neighbouring hole (then it reaches 8 mm); one ending in a rhomb-nut is flush with it.

Examples
--------
>>> parts = layout_plan_3d("ASSEMBLY(HighestLevel) BOLT1[red] BAR1 (BOLT1,a) () () "
...                        "CUBE1[yellow] (BOLT1) () () ()")
>>> [(p.id, p.name, p.label) for p in parts]
[(1, 'BOLT1', 'BOLT'), (2, 'BAR1', 'BAR'), (3, 'CUBE1', 'CUBE')]
>>> min(float(p.world_vertices()[:, 2].min()) for p in parts)
0.0
>>> parts[0].info["length_mm"]
20.0
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ernest.errors import InputError

from . import meshes as M
from .collide import penetration, samples
from .model import Part3D

__all__ = ["Layout3DError", "layout_plan_3d", "rest_pose", "to_spec", "bolt_lengths"]

#: default colours by kind (the kit's first)
DEFAULT_COLOURS = {"BOLT": "red", "CUBE": "red", "BAR": "wood", "RNUT": "orange",
                   "RING": "purple", "FELLY": "red", "SOCKET": "ivory"}
#: densities (g/cm³) for the centre of mass
DENSITY = {"wood": 0.7, "plastic": 1.1}
#: quarter turns tried for an object placed from one bolt, in order of preference
#: (0 and 180 keep the object in the plane of the bolts placed so far)
TURNS = {"BAR": (0, 180, 90, 270), "CUBE": (0, 180, 90, 270), "FELLY": (0, 180, 90, 270),
         "RNUT": (0, 90), "RING": (0,), "SOCKET": (0,)}
TOL = 0.5            # mm: how far apart two constraints on one pose may be
#: statistics of the last search (``placements`` tried), for benchmarks
LAST_SEARCH: dict = {}
BUDGET = 300         # placements the search may try (successes need < 60, see benchmarks)


class Layout3DError(InputError):
    """A plan that cannot be built in three dimensions (parts would interpenetrate, or an
    object would have to be in two places)."""


def to_spec(plan, file=None):
    """An :class:`~baufix_kb.vision.layout.AssemblySpec` from a spec, a parsed plan or plan
    text."""
    from baufix_kb.vision.specs import AssemblySpec
    from baufix_kb.vision.plan_adapter import spec_from_plan, spec_from_text
    if isinstance(plan, AssemblySpec):
        return plan
    if isinstance(plan, str):
        return spec_from_text(plan, file=file)
    return spec_from_plan(plan)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _ref(d):
    """A unit vector perpendicular to ``d``: world z projected, else world x."""
    z = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return _unit(z - d * (z @ d))


def _frame(a, r):
    return np.stack([a, r, np.cross(a, r)], axis=1)


def _pose(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def _kabsch(P, Q):
    """Rotation R and translation t with R P + t ≈ Q (rows are points) and the largest
    residual."""
    pc, qc = P.mean(axis=0), Q.mean(axis=0)
    H = (P - pc).T @ (Q - qc)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    R = Vt.T @ D @ U.T
    t = qc - R @ pc
    res = float(np.linalg.norm(P @ R.T + t - Q, axis=1).max())
    return R, t, res


def bolt_lengths(spec, slots=None, neck: float = 0.0) -> tuple:
    """Shaft length of every bolt and the offset of every object on it (from the head's
    bearing face to the object's entry face): ``({bolt: L}, {(bolt, obj): s})``.

    A bolt ending in a cube takes the shortest standard length (20, 30, ... 70) that
    reaches :data:`~.meshes.CUBE_ENGAGEMENT` into it, if that does not reach too far: past
    the axis of a bolt in a neighbouring hole of that cube (more than
    :data:`~.meshes.CUBE_REACH`), or, with a bolt in the opposite hole, past the middle.
    Otherwise it reaches exactly :data:`~.meshes.CUBE_REACH`. A bolt ending in a rhomb-nut
    is flush with it. An object before a felly touches the felly's concave side with its
    rim (:func:`~.meshes.felly_gap`), so on the axis it stays that far from it.
    """
    if slots is None:
        from baufix_kb.vision.specs import fill_slots as _fill_slots
        slots = _fill_slots(spec)
    in_cube: dict = {}
    for bolt, chain in spec.chains.items():
        for link in chain:
            if spec.parts[link.obj].kind == "CUBE":
                in_cube.setdefault(link.obj, []).append(slots[(bolt, link.obj)][0])
    lengths, offsets = {}, {}
    for bolt, chain in spec.chains.items():
        s = neck
        prev = "BOLT"
        for i, link in enumerate(chain):
            kind = spec.parts[link.obj].kind
            if kind == "FELLY":         # its concave side: what comes before touches its rim
                s += M.felly_gap(M.BEFORE_FELLY[prev])
            prev = kind
            offsets[(bolt, link.obj)] = s
            if kind == "CUBE" and i == len(chain) - 1:
                k = slots[(bolt, link.obj)][0]
                used = [j for j in in_cube[link.obj] if j != k]
                if any((j - k) % 2 for j in used):
                    most = M.CUBE_REACH
                elif used:
                    most = M.CUBE_SIZE / 2 - 0.5
                else:
                    most = M.CUBE_SIZE - 1.0
                std = next((L for L in M.BOLT_LENGTHS if L >= s + M.CUBE_ENGAGEMENT), None)
                s = std if std is not None and std - s <= most else s + min(M.CUBE_REACH, most)
                break
            s += M.AXIAL_EXTENT[kind]
        lengths[bolt] = float(max(s, 10.0))
    return lengths, offsets


def _mount(kind, slot, side, geom):
    """Where a bolt crosses an object, in the object's frame: (point, the direction that
    must coincide with the bolt's head-to-tip axis, a perpendicular reference)."""
    z, y = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    if kind == "BAR":
        p = geom.features[f"hole{slot}"][0]
        return p, (-z if side != "b" else z), y
    if kind == "CUBE":
        return np.zeros(3), -M.CUBE_NORMALS[slot], z
    return np.zeros(3), z, y


class _State:
    def __init__(self):
        self.pose = {}
        self.boxes = {}
        self.world = {}

    def copy(self):
        s = _State()
        s.pose, s.boxes, s.world = dict(self.pose), dict(self.boxes), dict(self.world)
        return s


def layout_plan_3d(plan, *, neck: float = 0.0, hex_heads=None, rest: bool = True,
                   tolerance_mm: float = 0.0, budget: int = BUDGET, file=None) -> list:
    """Lay out an assembly in 3-D and put it on the table.

    Parameters
    ----------
    plan : AssemblySpec, Plan or str
    neck : float
        Free thread between a bolt's head and its first object (mm).
    hex_heads : set of str, optional
        Bolts with a hex head (the others have a domed slotted head).
    rest : bool
        Put the assembly in a stable resting pose on the table (``z = 0``); else
        leave it in the layout frame (first bolt at the origin along ``+y``, bars of a
        planar plan in the ``xy`` plane).
    tolerance_mm : float
        Let parts interpenetrate by up to about this much (0: not at all). With the kit's
        sizes a cube next to a bolt head in the neighbouring hole of a bar overlaps it by
        2 mm (13 + 9 > 20); 2.5 admits such plans.
    budget : int
        Most placements the search tries before it gives up.

    Returns
    -------
    list of :class:`~.model.Part3D`, ids 1..n in the plan's object order.

    Raises
    ------
    Layout3DError
        If the plan cannot be built in space; the message names the part.
    """
    from baufix_kb.vision.specs import LayoutError, check_spec as _check_spec, fill_slots as _fill_slots
    spec = to_spec(plan, file=file)
    file = file or getattr(plan, "file", None)
    try:
        _check_spec(spec, file)
    except LayoutError as exc:
        raise Layout3DError(exc.message, file=file) from None
    layout = _Layout(spec, _fill_slots(spec), neck, set(hex_heads or ()), tolerance_mm, file)
    state = layout.solve(budget)
    parts = layout.parts(state)
    if rest:
        T = rest_pose(parts)
        for q in parts:
            _move(q, T)
    return parts


class _Layout:
    """One plan's 3-D layout problem: part geometry, where each object sits on each bolt,
    the static order of placements and what each placement depends on."""

    def __init__(self, spec, slots, neck, hex_heads, tolerance_mm, file):
        self.spec, self.tolerance_mm, self.file = spec, tolerance_mm, file
        lengths, offsets = bolt_lengths(spec, slots, neck)
        self.geom = {}
        for name, p in spec.parts.items():
            if p.kind == "BOLT":
                self.geom[name] = M.part_geometry("BOLT", length=lengths.get(name, 20.0),
                                                  hex_head=name in hex_heads)
            else:
                self.geom[name] = M.part_geometry(p.kind, holes=(p.holes or 5) if p.kind == "BAR" else None)
        self.bolts_on = {}
        for bolt, chain in spec.chains.items():
            for link in chain:
                self.bolts_on.setdefault(link.obj, []).append(bolt)
        loose = [n for n in spec.parts if spec.parts[n].kind != "BOLT" and n not in self.bolts_on]
        if loose:
            raise Layout3DError(f"{', '.join(loose)} not on any bolt", file=file)
        self.mounts = {}
        for (bolt, obj), (slot, side) in slots.items():
            kind = spec.parts[obj].kind
            p, a, r = _mount(kind, slot, side, self.geom[obj])
            self.mounts[(bolt, obj)] = (p, a, r, offsets[(bolt, obj)] + M.AXIAL_EXTENT[kind] / 2)
        self.bearing = {b: self.geom[b].features["bearing"][0] for b in spec.chains}
        self.steps = self._placement_order()
        self.order = {n: i for i, n in enumerate(x[1] for x in self.steps)}
        self.deps = self._dependencies()

    def _placement_order(self):
        """The static breadth-first order of placements: (kind, name, placed from)."""
        spec = self.spec
        first = next(iter(spec.chains))
        steps, placed, queue = [("root", first, None)], {first}, deque([first])
        while queue:
            bolt = queue.popleft()
            for link in spec.chains[bolt]:
                if link.obj in placed:
                    continue
                placed.add(link.obj)
                steps.append(("obj", link.obj, bolt))
                for other in self.bolts_on[link.obj]:
                    if other not in placed:
                        placed.add(other)
                        steps.append(("bolt", other, link.obj))
                        queue.append(other)
        unreached = [b for b in spec.chains if b not in placed]
        if unreached:
            raise Layout3DError(f"{unreached[0]} is not connected to {first}: a plan describes "
                                "one assembly", file=self.file)
        return steps

    def _dependencies(self):
        """What each placement depends on: the placements its pose is computed from."""
        deps = []
        for i, (kind, name, src) in enumerate(self.steps):
            d = {i}
            if kind == "obj":
                d |= deps[self.order[src]]
                for b2 in self.bolts_on[name]:
                    if b2 != src and self.order[b2] < i:
                        d |= deps[self.order[b2]]
            elif kind == "bolt":
                d |= deps[self.order[src]]
            deps.append(frozenset(d))
        return deps

    def mount_world(self, state, b, o):
        """Where object o's mount for bolt b must be, from b's pose."""
        T = state.pose[b]
        p0, d = T[:3, :3] @ self.bearing[b] + T[:3, 3], T[:3, 2]
        return p0 + self.mounts[(b, o)][3] * d, d

    def object_candidates(self, state, o, b):
        """Poses of object o on bolt b that agree with its other bolts already placed."""
        p_loc, a_loc, r_loc, _ = self.mounts[(b, o)]
        c, d = self.mount_world(state, b, o)
        u0 = _ref(d)
        v0 = np.cross(d, u0)
        L = _frame(a_loc, r_loc)
        others = [b2 for b2 in self.bolts_on[o] if b2 != b and b2 in state.pose]
        cons_loc, cons_w = [p_loc, p_loc + a_loc], [c, c + d]
        for b2 in others:
            p2, a2, _, _ = self.mounts[(b2, o)]
            c2, d2 = self.mount_world(state, b2, o)
            cons_loc += [p2, p2 + a2]
            cons_w += [c2, c2 + d2]
        P, Q = np.array(cons_loc), np.array(cons_w)
        out = []
        for deg in TURNS[self.spec.parts[o].kind]:
            th = np.radians(deg)
            u = np.cos(th) * u0 + np.sin(th) * v0
            R = _frame(d, u) @ L.T
            t = c - R @ p_loc
            if not others or np.linalg.norm(P @ R.T + t - Q, axis=1).max() <= TOL:
                out.append(_pose(R, t))
        if others and not out:
            R, t, res = _kabsch(P, Q)
            if res <= TOL:
                out.append(_pose(R, t))
            else:
                return [], (f"{o} would have to be in two places (on {b} and on "
                            f"{', '.join(others)})")
        return out, None

    def bolt_candidate(self, state, b, o):
        """The pose of bolt b through object o, or why the objects already on b forbid it."""
        T = state.pose[o]
        p_loc, a_loc, _, off = self.mounts[(b, o)]
        c = T[:3, :3] @ p_loc + T[:3, 3]
        d = _unit(T[:3, :3] @ a_loc)
        R = _frame(d, _ref(d))[:, [1, 2, 0]]        # local z along d
        p0 = c - off * d
        pose = _pose(R, p0 - R @ self.bearing[b])
        for link in self.spec.chains[b]:
            o2 = link.obj
            if o2 == o or o2 not in state.pose:
                continue
            T2 = state.pose[o2]
            p2, a2, _, off2 = self.mounts[(b, o2)]
            got = T2[:3, :3] @ p2 + T2[:3, 3]
            if np.linalg.norm(p0 + off2 * d - got) > TOL or T2[:3, :3] @ a2 @ d < 0.999:
                return None, (f"{b} would have to lie on two different axes (through {o} "
                              f"and through {o2})")
        return pose, None

    def collision(self, state, name, pose):
        """The first placed part that ``name`` at ``pose`` would interpenetrate, and its box."""
        g = self.geom[name]
        v = np.asarray(g.mesh.vertices, float) @ pose[:3, :3].T + pose[:3, 3]
        box = (v.min(axis=0), v.max(axis=0))
        for other, T in state.pose.items():
            if penetration(g, pose, self.geom[other], T, box, state.boxes[other], self.tolerance_mm) > 0:
                return other, box
        return None, box

    def candidates(self, i, state):
        """The poses step i may take, and the reason if there are none."""
        kind, name, src = self.steps[i]
        if kind == "root":
            d = np.array([0.0, 1.0, 0.0])
            R = _frame(d, _ref(d))[:, [1, 2, 0]]
            return [_pose(R, -R @ self.bearing[name])], None
        if kind == "obj":
            return self.object_candidates(state, name, src)
        pose, why = self.bolt_candidate(state, name, src)
        return ([pose] if pose is not None else []), why

    def solve(self, budget):
        """Depth-first search over the placements with conflict-directed backjumping."""
        best = {"depth": -1, "reason": None}
        count = [0]

        def fail(i, reason):
            if i >= best["depth"]:
                best["depth"], best["reason"] = i, reason

        def search(i, state):
            """(state, None) or (None, the earlier placements the failure depends on)."""
            if i == len(self.steps):
                return state, None
            count[0] += 1
            if count[0] > budget:
                return None, frozenset()
            name = self.steps[i][1]
            cands, why = self.candidates(i, state)
            if why:
                fail(i, why)
            conflict = set(self.deps[i])
            for pose in cands:
                other, box = self.collision(state, name, pose)
                if other is not None:
                    fail(i, f"{name} would interpenetrate {other}")
                    conflict |= self.deps[self.order[other]]
                    continue
                nxt = state.copy()
                nxt.pose[name] = pose
                nxt.boxes[name] = box
                done, why = search(i + 1, nxt)
                if done is not None:
                    return done, None
                if i not in why:          # nothing placed here can help: jump back
                    return None, why
                conflict |= why
            conflict.discard(i)
            return None, frozenset(conflict)

        state, _why = search(0, _State())
        LAST_SEARCH["placements"] = count[0]
        if state is None:
            reason = best["reason"] or "the search for a layout gave up"
            if count[0] > budget and best["reason"]:
                reason += " (search gave up)"
            raise Layout3DError(f"cannot be built in 3-D: {reason}", file=self.file)
        return state

    def parts(self, state):
        """The placed parts, ids 1..n in the plan's object order."""
        parts = []
        for k, name in enumerate(self.spec.parts, 1):
            p = self.spec.parts[name]
            g = self.geom[name]
            info = dict(g.info)
            if p.kind == "BOLT":
                info["chain"] = [link.obj for link in self.spec.chains[name]]
            if p.kind == "BAR":
                info["holes"] = int(p.holes or 5)
            parts.append(_part3d(k, name, p.kind, p.colour or DEFAULT_COLOURS[p.kind], g,
                                 state.pose[name], info))
        return parts


def _part3d(k, name, kind, colour, g, pose, info, assembly=None):
    part = Part3D(k, name, kind, colour, g.mesh, np.array(pose, float), assembly,
                  "wood" if kind == "BAR" else "plastic", {}, info)
    refresh_features(part)
    return part


def refresh_features(part):
    """Recompute a part's world features (``features``: points; ``info["axes"]``: unit
    directions as lists) from its pose."""
    g = geometry_of(part)
    R, t = part.pose[:3, :3], part.pose[:3, 3]
    part.features = {k: R @ p + t for k, (p, a) in g.features.items()}
    part.info["axes"] = {k: [round(float(x), 9) for x in R @ a] for k, (p, a) in g.features.items()}


def move(part, T):
    """Apply the rigid motion ``T`` (4×4, world) to a part."""
    part.pose = T @ part.pose
    refresh_features(part)


_move = move


def geometry_of(part):
    """The :class:`~.meshes.PartGeometry` a part's mesh was made from (None for a mesh
    made elsewhere)."""
    return M.geometry_of_mesh(part.mesh)


def mass_centre(parts) -> np.ndarray:
    """Centre of mass of parts (world), wood and plastic at their densities."""
    total, acc = 0.0, np.zeros(3)
    for p in parts:
        m = M.volume(p.mesh) * DENSITY.get(p.material, 1.0)
        c = p.pose[:3, :3] @ M.centroid(p.mesh) + p.pose[:3, 3]
        total += m
        acc += m * c
    return acc / total


def _rot_to(n, target):
    """Rotation taking unit vector n to unit vector target."""
    n, target = _unit(n), _unit(target)
    v = np.cross(n, target)
    c = float(n @ target)
    if c < -1 + 1e-9:
        axis = _unit(np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0]))
        return 2 * np.outer(axis, axis) - np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def support(parts, T=None, tol: float = 0.05, *, points=None, com=None):
    """The support polygon (convex hull of the points within ``tol`` of the table, xy) of
    parts after the rigid motion ``T`` and the centre of mass projected (xy)."""
    from scipy.spatial import ConvexHull
    T = np.eye(4) if T is None else T
    pts = np.concatenate([p.world_vertices() for p in parts]) if points is None else points
    pts = pts @ T[:3, :3].T + T[:3, 3]
    low = pts[pts[:, 2] <= pts[:, 2].min() + tol][:, :2]
    com = T[:3, :3] @ (mass_centre(parts) if com is None else com) + T[:3, 3]
    if len(low) >= 3:
        try:
            hull = ConvexHull(low)
            return low[hull.vertices], com[:2]
        except Exception:       # collinear points: a line, no area
            pass
    return low, com[:2]


def stability_margin(polygon, point) -> float:
    """Signed distance of ``point`` inside the convex ``polygon`` (CCW rows): positive
    inside, negative outside; -inf for a degenerate polygon."""
    P = np.asarray(polygon, float)
    if len(P) < 3:
        return -np.inf
    q = np.asarray(point, float)
    best = np.inf
    for i in range(len(P)):
        a, b = P[i], P[(i + 1) % len(P)]
        e = b - a
        if np.linalg.norm(e) < 1e-12:
            continue
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)      # outward for CCW
        best = min(best, -float((q - a) @ n))
    return best


def _table_pose(pts, com, n):
    """The rigid motion putting the supporting plane with outward normal ``n`` on the
    table (z = 0), the centre of mass above the origin."""
    R = _rot_to(n, [0.0, 0.0, -1.0])
    T = _pose(R, np.zeros(3))
    z0 = (pts @ R.T)[:, 2].min()
    c = R @ com
    T[:3, 3] = [-c[0], -c[1], -z0]
    return T


#: the directions tried first: the layout frame's axes (parts there are turned by quarter
#: turns, so resting on one of these keeps cube faces level and bolts flat or upright)
AXES = ((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (0.0, 1.0, 0.0),
        (-1.0, 0.0, 0.0), (1.0, 0.0, 0.0))


def rest_pose(parts, margin: float = 1.0, tries: int = 60, aligned: bool = True) -> np.ndarray:
    """The rigid motion (4×4) that puts parts in a stable resting pose on the table.

    With ``aligned``, the six axis directions of the parts' current frame come first: of
    those whose supporting plane holds the centre of mass at least ``margin`` mm inside its
    support polygon, the one with the lowest centre of mass wins. Otherwise the faces of the
    convex hull are tried, lowest centre of mass first; the first that holds it ``margin``
    mm inside wins (the lowest face always holds it, if only just: then the one holding it
    best among the first ``tries``). The table is ``z = 0``, the centre of mass above the
    origin.
    """
    from scipy.spatial import ConvexHull
    pts = np.concatenate([p.world_vertices() for p in parts])
    com = mass_centre(parts)
    if aligned:
        best = None
        for n in AXES:
            n = np.asarray(n)
            height = float((pts @ n).max() - com @ n)
            T = _table_pose(pts, com, n)
            poly, cxy = support(parts, T, points=pts, com=com)
            if stability_margin(poly, cxy) >= margin and (best is None or height < best[0] - 1e-9):
                best = (height, T)
        if best is not None:
            return best[1]
    hull = ConvexHull(pts)
    keys = {}
    for n_off in hull.equations:
        keys.setdefault(tuple(np.round(n_off, 4)), n_off)
    cands = []
    for k, n_off in keys.items():
        height = -(n_off[:3] @ com + n_off[3])
        cands.append((round(float(height), 4), k, n_off[:3]))
    cands.sort(key=lambda c: (c[0], c[1]))
    best = None
    for _h, _k, n in cands[:tries]:
        T = _table_pose(pts, com, n)
        poly, cxy = support(parts, T, points=pts, com=com)
        m = stability_margin(poly, cxy)
        if m >= margin:
            return T
        if best is None or m > best[0]:
            best = (m, T)
    return best[1]
