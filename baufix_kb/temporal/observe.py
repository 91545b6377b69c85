"""What a frame shows: table objects (clusters of labeled regions) and which of them
appeared or disappeared since the previous frame.

An object is a cluster of regions (thesis 3.2): a loose part is a cluster of one region,
an assembly a cluster of several. Two frames' objects are the same if they lie where they
lay (centres within :data:`MOVE_TOLERANCE` of the image diagonal) and show mostly the same
labels; what has no partner disappeared or appeared.

>>> a = {"regions": [{"id": 1, "label": "BOLT", "color": "red", "center": [10, 10]},
...                  {"id": 2, "label": "CUBE", "color": "yellow", "center": [90, 90]}],
...      "clusters": [[1], [2]], "image": {"width": 100, "height": 100}}
>>> b = {"regions": [{"id": 1, "label": "CUBE", "color": "yellow", "center": [90, 91]}],
...      "clusters": [[1]], "image": {"width": 100, "height": 100}}
>>> old, new = objects_of(a, 0), objects_of(b, 1)
>>> gone, came, same = compare(old, new)
>>> [o.items for o in gone], came, same
([[('BOLT', 'red')]], [], {'f1.c0': 'f0.c1'})
"""
from __future__ import annotations

from collections import Counter

import numpy as np

from .actions import Observed

#: how far (fraction of the image diagonal) an untouched object's centre may seem to move
MOVE_TOLERANCE = 0.03
IGNORED = ("SHADOW",)


def objects_of(regions: dict, frame: int) -> list:
    """The table objects of one frame's regions.json data."""
    by_id = {str(r["id"]): r for r in regions["regions"]}
    out = []
    for k, cluster in enumerate(regions.get("clusters") or []):
        rs = [by_id[str(i)] for i in cluster if by_id[str(i)]["label"] not in IGNORED]
        if not rs:
            continue
        items = [(r["label"], r.get("color")) for r in rs]
        area = np.array([float(r.get("area") or 1.0) for r in rs])
        centres = np.array([r["center"] for r in rs], float)
        centre = (centres * area[:, None]).sum(axis=0) / area.sum()
        out.append(Observed(f"f{frame}.c{k}", items,
                            meta={"frame": frame, "cluster": k, "regions": [r["id"] for r in rs],
                                  "center": [round(float(v), 2) for v in centre]}))
    return out


def _similar(a: Observed, b: Observed) -> bool:
    la = Counter(x for x, _ in a.items)
    lb = Counter(x for x, _ in b.items)
    common = sum((la & lb).values())
    return common >= 0.5 * max(sum(la.values()), sum(lb.values()))


def compare(old: list, new: list, diagonal: float | None = None) -> tuple:
    """(disappeared old objects, appeared new objects, {new id: old id} of the same ones)."""
    if diagonal is None:
        pts = [o.meta["center"] for o in old + new] or [[0, 0]]
        diagonal = max(100.0, float(np.hypot(*np.ptp(np.array(pts), axis=0))))
    tol = MOVE_TOLERANCE * diagonal
    pairs = []
    for i, o in enumerate(old):
        for j, n in enumerate(new):
            d = float(np.hypot(*(np.subtract(o.meta["center"], n.meta["center"]))))
            if d <= tol and _similar(o, n):
                pairs.append((d, i, j))
    pairs.sort()
    used_o, used_n, same = set(), set(), {}
    for _d, i, j in pairs:
        if i in used_o or j in used_n:
            continue
        used_o.add(i)
        used_n.add(j)
        same[new[j].id] = old[i].id
    gone = [o for i, o in enumerate(old) if i not in used_o]
    came = [n for j, n in enumerate(new) if j not in used_n]
    return gone, came, same
