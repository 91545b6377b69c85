"""Pictures of analysed furniture scenes: a top view and a simple perspective view.

Items of a detected scene are drawn solid (one colour per scene), all others as wireframes
-- as in Fig. 3.28(b) of the thesis. Virtual mating features are dots (green: a table's
places, red: a chair's front, as in Fig. 3.27(b)); used ones filled, joined by a line.

Each piece of furniture is a few boxes in object coordinates given as fractions of its
size (:data:`SHAPES`); :func:`item_boxes` places them in the world, :func:`project` is a
pinhole camera. Only :func:`draw_scene` touches matplotlib.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

from .geometry import BOX_EDGES, BOX_FACES, rotation

#: sub-boxes ``(x0, x1, y0, y1, z0, z1)`` of each shape, as fractions of the item's size
#: (x, y centred on 0, z from the floor at 0 to the top at 1)
SHAPES: dict[str, tuple[tuple[float, ...], ...]] = {
    "table": ((-0.5, 0.5, -0.5, 0.5, 0.93, 1.0),
              (-0.47, -0.42, -0.47, -0.40, 0.0, 0.93), (0.42, 0.47, -0.47, -0.40, 0.0, 0.93),
              (0.42, 0.47, 0.40, 0.47, 0.0, 0.93), (-0.47, -0.42, 0.40, 0.47, 0.0, 0.93)),
    "chair": ((-0.5, 0.5, -0.5, 0.5, 0.47, 0.53), (-0.5, -0.38, -0.5, 0.5, 0.53, 1.0),
              (-0.5, -0.4, -0.5, -0.4, 0.0, 0.47), (0.4, 0.5, -0.5, -0.4, 0.0, 0.47),
              (0.4, 0.5, 0.4, 0.5, 0.0, 0.47), (-0.5, -0.4, 0.4, 0.5, 0.0, 0.47)),
    "rack": ((-0.5, -0.46, -0.5, 0.5, 0.0, 1.0), (0.46, 0.5, -0.5, 0.5, 0.0, 1.0),
             (-0.46, 0.46, 0.46, 0.5, 0.0, 1.0), (-0.46, 0.46, -0.5, 0.5, 0.97, 1.0)),
    "floor": ((-0.5, 0.5, -0.5, 0.5, 0.0, 0.002),),
    "box": ((-0.5, 0.5, -0.5, 0.5, 0.0, 1.0),),
}
#: shapes drawn beneath everything else, lightly (the floor of a room)
FLAT = ("floor",)
SCENE_COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860",
                 "#da8bc3", "#8c8c8c", "#ccb974", "#64b5cd")
FEATURE_COLOURS = {"front": "#d62728"}     # every other kind: green


def item_boxes(position: Sequence[float], yaw: float, size: Sequence[float],
               shape: str = "box") -> list[np.ndarray]:
    """The sub-boxes of an item as 8x3 corner arrays in world coordinates (corner order of
    :func:`furniture_kb.geometry.box_corners`).

    Examples
    --------
    >>> boxes = item_boxes([0, 0, 0], 0, [1, 1, 1], "box")
    >>> len(boxes), boxes[0].min(axis=0).tolist(), boxes[0].max(axis=0).tolist()
    (1, [-0.5, -0.5, 0.0], [0.5, 0.5, 1.0])
    """
    R = rotation(yaw)
    sx, sy, sz = (float(v) for v in size)
    out = []
    for x0, x1, y0, y1, z0, z1 in SHAPES.get(shape, SHAPES["box"]):
        local = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                          [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]])
        local = local * np.array([sx, sy, sz])
        out.append(local @ R.T + np.asarray(position, dtype=float))
    return out


def look_at(eye: Sequence[float], target: Sequence[float]) -> np.ndarray:
    """A 3x3 world-to-camera rotation (rows: right, up, forward) for a camera at ``eye``."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    fwd = target - eye
    n = np.linalg.norm(fwd)
    fwd = fwd / n if n > 0 and np.isfinite(n) else np.array([0.0, 1.0, 0.0])
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    n = np.linalg.norm(right)
    if not (n > 1e-9):  # looking straight up or down: any horizontal 'right' will do
        right, n = np.array([1.0, 0.0, 0.0]), 1.0
    right = right / n
    up = np.cross(right, fwd)
    return np.vstack([right, up, fwd])


def project(points: np.ndarray, eye: Sequence[float], target: Sequence[float],
            focal: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection: ``(uv, depth)`` of Nx3 world points seen from ``eye``.

    Examples
    --------
    >>> uv, depth = project(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), [0, -5, 0], [0, 0, 0])
    >>> uv.round(3).tolist(), depth.tolist()
    ([[0.0, 0.0], [0.2, 0.0]], [5.0, 5.0])
    """
    R = look_at(eye, target)
    cam = (np.asarray(points, float) - np.asarray(eye, float)) @ R.T
    depth = np.maximum(cam[:, 2], 1e-6)
    return focal * cam[:, :2] / depth[:, None], cam[:, 2]


def _camera(items) -> tuple[np.ndarray, np.ndarray]:
    pts = np.array([it["position"] for it in items], float) if items else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    centre[2] = 0.0
    extent = max(float(np.max(hi[:2] - lo[:2])), 2.0)
    eye = centre + np.array([-0.9 * extent, -1.4 * extent, 1.1 * extent])
    target = centre + np.array([0.0, 0.0, 0.3])
    eye[2] = max(eye[2], 2.5)
    return eye, target


def _grid(lo: float, hi: float, most: int = 60) -> np.ndarray:
    """Floor grid lines from ``lo`` to ``hi``: every metre, or a coarser round step so that
    there are at most ``most`` of them.

    >>> _grid(-0.5, 2.5).tolist(), len(_grid(0, 1e6)) <= 61
    ([-1.0, 0.0, 1.0, 2.0, 3.0], True)
    """
    step = 1.0
    while (hi - lo) / step > most:
        step *= 10.0
    return np.arange(math.floor(lo / step), math.ceil(hi / step) + 1) * step


def _shade(colour: str, normal: np.ndarray) -> tuple:
    from matplotlib.colors import to_rgb
    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)
    k = 0.55 + 0.45 * abs(float(np.dot(normal, light)))
    return tuple(min(1.0, c * k) for c in to_rgb(colour))


def draw_scene(items: Sequence[Mapping], scene_of: Mapping[str, int], path,
               links: Iterable[tuple[Sequence[float], Sequence[float]]] = (),
               used: Iterable[tuple[str, str]] = (), title: str = "") -> str:
    """Draw the top view and a perspective view of a scene into ``path`` (PNG or SVG), or
    into each of a list of paths (drawn once, saved in each format); returns ``path``.

    Parameters
    ----------
    items : the scene's items (primitive data plus ``id``): ``position``, ``yaw``,
        ``size``, ``shape``, ``features`` (name -> ``{kind, at}``).
    scene_of : item id -> index of the detected scene it belongs to; the others are
        drawn as wireframes.
    links : pairs of world points (joined virtual features) drawn as lines.
    used : ``(item id, feature name)`` of used features (filled dots).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    used = set(map(tuple, used))
    links = list(links)
    fig, (top, persp) = plt.subplots(1, 2, figsize=(13, 6.2))
    _draw_top(top, items, scene_of, links, used)
    _draw_perspective(persp, items, scene_of)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    for p in ([path] if isinstance(path, (str, bytes)) or hasattr(path, "__fspath__") else path):
        # no date and fixed ids in an SVG: the same scene gives the same file (docs/batch.md)
        svg = str(p).lower().endswith(".svg")
        with plt.rc_context({"svg.hashsalt": "ernest"}):
            fig.savefig(p, dpi=110, metadata={"Date": None} if svg else None)
    plt.close(fig)
    return path


def _draw_top(top, items, scene_of, links, used) -> None:
    """The top view: footprints, ids, orientation arrows, virtual features, links. One
    collection per kind of mark: thousands of single artists make matplotlib slow."""
    from matplotlib.collections import LineCollection, PolyCollection
    flat, solid, solid_c, wire = [], [], [], []
    arrows, feats = [], {}
    for it in sorted(items, key=lambda i: (i.get("shape") not in FLAT, i["position"][2])):
        k = scene_of.get(it["id"])
        colour = SCENE_COLOURS[k % len(SCENE_COLOURS)] if k is not None else None
        boxes = item_boxes(it["position"], it["yaw"], it["size"], it.get("shape", "box"))
        for box in boxes:
            poly = box[4:8, :2]
            if it.get("shape") in FLAT:
                flat.append((poly, "0.93" if colour else "none"))
            elif colour:
                solid.append(poly)
                solid_c.append(colour)
            else:
                wire.append(poly)
        x, y = it["position"][:2]
        if it.get("shape") in FLAT:
            corner = boxes[0][3]
            top.text(corner[0] + 0.05, corner[1] - 0.05, it["id"], fontsize=7, ha="left", va="top")
            continue
        a = math.radians(it["yaw"])
        r = 0.35 * float(it["size"][0])
        arrows.append((x, y, r * math.cos(a), r * math.sin(a)))
        top.text(x, y, it["id"], fontsize=6.5, ha="center", va="top", color="0.1")
        for fname, f in (it.get("features") or {}).items():
            fc = FEATURE_COLOURS.get(f["kind"], "#2ca02c")
            filled = (it["id"], fname) in used
            feats.setdefault((fc, filled), []).append(f["at"][:2])
    if flat:
        top.add_collection(PolyCollection([p for p, _ in flat], facecolors=[c for _, c in flat],
                                          edgecolors="0.3", linewidths=1.2, zorder=0))
    if solid:
        top.add_collection(PolyCollection(solid, facecolors=solid_c, edgecolors="black",
                                          linewidths=0.6, alpha=0.85))
    if wire:
        top.add_collection(PolyCollection(wire, facecolors="none", edgecolors="0.45",
                                          linewidths=0.7, linestyles="--"))
    if arrows:
        ax_ = np.array(arrows, float)
        top.quiver(ax_[:, 0], ax_[:, 1], ax_[:, 2], ax_[:, 3], angles="xy", scale_units="xy", scale=1,
                   color="0.2", width=0.002, headwidth=4, headlength=5)
    for (fc, filled), pts in feats.items():
        pts = np.array(pts, float)
        top.scatter(pts[:, 0], pts[:, 1], s=20, edgecolors=fc, facecolors=fc if filled else "none",
                    linewidths=1.0, zorder=3)
    if links:
        top.add_collection(LineCollection([[a[:2], b[:2]] for a, b in links], colors="black", linewidths=1.2))
    top.set_aspect("equal")
    top.autoscale_view()
    top.margins(0.08)
    top.set_title("top view")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(True, lw=0.3, alpha=0.5)


def _draw_perspective(persp, items, scene_of) -> None:
    """The perspective view: scenes solid and shaded, other items as wireframes, floor grid."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Polygon
    eye, target = _camera(items)
    faces = []     # (depth, polygon uv, facecolour)
    wires = []
    for it in items:
        k = scene_of.get(it["id"])
        colour = SCENE_COLOURS[k % len(SCENE_COLOURS)] if k is not None else None
        for box in item_boxes(it["position"], it["yaw"], it["size"], it.get("shape", "box")):
            uv, depth = project(box, eye, target)
            if it.get("shape") in FLAT:
                persp.add_patch(Polygon(uv[4:8], closed=True, facecolor="0.93" if colour else "none",
                                        edgecolor="0.3", linewidth=1.0, zorder=0))
                continue
            if colour is None:
                wires.extend(uv[[i, j]] for i, j in BOX_EDGES)
                continue
            for face in BOX_FACES:
                pts = box[list(face)]
                normal = np.cross(pts[1] - pts[0], pts[3] - pts[0])
                n = np.linalg.norm(normal)
                normal = normal / n if n else normal
                faces.append((float(depth[list(face)].mean()), uv[list(face)], _shade(colour, normal)))
    # one collection each: thousands of single patches make matplotlib slow (400-item scenes)
    ordered = sorted(faces, key=lambda t: -t[0])
    if ordered:
        persp.add_collection(PolyCollection([f[1] for f in ordered], facecolors=[f[2] for f in ordered],
                                            edgecolors="black", linewidths=0.4))
    if wires:
        persp.add_collection(LineCollection(wires, colors="0.4", linewidths=0.6))
    # the floor grid
    pts = np.array([it["position"] for it in items], float) if items else np.zeros((1, 3))
    lo, hi = pts.min(axis=0) - 0.5, pts.max(axis=0) + 0.5
    for x in _grid(lo[0], hi[0]):
        uv, _ = project(np.array([[x, lo[1], 0], [x, hi[1], 0]]), eye, target)
        persp.plot(uv[:, 0], uv[:, 1], "-", color="0.85", lw=0.5, zorder=0)
    for y in _grid(lo[1], hi[1]):
        uv, _ = project(np.array([[lo[0], y, 0], [hi[0], y, 0]]), eye, target)
        persp.plot(uv[:, 0], uv[:, 1], "-", color="0.85", lw=0.5, zorder=0)
    persp.set_aspect("equal")
    persp.autoscale_view()
    persp.axis("off")
    persp.set_title("perspective view (scenes solid, other items wireframe)")
