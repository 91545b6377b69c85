"""Debug drawing: region outlines coloured by label, labels, axes, bar holes and
cluster hulls over the image (``ernest segment --debug DIR``)."""
from __future__ import annotations

import cv2
import numpy as np

LABEL_COLOURS = {"BOLT": (0, 0, 255), "CUBE": (255, 0, 0), "BAR": (0, 200, 255),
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
        col = LABEL_COLOURS.get(r["label"], (128, 128, 128))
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
    colours: kit colours as themselves, background grey, shadow dark blue, separators black,
    foreign colours magenta."""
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
