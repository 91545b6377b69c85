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


def merged(objs: list) -> Observed:
    """Several clusters that are one object (an assembly whose parts do not all touch in the
    image): one table object that remembers its components."""
    comps = []
    for o in objs:
        comps.extend(o.meta.get("components") or [{"center": o.meta["center"], "items": o.items}])
    weights = [len(c["items"]) for c in comps]
    centre = np.average(np.array([c["center"] for c in comps], float), axis=0, weights=weights)
    meta = {"frame": objs[0].meta["frame"], "cluster": objs[0].meta["cluster"],
            "regions": [r for o in objs for r in o.meta["regions"]],
            "center": [round(float(v), 2) for v in centre], "components": comps}
    return Observed(objs[0].id, [i for o in objs for i in o.items], meta=meta)


def _near(a_center, a_items, b: Observed, tol: float) -> bool:
    d = float(np.hypot(*(np.subtract(a_center, b.meta["center"]))))
    return d <= tol and _similar(Observed("", a_items), b)


def compare(old: list, new: list, diagonal: float | None = None) -> tuple:
    """(disappeared old objects, appeared new objects, {new id: old id} of the same ones).

    An old object made of several components (:func:`merged`) is the same as the new
    clusters found at all of its components' places; they map to it together."""
    if diagonal is None:
        pts = [o.meta["center"] for o in old + new] or [[0, 0]]
        diagonal = max(100.0, float(np.hypot(*np.ptp(np.array(pts), axis=0))))
    tol = MOVE_TOLERANCE * diagonal
    used_o, used_n, same = set(), set(), {}
    for i, o in enumerate(old):
        comps = o.meta.get("components") or []
        if len(comps) < 2:
            continue
        picks = []
        for comp in comps:
            j = next((j for j, n in enumerate(new) if j not in used_n and j not in picks
                      and _near(comp["center"], comp["items"], n, tol)), None)
            if j is None:
                break
            picks.append(j)
        else:
            used_o.add(i)
            used_n.update(picks)
            for j in picks:
                same[new[j].id] = o.id
    pairs = []
    for i, o in enumerate(old):
        if i in used_o:
            continue
        for j, n in enumerate(new):
            if j in used_n:
                continue
            if _near(o.meta["center"], o.items, n, tol):
                d = float(np.hypot(*(np.subtract(o.meta["center"], n.meta["center"]))))
                pairs.append((d, i, j))
    pairs.sort()
    for _d, i, j in pairs:
        if i in used_o or j in used_n:
            continue
        used_o.add(i)
        used_n.add(j)
        same[new[j].id] = old[i].id
    gone = [o for i, o in enumerate(old) if i not in used_o]
    came = [n for j, n in enumerate(new) if j not in used_n]
    return gone, came, same
