"""Debug drawing: region outlines coloured by label, labels, axes, bar holes and
cluster hulls over the image (``ernest segment --debug DIR``)."""
from __future__ import annotations

import cv2
import numpy as np

LABEL_COLORS = {"BOLT": (0, 0, 255), "CUBE": (255, 0, 0), "BAR": (0, 200, 255),
                 "RNUT": (0, 128, 255), "RING": (255, 0, 200), "FELLY": (0, 0, 128),
                 "SOCKET": (255, 255, 255), "UNKNOWN": (128, 128, 128), "SHADOW": (0, 0, 0)}


def draw_regions(image: np.ndarray, regions: dict) -> np.ndarray:
    """A copy of ``image`` with the regions and clusters of ``regions`` drawn on it."""
    out = (image.astype(np.float32) * 0.6 + 40).astype(np.uint8)
    by_id = {r["id"]: r for r in regions["regions"]}
    for k, cl in enumerate(regions["clusters"]):
        pts = np.concatenate([np.asarray(by_id[i]["polygon"], np.int32).reshape(-1, 2)
                              for i in cl if len(by_id[i]["polygon"])])
        if len(pts) >= 3:
            hull = cv2.convexHull(pts)
            cv2.polylines(out, [hull], True, (255, 255, 255), 1, cv2.LINE_AA)
            x, y = hull.reshape(-1, 2).min(axis=0)
            cv2.putText(out, f"C{k}", (int(x), max(10, int(y) - 3)), cv2.FONT_HERSHEY_SIMPLEX,
                        0.4, (255, 255, 255), 1, cv2.LINE_AA)
    for a, b in regions.get("adjacency", []):
        pa, pb = by_id[a]["center"], by_id[b]["center"]
        cv2.line(out, tuple(map(int, pa)), tuple(map(int, pb)), (200, 200, 200), 1, cv2.LINE_AA)
    for r in regions["regions"]:
        col = LABEL_COLORS.get(r["label"], (128, 128, 128))
        poly = np.asarray(r["polygon"], np.int32).reshape(-1, 1, 2)
        if len(poly) >= 2:
            cv2.polylines(out, [poly], True, col, 2 if r["label"] != "SHADOW" else 1, cv2.LINE_AA)
        if r["label"] == "SHADOW":
            continue
        a0, a1 = r["axis"]
        cv2.line(out, tuple(map(int, a0)), tuple(map(int, a1)), col, 1, cv2.LINE_AA)
        for hx, hy in r["features"].get("hole_positions", []) if r["label"] == "BAR" else []:
            cv2.circle(out, (int(hx), int(hy)), 3, (0, 255, 0), 1, cv2.LINE_AA)
        cx, cy = map(int, r["center"])
        text = f"{r['id']}:{r['label']}"
        if r["label"] == "BAR":
            text += str(r["features"].get("bar_holes", ""))
        cv2.putText(out, text, (cx - 12, cy + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(out, text, (cx - 12, cy + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def draw_classes(image: np.ndarray) -> np.ndarray:
    """The pixel classes of :func:`~baufix_kb.vision.segment.classify_pixels` in false
    colors: kit colors as themselves, background grey, shadow dark blue, separators black,
    foreign colors magenta."""
    from . import parts as P
    from .segment import CLASS_NAMES, classify_pixels, normalize_illumination
    cls = classify_pixels(normalize_illumination(image))
    table = np.zeros((256, 3), np.uint8)
    table[CLASS_NAMES.index("background")] = (128, 128, 128)
    table[CLASS_NAMES.index("shadow")] = (90, 40, 40)
    table[CLASS_NAMES.index("other")] = (255, 0, 255)
    for name, bgr in P.PALETTE.items():
        table[CLASS_NAMES.index(name)] = bgr
    return table[cls]


# ----------------------------------------------------------------------------- annotated.png

#: Outline colors of the detected assemblies (BGR), in the order of their names.
ASSEMBLY_COLORS = [(0, 0, 230), (230, 90, 0), (0, 170, 0), (200, 0, 200), (0, 150, 230),
                    (140, 70, 20), (90, 0, 160), (20, 130, 130)]
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _text(img, text, org, scale, color=(255, 255, 255), back=(0, 0, 0), thickness=1):
    """Text with a dark halo, readable on any background."""
    cv2.putText(img, text, org, _FONT, scale, back, thickness + 2, cv2.LINE_AA)
    cv2.putText(img, text, org, _FONT, scale, color, thickness, cv2.LINE_AA)


def _leaves(tree: dict) -> list:
    if "primitive" in tree:
        return [str(tree["primitive"])]
    return [leaf for p in tree.get("parts", ()) for leaf in _leaves(p)]


def _subassemblies(tree: dict, depth: int = 1):
    """(depth, leaves) of every nested subassembly: a composite node of the root's concept."""
    for part in tree.get("parts", ()):
        if "primitive" not in part and part.get("concept") == tree.get("concept"):
            yield depth, _leaves(part)
            yield from _subassemblies(part, depth + 1)
        elif "primitive" not in part:
            yield from _subassemblies(dict(part, concept=tree.get("concept")), depth)


def _hull(regions_by_id: dict, ids, grow: float):
    pts = []
    for i in ids:
        r = regions_by_id.get(str(i))
        if r is not None:
            pts += list(r.get("polygon") or [r["center"]])
    if len(pts) < 3:
        return None
    hull = cv2.convexHull(np.asarray(pts, np.float32).reshape(-1, 1, 2)).reshape(-1, 2)
    centre = hull.mean(axis=0)
    radius = max(float(np.linalg.norm(hull - centre, axis=1).mean()), 1.0)
    return centre + (hull - centre) * (1 + grow / radius)


def draw_annotated(image, regions: dict, result: dict, neglected=("SHADOW",)) -> np.ndarray:
    """``annotated.png`` of ``ernest analyze --kb baufix``: readable on its own.

    Each region shows ``id:LABEL`` with its full label and its id from regions.json. Each
    detected assembly gets an outline in its own color, its name at the outline (``c2_a0``,
    the name used in ``plans.txt``, ``result.json`` and ``mfg_c2_a0.dot``) and thinner
    outlines around its subassemblies. A legend below the image lists every assembly with
    its cluster, bolts, degree of assemblage and regions.

    ``regions`` is the regions.json document, ``result`` the JSON result of the analysis
    (``clusters`` → ``assemblies`` with ``name``, ``regions``, ``tree``). ``image`` may be
    None, and then the region outlines are drawn on grey.
    """
    if image is None:
        w = int((regions.get("image") or {}).get("width", 640))
        h = int((regions.get("image") or {}).get("height", 480))
        image = np.full((h, w, 3), 235, np.uint8)
        for r in regions["regions"]:
            poly = np.asarray(r.get("polygon") or [], np.int32).reshape(-1, 1, 2)
            if len(poly) >= 3:
                cv2.polylines(image, [poly], True, (120, 120, 120), 1)
    h, w = image.shape[:2]
    scale = max(0.35, min(1.2, w / 1600))
    out = image.copy()
    by_id = {str(r["id"]): r for r in regions["regions"]}
    assemblies = [(c, a) for c in result.get("clusters", ()) for a in c.get("assemblies", ())]
    for k, (_c, a) in enumerate(assemblies):
        color = ASSEMBLY_COLORS[k % len(ASSEMBLY_COLORS)]
        for depth, leaves in _subassemblies(a.get("tree") or {}):
            hull = _hull(by_id, leaves, max(2.0, 8.0 - 3 * depth))
            if hull is not None:
                cv2.polylines(out, [hull.astype(np.int32).reshape(-1, 1, 2)], True, color, 1,
                              cv2.LINE_AA)
        hull = _hull(by_id, a.get("regions", ()), 12.0)
        if hull is not None:
            cv2.polylines(out, [hull.astype(np.int32).reshape(-1, 1, 2)], True, color, 2,
                          cv2.LINE_AA)
            x, y = hull.min(axis=0)
            _text(out, a["name"], (int(max(2, x)), int(max(14, y - 4))), scale * 1.3, color,
                  (255, 255, 255), 2)
    for r in regions["regions"]:
        if r["label"] in neglected:
            continue
        text = f"{r['id']}:{r['label']}"
        (tw, _th), _ = cv2.getTextSize(text, _FONT, scale, 1)
        cx, cy = (int(v) for v in r["center"])
        _text(out, text, (cx - tw // 2, cy + 4), scale)
    _draw_difficulties(out, by_id, result, scale)
    return _with_legend(out, assemblies, scale)


def _draw_difficulties(out: np.ndarray, by_id: dict, result: dict, scale: float) -> None:
    """``C<index> D=<difficulty>`` below every cluster of more than one part (thesis 6.2)."""
    h, w = out.shape[:2]
    for c in result.get("clusters", ()):
        d = (c.get("difficulty") or {}).get("D")
        if d is None or (c["difficulty"].get("x") or {}).get("P", 0) < 2:
            continue
        hull = _hull(by_id, c.get("regions", ()), 6.0)
        if hull is None:
            continue
        x, y = hull[:, 0].min(), hull[:, 1].max()
        text = f"C{c.get('index')} D={d:.2f}"
        (tw, th), _ = cv2.getTextSize(text, _FONT, scale * 1.1, 1)
        org = (int(min(max(2, x), w - tw - 2)), int(min(max(th + 2, y + th + 4), h - 4)))
        _text(out, text, org, scale * 1.1, (0, 255, 255), (0, 0, 0), 1)


def _with_legend(img: np.ndarray, assemblies, scale) -> np.ndarray:
    """``img`` with a white strip below: one line per assembly, in its color."""
    line = int(22 * scale / 0.45)
    rows = [("assemblies (names as in plans.txt and result.json):", (0, 0, 0))]
    for k, (c, a) in enumerate(assemblies):
        regs = ",".join(str(i) for i in a.get("regions", ()))
        d = (c.get("difficulty") or {}).get("D")
        rows.append((f"{a['name']}: cluster {c.get('index')}, {a.get('bolts', '?')} bolts, "
                     f"alpha {c.get('alpha', 0):.3g}, regions {regs}"
                     + (f", difficulty D {d:.2f}" if d is not None else ""),
                     ASSEMBLY_COLORS[k % len(ASSEMBLY_COLORS)]))
    if not assemblies:
        rows = [("no assembly detected", (0, 0, 0))]
    strip = np.full((line * len(rows) + line // 2, img.shape[1], 3), 255, np.uint8)
    for i, (text, color) in enumerate(rows):
        cv2.putText(strip, text, (6, line * (i + 1) - line // 4), _FONT, scale, color, 1,
                    cv2.LINE_AA)
    return np.vstack([img, strip])
