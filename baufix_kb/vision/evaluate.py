"""Matching recognised regions to ground-truth parts, and the scores of a recognition.

A region and a truth part (outlines rasterised, holes filled) are candidates if they share
at least half of the smaller of the two; every truth part keeps the candidate region of
largest intersection over union. Label accuracy counts, over truth parts, those whose
matched region carries their label (a part without a region counts as wrong).

Examples
--------
>>> from baufix_kb.vision.truth import truth_to_regions
>>> from baufix_kb.vision.render import render_scene
>>> from baufix_kb.vision.layout import AssemblySpec, PartSpec, ChainLink
>>> spec = AssemblySpec({"BOLT1": PartSpec("BOLT1", "BOLT", "red"),
...                      "CUBE1": PartSpec("CUBE1", "CUBE", "yellow")},
...                     {"BOLT1": [ChainLink("CUBE1", 0)]})
>>> _, truth = render_scene([spec], seed=2, size=(320, 240), loose=0)
>>> score(truth_to_regions(truth), truth)["label_accuracy"]
1.0
"""
from __future__ import annotations

import cv2
import numpy as np


def _raster(polys_ids, h, w):
    lab = np.zeros((h, w), np.int32)
    for pid, poly in polys_ids:
        if len(poly) >= 3:
            cv2.fillPoly(lab, [np.asarray(poly, np.int32)], int(pid))
    return lab


def match(regions: dict, truth: dict) -> dict:
    """For every truth part id the id of its region (or None)."""
    w, h = truth["image"]["width"], truth["image"]["height"]
    parts = sorted(truth["parts"], key=lambda p: p.get("z", 0))
    tlab = _raster([(p["id"], p["polygon"]) for p in parts], h, w)
    areas = {p["id"]: max(1, int(np.count_nonzero(tlab == p["id"]))) for p in parts}
    best = {}
    for r in regions["regions"]:
        if r["label"] == "SHADOW" or len(r["polygon"]) < 3:
            continue
        m = np.zeros((h, w), np.uint8)
        cv2.fillPoly(m, [np.asarray(r["polygon"], np.int32)], 1)
        ids, counts = np.unique(tlab[m > 0], return_counts=True)
        ra = max(1, int(m.sum()))
        for pid, c in zip(ids, counts):
            if pid == 0:
                continue
            if c >= 0.5 * min(ra, areas[int(pid)]):
                iou = c / (ra + areas[int(pid)] - c)
                cur = best.get(int(pid))
                if cur is None or iou > cur[1]:
                    best[int(pid)] = (r["id"], float(iou))
    return {p["id"]: (best[p["id"]][0] if p["id"] in best else None) for p in truth["parts"]}


def score(regions: dict, truth: dict, min_visible: float = 0.8) -> dict:
    """Label, colour and cluster scores of ``regions`` against ``truth``.

    Returns a dict with ``parts`` (truth parts at least ``min_visible`` visible),
    ``label_correct``, ``color_correct``, ``label_accuracy``, ``color_accuracy``,
    ``assemblies``, ``clusters_complete`` (assemblies whose regions all lie in one
    cluster), ``clusters_correct`` (complete, and nothing of another assembly in that
    cluster; loose parts may touch it), ``bars`` / ``bar_holes_correct`` (correctly
    labeled bars whose number of holes is right), ``bolts`` / ``bolt_directions_correct``
    (correctly labeled bolts whose head-to-tip direction is within 25 degrees) and
    ``confusion`` {(truth, found): count}.
    """
    m = match(regions, truth)
    by_id = {r["id"]: r for r in regions["regions"]}
    n = lc = cc = 0
    bars = bars_ok = bolts = bolts_ok = 0
    confusion = {}
    for p in truth["parts"]:
        if p["visible_fraction"] < min_visible:
            continue
        n += 1
        r = by_id.get(m[p["id"]]) if m[p["id"]] is not None else None
        found = r["label"] if r else "MISSING"
        confusion[(p["label"], found)] = confusion.get((p["label"], found), 0) + 1
        lc += found == p["label"]
        cc += bool(r) and r["color"] == p["color"]
        if found == p["label"] == "BAR":
            bars += 1
            bars_ok += r["features"].get("bar_holes") == p.get("holes")
        if found == p["label"] == "BOLT" and "direction" in p["features"]:
            bolts += 1
            d = r["features"].get("direction")
            bolts_ok += bool(d) and float(np.dot(d, p["features"]["direction"])) > 0.9
    cluster_of = {i: k for k, g in enumerate(regions["clusters"]) for i in g}
    owner = {}
    for p in truth["parts"]:
        if m[p["id"]] is not None:
            owner[m[p["id"]]] = p["assembly"]
    ok = complete = 0
    assemblies = truth["assemblies"]
    for a in assemblies:
        rids = [m[i] for i in a["parts"] if m.get(i) is not None]
        cl = {cluster_of.get(r) for r in rids}
        if len(cl) == 1 and None not in cl:
            complete += 1
            members = regions["clusters"][cl.pop()]
            if all(owner.get(r, a["index"]) == a["index"] for r in members
                   if r in owner and owner[r] is not None):
                ok += 1
    return {
        "parts": n, "label_correct": lc, "color_correct": cc,
        "label_accuracy": lc / n if n else 1.0, "color_accuracy": cc / n if n else 1.0,
        "assemblies": len(assemblies), "clusters_correct": ok, "clusters_complete": complete,
        "bars": bars, "bar_holes_correct": bars_ok,
        "bolts": bolts, "bolt_directions_correct": bolts_ok,
        "confusion": confusion,
    }


def cluster_measures(regions: dict, truth: dict | None = None) -> list:
    """The four influencing factors of thesis 6.2 for every cluster of ``regions``.

    ``P`` the number of visible parts (object regions, shadows and unknown regions not
    counted), ``B`` the number of visible bolts, ``A`` the mean number of adjacent objects
    ``A(C) = 1/P sum_p A(p)`` (neighbours within the cluster), and -- when ``truth`` is
    given -- ``O`` the mean degree of perspective occlusion ``O(C) = 1 - 1/P sum_p v(p)``
    with ``v(p)`` the visible fraction of the truth part a region shows (its size over
    the size it would have unoccluded, capped at 1); without truth ``O`` is None.

    Returns a list of dicts ``{"cluster", "P", "B", "A", "O"}`` in cluster order.

    Examples
    --------
    >>> r = {"regions": [{"id": 1, "label": "BOLT", "adjacent": [2]},
    ...                  {"id": 2, "label": "BAR", "adjacent": [1, 3]},
    ...                  {"id": 3, "label": "CUBE", "adjacent": [2]}], "clusters": [[1, 2, 3]]}
    >>> cluster_measures(r)
    [{'cluster': 0, 'P': 3, 'B': 1, 'A': 1.333, 'O': None}]
    """
    by_id = {r["id"]: r for r in regions["regions"]}
    vis = {}
    if truth is not None:
        m = match(regions, truth)
        tp = {p["id"]: p for p in truth["parts"]}
        vis = {rid: tp[pid]["visible_fraction"] for pid, rid in m.items() if rid is not None}
    out = []
    for k, cl in enumerate(regions["clusters"]):
        objs = [i for i in cl if by_id[i]["label"] not in ("SHADOW", "UNKNOWN")]
        n = len(objs)
        inside = set(objs)
        adj = [sum(1 for j in by_id[i].get("adjacent", []) if j in inside) for i in objs]
        occl = None
        if truth is not None and n:
            occl = round(1.0 - sum(min(1.0, vis.get(i, 0.0)) for i in objs) / n, 3)
        out.append({"cluster": k, "P": n, "B": sum(by_id[i]["label"] == "BOLT" for i in objs),
                    "A": round(sum(adj) / n, 3) if n else 0.0, "O": occl})
    return out
