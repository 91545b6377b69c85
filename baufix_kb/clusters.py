"""Clusters of labelled regions and the dataset of one for the analysis (thesis 3.2): the
adjacency of a regions file, its clusters, and a cluster's primitives with their context.
Shared by the detector and by the photo geometry, which scores bolt axes by analysing a
cluster (:mod:`baufix_kb.photogeom`)."""
from __future__ import annotations

from ernest.analysis import Dataset
from ernest.instances import Primitive

__all__ = ["NEGLECTED", "OBLIQUE_SOURCES", "adjacency_of", "clusters_of", "cluster_dataset", "view_of"]

#: region labels that are not objects: left out of a cluster's primitives
NEGLECTED = ("SHADOW",)
#: ``source`` of regions files that come from camera images (oblique views)
OBLIQUE_SOURCES = ("photo segmenter", "photo truth", "photo truth labels")


def view_of(data: dict) -> str:
    """``"oblique"`` for the regions of a camera image -- the photo segmenter's or a photo
    truth's (their ``source``, or the photo segmenter's ``color_confidence`` on a region) --
    else ``"top"``: a drawing of assemblies lying flat, seen from above, where angles in
    the image are the angles between the parts (a bolt crosses a bar at a right angle and
    enters a cube square to its face).

    >>> view_of({"regions": []}), view_of({"source": "photo truth", "regions": []})
    ('top', 'oblique')
    """
    if data.get("source") in OBLIQUE_SOURCES:
        return "oblique"
    if any("color_confidence" in ((r.get("features") or {})) for r in data.get("regions") or ()):
        return "oblique"
    return "top"


def adjacency_of(data: dict) -> dict[str, set[str]]:
    adj: dict[str, set[str]] = {}
    for r in data["regions"]:
        adj.setdefault(str(r["id"]), set())
        for q in r.get("adjacent") or ():
            adj[str(r["id"])].add(str(q))
            adj.setdefault(str(q), set()).add(str(r["id"]))
    for a, b in data.get("adjacency") or ():
        adj.setdefault(str(a), set()).add(str(b))
        adj.setdefault(str(b), set()).add(str(a))
    return adj


def clusters_of(data: dict) -> list[list]:
    """The file's clusters, or else the connected components of the adjacency (regions in
    file order, components by their first region)."""
    import networkx as nx
    cl = data.get("clusters")
    if cl:
        return [list(c) for c in cl]
    graph = nx.Graph()
    graph.add_nodes_from(str(r["id"]) for r in data["regions"])
    graph.add_edges_from((a, b) for a, bs in adjacency_of(data).items() for b in bs)
    order = {str(r["id"]): k for k, r in enumerate(data["regions"])}
    comps = sorted((sorted(c, key=lambda s: (len(s), s)) for c in nx.connected_components(graph)),
                   key=lambda c: min(order.get(x, len(order)) for x in c))
    by_id = {str(r["id"]): r["id"] for r in data["regions"]}
    return [[by_id[x] for x in c if x in by_id] for c in comps]


def cluster_dataset(data: dict, cluster: list, labeling: dict[str, str] | None = None) -> Dataset:
    by_id = {str(r["id"]): r for r in data["regions"]}
    adj = adjacency_of(data)
    prims = []
    neglected = []
    for rid in cluster:
        r = dict(by_id[str(rid)])
        lab = (labeling or {}).get(str(rid), r["label"])
        if lab in NEGLECTED:
            neglected.append(str(rid))
            continue
        if lab != r["label"]:       # relabelled: the colour the segmenter gives that kind
            alt = ((r.get("features") or {}).get("alt_colors") or {}).get(lab)
            if alt:
                r["color"] = alt
        r["label"] = lab
        prims.append(Primitive(str(rid), r["label"], r))
    ids = {p.id for p in prims}
    meta = {"adjacent": {k: {x for x in v if x in ids} for k, v in adj.items() if k in ids},
            "neglected": neglected, "cluster": list(cluster), "view": view_of(data),
            "labeling": {rid: lab for rid, lab in (labeling or {}).items()
                         if lab != by_id[str(rid)]["label"]}}
    return Dataset(prims, meta)
