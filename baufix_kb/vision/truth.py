"""Ground truth as recogniser output: the "corrected input" of thesis 6.3 (Fig. 6.5).

:func:`truth_to_regions` turns a ``truth.json`` dict into a ``regions.json`` dict with
every visible part as a region carrying its true label and colour (confidence 1), its
true principal axis, bolt head and bar hole positions, and the adjacency and clusters
computed exactly as :func:`~baufix_kb.vision.segmenter.segment_image` computes them (small
dilation of the visible outlines).

Examples
--------
>>> from baufix_kb.vision.render import render_scene
>>> from baufix_kb.vision.layout import AssemblySpec, PartSpec, ChainLink
>>> spec = AssemblySpec({"BOLT1": PartSpec("BOLT1", "BOLT", "red"),
...                      "CUBE1": PartSpec("CUBE1", "CUBE", "yellow")},
...                     {"BOLT1": [ChainLink("CUBE1", 0)]})
>>> _, truth = render_scene([spec], seed=2, size=(320, 240), loose=0)
>>> r = truth_to_regions(truth)
>>> [x["label"] for x in r["regions"]], r["clusters"]
(['BOLT', 'CUBE'], [[1, 2]])
"""
from __future__ import annotations

import cv2
import numpy as np

from ernest.errors import InputError

from ..jsonfiles import check_truth
from .segment import _round, assemble_regions, region_features


def truth_to_regions(truth: dict) -> dict:
    """A regions.json-shaped dict from ground truth (see module docstring).

    Raises
    ------
    InputError
        If ``truth`` breaks ``truth.schema.json`` (the message gives the JSON path) or
        names a part id twice.
    """
    check_truth(truth)
    try:
        w, h = int(truth["image"]["width"]), int(truth["image"]["height"])
        parts = sorted(truth["parts"], key=lambda p: p.get("z", 0))
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"not a truth dict: missing {exc}") from None
    raw = []
    for p in parts:
        poly = np.asarray(p.get("polygon") or [], np.int32).reshape(-1, 2)
        if len(poly) < 3:
            continue
        lo = np.maximum(poly.min(axis=0), 0)
        hi = np.minimum(poly.max(axis=0) + 1, (w, h))
        if (hi <= lo).any():
            continue
        m = np.zeros((hi[1] - lo[1], hi[0] - lo[0]), np.uint8)
        cv2.fillPoly(m, [poly - lo], 1)
        if not m.any():
            continue
        f = region_features(m.astype(bool), (int(lo[0]), int(lo[1])))
        feats = {k: _round(f[k], 3) for k in ("area", "filled_area", "perimeter", "length",
                                              "width", "elongation", "aspect", "solidity",
                                              "extent", "compactness", "hu", "holes", "taper")}
        tf = p.get("features", {})
        axis = tf.get("axis", f["axis"])
        if p["label"] == "BAR":
            feats["bar_holes"] = p.get("holes", len(tf.get("holes", [])))
            feats["hole_positions"] = tf.get("holes", [])
        if p["label"] == "BOLT" and "head" in tf:
            feats["head"] = tf["head"]
        if p["label"] == "CUBE" and "holes" in tf:
            feats["hole_positions"] = tf["holes"]
        raw.append({
            "id": int(p["id"]),
            "label": p["label"],
            "color": p["color"],
            "confidence": 1.0,
            "alternatives": [],
            "polygon": [[int(x), int(y)] for x, y in poly],
            "center": _round(f["center"]),
            "area": int(f["area"]),
            "axis": axis,
            "features": feats,
            "truth_id": int(p["id"]),
            "_bbox": (int(lo[0]), int(lo[1]), int(m.shape[1]), int(m.shape[0])),
            "_mask": m.astype(bool),
        })
    raw.sort(key=lambda r: r["id"])
    out = assemble_regions(raw, (h, w))
    out["source"] = "truth"
    return out


def flat_mask(truth: dict) -> np.ndarray:
    """The flat truth's visible polygons as an instance mask (later parts on top)."""
    h, w = truth["image"]["height"], truth["image"]["width"]
    mask = np.zeros((h, w), np.int32)
    for p in sorted(truth["parts"], key=lambda q: q.get("z", 0)):
        poly = np.asarray(p.get("polygon") or [], np.int32).reshape(-1, 2)
        if len(poly) >= 3:
            cv2.fillPoly(mask, [poly], int(p["id"]))
    return mask
