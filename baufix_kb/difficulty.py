"""The difficulty of detecting assemblies in a cluster of labeled regions (thesis 6.2).

Four features of a cluster C (:func:`cluster_features`):

- ``P(C)`` the number of visible parts (object regions; shadows and unknown regions are
  not counted), ``B(C)`` the number of visible bolts;
- ``A(C) = 1/P sum_p A(p)``, ``A(p)`` the number of objects of C adjacent to p (the
  adjacency the analysis uses, ``regions.json``);
- ``O(C) = 1 - 1/P sum_p v(p)`` with the visibility ``v(p) = min(1, s(p) / s̄(p))``, ``s(p)``
  the region's size in pixels and ``s̄(p)`` the size a part of its kind shows unoccluded.

``s̄`` is ``k · S̄(kind)``: :data:`EXPECTED_MM2` gives the area in mm² a part of each kind
shows of itself when nothing of another object covers it (median over 60 rendered training
scenes, ``tools/expected_sizes.py``), and ``k`` (px² per mm²) is estimated per image as
the 75th percentile of ``s(p)/S̄(kind)`` over its regions of fixed size (all but bolts,
whose length varies) -- most parts of an image are unoccluded, so that percentile is the
image's scale, whatever the camera distance. Without such regions, bolts give ``k``.

A Mamdani–Assilian fuzzy classifier (:mod:`ernest.fuzzy`) maps x(C) = (P, B, A, O) to the
difficulty D in [0, 1]: the default classifier is ``baufix_kb/difficulty.yaml`` (fitted,
``ernest evaluate --fit``), the thesis' worked example ``difficulty_thesis.yaml``.

Examples
--------
>>> data = {"regions": [
...     {"id": 1, "label": "BOLT", "area": 700, "adjacent": [2]},
...     {"id": 2, "label": "CUBE", "area": 2832, "adjacent": [1, 3]},
...     {"id": 3, "label": "CUBE", "area": 1416, "adjacent": [2]}]}
>>> x = cluster_features(data, [1, 2, 3])
>>> x["P"], x["B"], x["A"], round(x["O"], 2)
(3, 1, 1.333, 0.14)
>>> difficulty_record(data, [1, 2, 3])["D"] < 0.25
True
"""
from __future__ import annotations

import os
from functools import lru_cache

import numpy as np

from ernest.fuzzy import FuzzyClassifier, load_classifier

HERE = os.path.dirname(os.path.abspath(__file__))
#: the shipped classifiers
DEFAULT_CLASSIFIER = os.path.join(HERE, "difficulty.yaml")
THESIS_CLASSIFIER = os.path.join(HERE, "difficulty_thesis.yaml")

#: S̄: area (mm², at 1 px/mm) a part of each kind shows unoccluded by other objects, the
#: median of ``own_area / scale²`` of the flat renderer's truth over 60 training scenes
#: (seeds 910000-910059, ``python tools/expected_sizes.py``); a bar by its number of holes
EXPECTED_MM2 = {"BOLT": 168.0, "BAR3": 690.0, "BAR5": 1229.0, "BAR7": 1626.0, "CUBE": 683.0,
                "RNUT": 121.0, "RING": 76.0, "FELLY": 413.0, "SOCKET": 200.0}
#: labels that are not parts
NOT_PARTS = ("SHADOW", "UNKNOWN")
#: the percentile of s(p)/S̄ that estimates the image's scale
SCALE_PERCENTILE = 75.0


def expected_key(region: dict) -> str | None:
    """The key of :data:`EXPECTED_MM2` for a region (``BAR5`` for a bar of 5 holes; a bar
    whose holes are not known counts as one of 5), None for non-parts."""
    label = region.get("label")
    if label == "BAR":
        holes = (region.get("features") or {}).get("bar_holes")
        return f"BAR{holes}" if f"BAR{holes}" in EXPECTED_MM2 else "BAR5"
    return label if label in EXPECTED_MM2 else None


def _area(region: dict) -> float:
    a = region.get("area")
    if a is None:
        a = (region.get("features") or {}).get("area", 0)
    return float(a or 0.0)


def image_scale(data: dict) -> float | None:
    """k, pixels² per mm² of the image the regions come from (see the module docstring), or
    None if no region is a part."""
    fixed, bolts = [], []
    for r in data.get("regions") or ():
        key = expected_key(r)
        if key is None or _area(r) <= 0:
            continue
        (bolts if key == "BOLT" else fixed).append(_area(r) / EXPECTED_MM2[key])
    ratios = fixed or bolts
    return float(np.percentile(ratios, SCALE_PERCENTILE)) if ratios else None


def _adjacency(data: dict) -> dict[str, set[str]]:
    adj: dict[str, set[str]] = {}
    for r in data.get("regions") or ():
        for q in r.get("adjacent") or ():
            adj.setdefault(str(r["id"]), set()).add(str(q))
            adj.setdefault(str(q), set()).add(str(r["id"]))
    for a, b in data.get("adjacency") or ():
        adj.setdefault(str(a), set()).add(str(b))
        adj.setdefault(str(b), set()).add(str(a))
    return adj


def cluster_features(data: dict, cluster, scale: float | None = None, adjacency=None) -> dict:
    """x(C) = {"P", "B", "A", "O"} of the cluster (region ids) of a regions.json dict;
    ``scale`` k (:func:`image_scale` of ``data`` if None), ``adjacency`` {id: ids} (from
    ``data`` if None). A (3 decimals) and O (3 decimals) are 0 for a cluster without parts."""
    by_id = {str(r["id"]): r for r in data.get("regions") or ()}
    objs = [str(i) for i in cluster if str(i) in by_id and by_id[str(i)].get("label") not in NOT_PARTS]
    n = len(objs)
    if n == 0:
        return {"P": 0, "B": 0, "A": 0.0, "O": 0.0}
    adj = _adjacency(data) if adjacency is None else adjacency
    inside = set(objs)
    a = sum(len({str(q) for q in adj.get(i, ())} & inside - {i}) for i in objs) / n
    k = image_scale(data) if scale is None else scale
    vis = []
    for i in objs:
        key = expected_key(by_id[i])
        if k is None or key is None:
            vis.append(1.0)
        else:
            vis.append(min(1.0, _area(by_id[i]) / (k * EXPECTED_MM2[key])))
    return {"P": n, "B": sum(by_id[i]["label"] == "BOLT" for i in objs),
            "A": round(a, 3), "O": round(1.0 - float(np.mean(vis)), 3)}


@lru_cache(maxsize=8)
def _classifier(path: str, mtime: float) -> FuzzyClassifier:
    return load_classifier(path)


def classifier(path: str | None = None) -> FuzzyClassifier:
    """The classifier of ``path`` (default: the shipped :data:`DEFAULT_CLASSIFIER`), read once
    while the file is unchanged."""
    path = DEFAULT_CLASSIFIER if path is None else str(path)
    try:
        mtime = os.stat(path).st_mtime
    except OSError:
        mtime = -1.0        # load_classifier reports the missing file
    return _classifier(path, mtime)


def difficulty_record(data: dict, cluster, clf: FuzzyClassifier | None = None,
                      scale: float | None = None, adjacency=None) -> dict:
    """``{"x": {"P", "B", "A", "O"}, "rules": [{"rule", "alpha", "consequence"}], "D"}`` of a
    cluster: its features and the classifier's firing rules and difficulty (3 decimals)."""
    clf = classifier() if clf is None else clf
    x = cluster_features(data, cluster, scale, adjacency)
    return clf.classify(x).record()


def scene_difficulties(data: dict, clusters, clf: FuzzyClassifier | None = None) -> list[dict]:
    """:func:`difficulty_record` of every cluster of one image (the scale and adjacency
    computed once)."""
    k = image_scale(data)
    adj = _adjacency(data)
    return [difficulty_record(data, c, clf, k, adj) for c in clusters]
