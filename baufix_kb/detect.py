"""Baufix assembly detection through the engine: ``ernest analyze IMAGE|regions.json --kb baufix``.

Per cluster of labeled regions (thesis 3.2): one :class:`ernest.Dataset`, analysed by the
generic engine with the baufix KB -- by the discourse strategy of 3.2.2 (conjoin) and the
linear strategy of 3.2.1, keeping the one that assembles more. Competing labelings of
uncertain regions are each analysed and ranked by the degree of assemblage
α(C) = (a(C)/|C|) / A(C) (3.3.3). The found ASSEMBLY trees become high-level sequence plans
(3.3.1) and mating feature graphs (App. D).

The job is the engine's (:mod:`ernest.job`); this module gives it its hooks: ``reader``
(:func:`read_scene`), ``datasets`` (:func:`cluster_datasets`), ``alternatives``
(:func:`alternative_labelings`, lazily best first), ``rank`` (:func:`rank_result`) and
``report`` (:func:`write_report`). The parsing strategies are the KB's control variants
``discourse`` and ``linear``.
"""
from __future__ import annotations

import heapq
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ernest.analysis import AnalysisResult, Dataset, analyze
from ernest.errors import InputError
from ernest.export import write_dot
from ernest.job import kb_for_variant, run_job
from ernest.instances import Instance, Primitive, to_dict, to_text
from ernest.model import KnowledgeBase

from . import geometry as geo
from .jsonfiles import check_regions, read_regions  # noqa: F401 (part of this module's API)
from .clusters import NEGLECTED, adjacency_of, cluster_dataset, clusters_of  # noqa: F401 (API)
from .parsing import MISC_KINDS, NUT_KINDS, child, features, objects_of

#: region labels of regions.json → concepts of baufix.yaml
#: the labels of regions.json (docs/formats.md)
LABELS = ("BOLT", "BAR", "CUBE", "RNUT", "RING", "FELLY", "SOCKET", "UNKNOWN", "SHADOW")
MAX_LABELINGS = 8


# ---------------------------------------------------------------------------------------
# input
# ---------------------------------------------------------------------------------------
def read_input(path: str) -> tuple[dict, np.ndarray | None]:
    """Regions (and the image, if the input is one): ``.json`` is read as regions, anything
    else is segmented as an image by :func:`~baufix_kb.vision.segmenter.segment_image`
    (``method="auto"``: the learned photo segmenter for camera images, the colour
    segmenter for flat drawings, as the model's domain head decides)."""
    if path.lower().endswith(".json"):
        return read_regions(path), None
    from .vision.imageio import read_image
    from .vision.segmenter import segment_image
    image = read_image(path)
    return segment_image(image, method="auto"), image


def _options(regions: list[dict]) -> list[list[tuple[str, str, float]]]:
    """Per region its label choices, most likely first: the top label and an alternative
    whose score is at least half the top one (not a neglected label)."""
    options = []
    for r in regions:
        alts = [(str(a), float(p)) for a, p in (r.get("alternatives") or [])]
        top = (r["label"], float(r.get("confidence", 1.0) or 1.0))
        choices = [top] + [(a, p) for a, p in alts if a != top[0] and p >= 0.5 * top[1]
                           and a not in NEGLECTED]
        options.append([(str(r["id"]), lab, p) for lab, p in choices[:2]])
    return options


def iter_labelings(regions: list[dict]):
    """Competing labelings of a cluster (Fig. 3.25), most likely first, made lazily: the
    product of the regions' choices is walked best first with a heap (k-best over a
    product), so the first k cost O(k · n log) and never 2ⁿ. Ties go to the labeling whose
    label list sorts first."""
    # each region's choices most likely first, so that the all-first labeling is the best
    options = [sorted(opt, key=lambda o: -max(o[2], 1e-6)) for opt in _options(regions)]

    def entry(idx):
        # the product itself (not a sum of logs): equal products must tie exactly
        score = math.prod(max(options[j][i][2], 1e-6) for j, i in enumerate(idx))
        labels = [options[j][i][1] for j, i in enumerate(idx)]
        return (-score, labels, idx)

    start = tuple(0 for _ in options)
    heap, seen = [entry(start)], {start}
    while heap:
        _, _, idx = heapq.heappop(heap)
        yield {options[j][i][0]: options[j][i][1] for j, i in enumerate(idx)}
        for j, i in enumerate(idx):
            if i + 1 < len(options[j]):
                nxt = idx[:j] + (i + 1,) + idx[j + 1:]
                if nxt not in seen:
                    seen.add(nxt)
                    heapq.heappush(heap, entry(nxt))


def labelings(regions: list[dict], max_count: int = MAX_LABELINGS) -> list[dict[str, str]]:
    """The ``max_count`` most likely labelings (see :func:`iter_labelings`)."""
    out = []
    for lab in iter_labelings(regions):
        out.append(lab)
        if len(out) >= max_count:
            break
    return out


# ---------------------------------------------------------------------------------------
# strategies
# ---------------------------------------------------------------------------------------
STRATEGIES = ("discourse", "linear")


def strategy_kb(kb: KnowledgeBase, strategy: str) -> KnowledgeBase:
    """The KB with the control of one parsing strategy, a control variant of baufix.yaml:
    ``discourse`` (3.2.2, conjoin) or ``linear`` (3.2.1: no conjoin; a found assembly may
    become a NUT-PART)."""
    if strategy not in STRATEGIES:
        raise InputError(f"unknown strategy {strategy!r} (discourse, linear, best)")
    return kb_for_variant(kb, kb.control, kb.control.variant(strategy))[0]


@dataclass
class ClusterResult:
    cluster: list
    labeling: dict[str, str]
    strategy: str
    result: AnalysisResult
    assemblies: list[Instance] = field(default_factory=list)
    alpha: float = 0.0
    assembled: int = 0
    size: int = 0


def degree_of_assemblage(assemblies: list[Instance], size: int) -> float:
    """α(C) = (a(C)/|C|) / A(C) (3.3.3); 0 when no assembly was found."""
    if not assemblies or size == 0:
        return 0.0
    a = len(set().union(*(x.primitives for x in assemblies)))
    return (a / size) / len(assemblies)


def analyze_cluster(kb: KnowledgeBase, data: dict, cluster: list, strategy: str = "best",
                    labeling=None, **options) -> ClusterResult:
    ds = cluster_dataset(data, cluster, labeling)
    runs = []
    for s in (("discourse", "linear") if strategy == "best" else (strategy,)):
        res = analyze(strategy_kb(kb, s), ds, **options)
        best = res.best
        roots = [r for r in (best.roots if best else ()) if r.concept == kb.goal]
        size = len(ds.primitives)
        alpha = degree_of_assemblage(roots, size)
        assembled = len(set().union(*(r.primitives for r in roots))) if roots else 0
        runs.append(ClusterResult(cluster, labeling or {}, s, res, roots, alpha, assembled, size))
        if strategy == "best" and assembled == size and len(roots) <= 1:
            break  # nothing more to find
    # the strategy that finds more: more objects assembled, then fewer separate assemblies
    return max(runs, key=lambda r: (r.assembled, -len(r.assemblies), r.strategy == "discourse"))


# ---------------------------------------------------------------------------------------
# instance trees → sequence plans
# ---------------------------------------------------------------------------------------
def instance_to_plan(inst: Instance, regions_by_id: dict):
    """The high-level assembly sequence plan of an ASSEMBLY instance tree (3.3.1).

    Objects are numbered per kind in plan order; bar slots carry the side flag registered
    during analysis; cube slots start with the hole considered first, then the one to its
    left, its vis-a-vis and the one to its right."""
    from .plans import Assembly, Part, Plan, Slot
    f = features(inst)
    names: dict[str, str] = {}
    counters: dict[str, int] = {}
    for pid in objects_of(inst):
        kind = regions_by_id[pid]["label"]
        if pid not in names:
            counters[kind] = counters.get(kind, 0) + 1
            names[pid] = f"{kind}{counters[kind]}"

    def part_of(pid):
        r = regions_by_id[pid]
        kind = r["label"]
        number = int(names[pid][len(kind):])
        colour = r.get("color") if kind in ("BOLT", "CUBE") else None
        slots = ()
        n = geo.holes_of(r)
        if n:
            holes = f["holes"].get(pid, {})
            order = list(range(n))
            if r["label"] == "CUBE":
                k0 = int(f["first_hole"].get(pid, 0))
                order = [(k0 + j) % 4 for j in range(4)]
            slots = tuple(Slot(names.get(holes[str(h)][0]), holes[str(h)][1]) if str(h) in holes else Slot()
                          for h in order)
        return Part(kind, number, slots, colour)

    def build(node: Instance, function: str):
        bp = node.role("BOLT-PART")[0]
        misc = node.role("MISC-PART")
        # in their order on the bolt (a search from the nut finds them the other way round)
        order = (features(node) or {}).get("misc_order")
        if order and sorted(order) == list(range(len(misc))):
            misc = [misc[k] for k in order]
        # a MISC-NUT-PART (A.2) is written as the nut part: plans have no own form for it,
        # its misc feature shows in the slots
        nut = (node.role("NUT-PART") or node.role("MISC-NUT-PART"))[0]

        def sub(part_inst, fn):
            c = child(part_inst)
            return part_of(c.primitive.id) if c.primitive is not None else build(c, fn)
        return Assembly(function, sub(bp, "ComplexBolt"), tuple(sub(m, "ComplexMisc") for m in misc),
                        sub(nut, "ComplexNut"))
    return Plan(build(inst, "HighestLevel"))


def plan_text(inst: Instance, regions_by_id: dict) -> str:
    from .plans import format_plan
    return format_plan(instance_to_plan(inst, regions_by_id))


# ---------------------------------------------------------------------------------------
# hypotheses and expectations (3.3.3)
# ---------------------------------------------------------------------------------------
COLOUR_HINTS = {"wood": ["BAR"], "purple": ["RING"], "red": ["CUBE", "FELLY", "BOLT"],
                "orange": ["RNUT", "BOLT"], "ivory": ["SOCKET"], "yellow": ["CUBE", "BOLT"],
                "green": ["CUBE", "BOLT"], "blue": ["CUBE", "BOLT"]}


def _context(result: AnalysisResult, state):
    from ernest.analysis import Context
    prims = {p.id: p for p in result.dataset.primitives}
    return Context(result.kb, state, prims, [p.id for p in result.dataset.primitives],
                   result.dataset.meta)


def _expected_after(kind: str) -> list[str]:
    """What the grammar lets follow an object of ``kind`` on a bolt (3.1.1)."""
    if kind == "BOLT" or kind in MISC_KINDS:
        return list(MISC_KINDS) + ["CUBE", "RNUT"]
    return list(MISC_KINDS) + ["BOLT"]


def _narrow(r: dict, expected: list[str]) -> list[str]:
    """Colour and size narrow the syntactically expected labels (Fig. 3.23)."""
    by_colour = COLOUR_HINTS.get(r.get("color"))
    labels = [x for x in expected if by_colour is None or x in by_colour] or expected
    elongation = float((r.get("features") or {}).get("elongation") or 0.0)
    if "BAR" in labels and elongation > 0.6:
        labels = ["BAR"] + [x for x in labels if x != "BAR"]
    return labels


def hypotheses_for_unknown(data: dict, cluster: list, best: ClusterResult) -> list[dict]:
    """Labels for UNKNOWN regions from the syntactic context plus colour and size (Fig. 3.23).

    Where the search stopped with a partial assembly whose search line runs into an unknown
    region, the region is expected to be what may follow the last object on that line; an
    unknown region merely adjacent to labeled objects gets what may neighbour them. Colour
    and elongation narrow the choice. Hypotheses are reported, never put into structures."""
    from .parsing import _chain_so_far, assembly_frame
    by_id = {str(r["id"]): r for r in data["regions"]}
    adj = adjacency_of(data)
    unknown = [str(rid) for rid in cluster if by_id[str(rid)]["label"] == "UNKNOWN"]
    out: dict[str, dict] = {}
    for state in best.result.dead_ends:
        ctx = _context(best.result, state)
        frame = assembly_frame(ctx)
        if frame is None:
            continue
        bolt, line, chain, mode = _chain_so_far(ctx, frame)
        if mode != "forward":
            continue
        last = chain[-1] if chain else bolt
        for rid in unknown:
            if rid in out or rid not in adj.get(last, ()):
                continue
            r = by_id[rid]
            a = line.along(geo.center(r))
            if line.off(geo.center(r)) <= geo.tolerance(r, by_id[bolt], a) + 0.5 * geo.size(r) and a > 0:
                kind = by_id[last]["label"]
                out[rid] = {"region": r["id"], "hypotheses": _narrow(r, _expected_after(kind)),
                            "reason": f"next on the line of bolt {bolt} after {kind} {last}"}
    for rid in unknown:
        if rid in out:
            continue
        neighbours = [by_id[q]["label"] for q in adj.get(rid, ()) if q in by_id
                      and by_id[q]["label"] not in ("UNKNOWN",) + NEGLECTED]
        if not neighbours:
            continue
        expected = list(dict.fromkeys(x for n in neighbours for x in _expected_after(n)))
        out[rid] = {"region": by_id[rid]["id"], "hypotheses": _narrow(by_id[rid], expected),
                    "reason": f"adjacent to {', '.join(sorted(set(neighbours)))}"}
    return [out[k] for k in sorted(out, key=lambda s: (len(s), s))]


def expectations(data: dict, best: ClusterResult, kb: KnowledgeBase | None = None,
                 deadline: float | None = None) -> list[dict]:
    """Parts the structure needs but the image does not show (Fig. 3.24).

    The objects no assembly explains are analysed once more without pruning structures
    that need more objects than the cluster has; the deepest dead ends where an ASSEMBLY
    has its nut and misc parts but waits for its bolt give the admissible angular range in
    which the bolt is expected."""
    by_id = {str(r["id"]): r for r in data["regions"]}
    out = []
    seen = set()
    left = [p for p in best.result.dataset.primitives
            if not any(p.id in a.primitives for a in best.assemblies)]
    if kb is None or len(left) < 2:
        return out
    relaxed = strategy_kb(kb, "linear")
    control = relaxed.control.with_options(prune_infeasible=False, max_nodes=400)
    probe = analyze(relaxed, Dataset(left, best.result.dataset.meta), record_tree=False,
                    control=control, deadline=deadline)
    for state in probe.dead_ends:
        for frame in state.stack:
            if frame.concept != "ASSEMBLY":
                continue
            mod_roles = [r for r, _ in [(i, x) for i, x in frame.bound]]
            bound_roles = {["BOLT-PART", "MISC-PART", "NUT-PART"][i] for i in mod_roles if i < 3}
            if "BOLT-PART" in bound_roles or "NUT-PART" not in bound_roles:
                continue
            objs = [pid for _, inst in frame.bound for pid in objects_of(inst)]
            key = tuple(sorted(objs))
            if key in seen or len(objs) < 2:
                continue
            seen.add(key)
            pts = np.array([geo.center(by_id[p]) for p in objs])
            nut = [p for p in objs if by_id[p]["label"] in NUT_KINDS]
            start = geo.center(by_id[nut[0]]) if nut else pts[0]
            far = max(pts, key=lambda p: float(np.linalg.norm(p - start)))
            d = geo.unit(far - start)
            spread = max(15.0, math.degrees(math.atan2(
                max(geo.size(by_id[objs[-1]]), 1.0), max(float(np.linalg.norm(far - start)), 1.0))))
            angle = math.degrees(math.atan2(d[1], d[0]))
            out.append({"expects": "BOLT", "objects": sorted(int(o) if o.isdigit() else o for o in objs),
                        "from": [round(float(v), 1) for v in far],
                        "direction_deg": round(angle, 1),
                        "angular_range_deg": [round(angle - spread, 1), round(angle + spread, 1)]})
    return out


# ---------------------------------------------------------------------------------------
# the job: all clusters, outputs
# ---------------------------------------------------------------------------------------
@dataclass
class Scene:
    """The payload of the reader hook: regions.json data, the image if there is one, and the
    camera's 3×4 projection matrix ``P_mm`` (world mm → pixels) if a camera file was given or
    one was estimated (:mod:`baufix_kb.camest`)."""

    data: dict
    image: np.ndarray | None = None
    path: str | None = None
    camera: np.ndarray | None = None
    memory: str | None = None            # a visual memory file (--memory, docs/temporal.md)
    recalled: dict = field(default_factory=dict)   # cluster index -> what the memory knew


#: side files an input folder may hold next to its images (ground truth, instance masks, notes),
#: which a batch over the folder leaves out (docs/batch.md)
SIDE_FILES = (".truth.json", ".photo-truth.json", ".mask.png", ".md")


def is_input(path: str) -> bool:
    """Inputs hook: a file of a folder is an input unless it is a side file
    (:data:`SIDE_FILES`); anything else the reader cannot read is a failed input.

    >>> [is_input(p) for p in ("a.png", "a.truth.json", "a.mask.png", "regions.json", "notes.txt")]
    [True, False, False, True, True]
    """
    return not os.path.basename(path).lower().endswith(SIDE_FILES)


#: ``--camera none``: no camera, not even an estimated one (the geometry stays in the image)
NO_CAMERA = "none"


def read_scene(path: str, camera: str | None = None, memory: str | None = None) -> Scene:
    """Reader hook: an image (segmented) or a regions.json file; ``camera`` a camera file
    (``--camera``: JSON with ``P_mm``, :mod:`baufix_kb.viewcam`), checked before the input is
    read. Without one, a photograph (the photo segmenter's regions) gets an estimated camera
    (:mod:`baufix_kb.camest`); ``camera="none"`` (:data:`NO_CAMERA`) turns that off. The
    camera used is recorded in ``data["camera"]`` (``source``: ``file`` or ``estimated``).
    The regions get the geometry of oblique views (:func:`baufix_kb.photogeom.complete`:
    bolt head and tip, cube holes, bar holes) wherever the reader did not give it. ``memory``
    (``--memory``) a visual memory file, checked here (:mod:`baufix_kb.temporal.memory`)."""
    from . import photogeom, viewcam
    P = viewcam.read_camera(camera) if camera not in (None, NO_CAMERA) else None
    if memory is not None:
        from .temporal.memory import VisualMemory
        VisualMemory(memory).close()
    data, image = read_input(path)
    if P is not None:
        data["camera"] = {"source": "file", "P_mm": P.tolist()}
    elif camera is None and data.get("source") == photogeom.PHOTO_SOURCE:
        from .camest import estimate_camera
        cam = estimate_camera(data)
        if cam is not None:
            P = cam.P_mm()
            data["camera"] = {"source": "estimated", "elevation_deg": cam.elevation_deg,
                              "distance_mm": round(cam.distance_mm, 1),
                              "focal_px": round(cam.focal_px(), 3),
                              "P_mm": [[round(float(v), 6) for v in row] for row in P]}
    photogeom.complete(data, P)
    return Scene(data, image, path, P, memory)


def _cluster_dataset(data: dict, cluster: list, index: int, labeling=None) -> Dataset:
    ds = cluster_dataset(data, cluster, labeling)
    ds.meta.update(index=index, scene=data)
    return ds


def cluster_datasets(scene: Scene) -> list[Dataset]:
    """Datasets hook: one dataset per cluster of labeled regions (3.2). With a visual memory,
    a cluster the memory recognises from its region cluster or interest points (thesis 5.1)
    is not analysed again: what the memory knows of it goes into ``scene.recalled``."""
    clusters = list(enumerate(clusters_of(scene.data)))
    if scene.memory is not None:
        from .temporal.memory import VisualMemory
        by_id = {str(r["id"]): r for r in scene.data["regions"]}
        mem = VisualMemory(scene.memory)
        try:
            keep = []
            for k, cluster in clusters:
                rec = mem.recognize([by_id[str(i)] for i in cluster], analyze=None, register=False)
                if rec["hit"] is not None and rec["plan"] is not None:
                    scene.recalled[k] = rec
                else:
                    keep.append((k, cluster))
            clusters = keep
        finally:
            mem.close()
    return [_cluster_dataset(scene.data, cluster, k) for k, cluster in clusters]


def _remember(scene: Scene, summary: dict) -> list:
    """Register what was analysed in the memory; the recalled and the new clusters."""
    from .temporal.memory import PREFIX, VisualMemory
    by_id = {str(r["id"]): r for r in scene.data["regions"]}
    out = []
    mem = VisualMemory(scene.memory)
    try:
        for k, rec in sorted(scene.recalled.items()):
            out.append({"cluster": k, "hit": rec["hit"], "name": rec["name"], "plan": rec["plan"],
                        "entries": {d: f"{PREFIX[d]}{v}" for d, v in rec["entries"].items()}})
        for c in summary["clusters"]:
            if not c["assemblies"]:
                continue
            best = max(c["assemblies"], key=lambda a: len(a["regions"]))
            rec = mem.add([by_id[str(i)] for i in c["regions"]], best["_plan"],
                          source=f"{scene.path}#{c['index']}")
            out.append({"cluster": c["index"], "hit": None, "name": rec["name"], "plan": rec["plan"],
                        "entries": {d: f"{PREFIX[d]}{v}" for d, v in rec["entries"].items()}})
    finally:
        mem.close()
    return out


def alternative_labelings(dataset: Dataset):
    """Alternatives hook: the cluster under its competing labelings, most likely first
    (:func:`iter_labelings`), one dataset each, made only when the job asks for it."""
    data, cluster = dataset.meta["scene"], dataset.meta["cluster"]
    by_id = {str(r["id"]): r for r in data["regions"]}
    for labeling in iter_labelings([by_id[str(rid)] for rid in cluster]):
        changed = {rid: lab for rid, lab in labeling.items() if lab != by_id[rid]["label"]}
        yield _cluster_dataset(data, cluster, dataset.meta["index"], changed or None)


def _assemblies(result: AnalysisResult) -> list[Instance]:
    best = result.best
    return [r for r in (best.roots if best else ()) if r.concept == result.kb.goal]


def rank_result(result: AnalysisResult) -> tuple:
    """Rank hook: the degree of assemblage α(C) (3.3.3), then fewer changed labels, then
    more objects assembled."""
    roots = _assemblies(result)
    size = len(result.dataset.primitives)
    assembled = len(set().union(*(r.primitives for r in roots))) if roots else 0
    return (round(degree_of_assemblage(roots, size), 9), -len(result.dataset.meta.get("labeling") or {}),
            assembled)


def _cluster_result(trial) -> ClusterResult:
    res = trial.result
    roots = _assemblies(res)
    size = len(res.dataset.primitives)
    assembled = len(set().union(*(r.primitives for r in roots))) if roots else 0
    return ClusterResult(res.dataset.meta["cluster"], dict(res.dataset.meta.get("labeling") or {}),
                         trial.variant or "", res, roots, degree_of_assemblage(roots, size), assembled, size)


def detections_of(job) -> list[dict]:
    """Per cluster: the ranked labelings (each with the variant that did best on it)."""
    out = []
    for o in job.outcomes:
        ranked, seen = [], set()
        for t in o.trials:
            if t.index not in seen:
                seen.add(t.index)
                ranked.append(_cluster_result(t))
        out.append({"index": o.dataset.meta.get("index", o.index), "cluster": o.dataset.meta["cluster"],
                    "ranked": ranked,
                    "partial": o.partial, "skipped": o.skipped})
    return out


def detect(kb: KnowledgeBase, data: dict, strategy: str = "best", **options) -> list[dict]:
    """Analyse every cluster (each labeling, each strategy) through the engine's job;
    returns per cluster the ranked labelings."""
    job = run_job(kb, data.get("image", {}).get("file", "<regions>") if isinstance(data.get("image"), dict)
                  else "<regions>", payload=Scene(data), variant=None if strategy == "best" else strategy,
                  **options)
    return detections_of(job)


def _assembly_record(inst: Instance, regions_by_id: dict, name: str) -> dict:
    from .mfg import graph_to_json, plan_to_graph
    from .plans import format_plan
    plan = instance_to_plan(inst, regions_by_id)
    text = format_plan(plan)
    graph = plan_to_graph(plan)
    return {"name": name, "plan": text, "regions": sorted(int(p) if p.isdigit() else p for p in inst.primitives),
            "bolts": len(features(inst)["chains"]), "tree": to_dict(inst, with_attributes=False),
            "text_tree": to_text(inst), "mating_feature_graph": graph_to_json(graph),
            "_plan": plan, "_graph": graph, "_inst": inst}


def _records(cr: ClusterResult, by_id: dict, index) -> tuple[list, list]:
    """The assembly records of one interpretation, and why the semantics rejects any of
    them (one where S of :func:`baufix_kb.mfg.plan_to_graph` is undefined, or a plan
    :func:`baufix_kb.plans.check_feasibility` faults)."""
    from .plans import check_feasibility
    records, errors = [], []
    if cr.labeling:  # the plan names objects by the labels of this labeling (Fig. 3.25)
        by_id = {k: (dict(r, label=cr.labeling[k]) if k in cr.labeling else r) for k, r in by_id.items()}
    for j, a in enumerate(cr.assemblies):
        try:
            rec = _assembly_record(a, by_id, f"c{index}_a{j}")
        except InputError as exc:  # a tree whose plan the semantics rejects
            errors.append(exc.message)
            continue
        # a MISC-NUT-PART (A.2) is written as the nut part, so the chain order the plan
        # shows is not the bolt's: there only S itself (plan_to_graph) judges
        problems = [] if "MISC-NUT-PART" in rec["text_tree"] else check_feasibility(rec["_plan"])
        if problems:
            errors.append(problems[0])
            continue
        records.append(rec)
    return records, errors


def _feasible_interpretation(det: dict, by_id: dict):
    """(interpretation, records, errors) of a cluster: the best-ranked labeling all of whose
    assemblies the semantics accepts -- a detector must never report a plan it would reject
    itself; if every labeling has a rejected assembly, the best one without those assemblies
    (their problems as ``errors``)."""
    first = None
    for cr in det["ranked"]:
        records, errors = _records(cr, by_id, det["index"])
        if first is None:
            first = (cr, records, errors)
        if not errors:
            return cr, records, errors
    cr, records, errors = first
    kept = {id(r["_inst"]) for r in records}
    roots = [a for a in cr.assemblies if id(a) in kept]
    assembled = len(set().union(*(r.primitives for r in roots))) if roots else 0
    cr = ClusterResult(cr.cluster, cr.labeling, cr.strategy, cr.result, roots,
                       degree_of_assemblage(roots, cr.size), assembled, cr.size)
    return cr, records, errors


def summarize(data: dict, detections: list[dict], kb: KnowledgeBase | None = None,
              deadline: float | None = None, classifier=None) -> dict:
    """The JSON-ready summary of the detections. An assembly whose plan the semantics
    rejects is reported as an error of its cluster; the other clusters are not affected.
    Every cluster gets its ``difficulty`` (thesis 6.2, :mod:`baufix_kb.difficulty`; the
    fuzzy ``classifier``, default ``baufix_kb/difficulty.yaml``)."""
    import time
    from .difficulty import scene_difficulties
    by_id = {str(r["id"]): r for r in data["regions"]}
    difficulties = scene_difficulties(data, [det["cluster"] for det in detections], classifier)
    clusters = []
    for det, difficulty in zip(detections, difficulties):
        if not det["ranked"]:  # the time budget ended before this cluster
            clusters.append({"index": det["index"], "regions": det["cluster"], "strategy": None,
                             "alpha": 0.0, "assembled": 0, "size": len(det["cluster"]), "partial": True,
                             "difficulty": difficulty,
                             "search": {}, "assemblies": [], "labelings": [], "hypotheses": [],
                             "expectations": [], "_best": None})
            continue
        best, records, errors = _feasible_interpretation(det, by_id)
        timed_out = deadline is not None and time.monotonic() >= deadline
        entry = {
            "index": det["index"],
            "regions": det["cluster"],
            "strategy": best.strategy,
            "alpha": round(best.alpha, 6),
            "assembled": best.assembled,
            "size": best.size,
            "partial": bool(best.result.partial or det.get("partial")),
            "difficulty": difficulty,
            "search": best.result.stats,
            "assemblies": records,
            "labelings": [{"changed": {k: v for k, v in c.labeling.items()}, "alpha": round(c.alpha, 6),
                           "assemblies": len(c.assemblies), "assembled": c.assembled}
                          for c in det["ranked"]],
            "hypotheses": hypotheses_for_unknown(data, det["cluster"], best),
            "expectations": [] if timed_out else expectations(data, best, kb, deadline),
            "_best": best,
        }
        if det.get("skipped"):
            entry["labelings_skipped"] = det["skipped"]
        if errors:
            entry["errors"] = errors
        clusters.append(entry)
    out = {"image": data.get("image"), "clusters": clusters,
           "assemblies": sum(len(c["assemblies"]) for c in clusters)}
    if data.get("camera"):
        out["camera"] = data["camera"]
    return out


def public(summary: dict) -> dict:
    """The JSON form (drops private keys)."""
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items() if not str(k).startswith("_")}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x
    return clean(summary)


def write_outputs(summary: dict, data: dict, image, out_dir: str) -> list[str]:
    from .mfg import graph_to_dot
    os.makedirs(out_dir, exist_ok=True)
    files = []
    plans = []
    for c in summary["clusters"]:
        if c["_best"] is None:
            continue
        for a in c["assemblies"]:
            plans.append(f"# {a['name']} (cluster {c['index']}, alpha {c['alpha']:.4g})\n{a['plan']}")
            p = os.path.join(out_dir, f"mfg_{a['name']}.dot")
            files += write_dot(graph_to_dot(a["_graph"], name=f"mfg_{a['name']}"), p)
    p = os.path.join(out_dir, "plans.txt")
    with open(p, "w", encoding="utf-8") as fh:
        fh.write("\n".join(plans) + ("\n" if plans else ""))
    files.append(p)
    p = os.path.join(out_dir, "annotated.png")
    draw_annotated(image, data, summary, p)
    files.append(p)
    return files


def draw_annotated(image, data: dict, summary: dict, path: str) -> None:
    """``annotated.png``: region ids with full labels, every assembly outlined with the name
    ``plans.txt`` and ``result.json`` use, a legend (:func:`baufix_kb.vision.overlay.draw_annotated`)."""
    import cv2
    from .vision.overlay import draw_annotated as overlay
    cv2.imwrite(path, overlay(image, data, public(summary)))


def write_report(job, out_dir: str | None) -> dict:
    """Report hook (:mod:`ernest.job`): per cluster its assemblies as plans and mating
    feature graphs, α, the competing labelings, hypotheses and expectations; with
    ``out_dir`` also ``annotated.png``, ``plans.txt``, ``mfg_*.dot``, per-cluster search trees."""
    scene: Scene = job.payload
    summary = summarize(scene.data, detections_of(job), job.kb, deadline=job.deadline)
    result = public(summary)
    files = write_outputs(summary, scene.data, scene.image, out_dir) if out_dir else []
    lines = []
    cam = result.get("camera") or {}
    if cam.get("source") == "estimated":
        lines.append(f"camera: estimated from the parts' sizes, {cam['distance_mm']:.0f} mm away at "
                     f"{cam['elevation_deg']:.0f}° (assumed); give one with --camera FILE")
    if not result["clusters"]:
        lines.append(f"{job.input}: no clusters of labeled regions, so no assemblies")
    for c in result["clusters"]:
        lines.append(f"cluster {c['index']}: {len(c['assemblies'])} assemblies, alpha {c['alpha']:.4g} "
                     f"({c['assembled']}/{c['size']} objects, {c['strategy'] or '-'}, "
                     f"difficulty {c['difficulty']['D']}"
                     f"{', partial' if c['partial'] else ''})")
        for a in c["assemblies"]:
            lines.append(f"  {a['plan']}")
        for e in c.get("errors", []):
            lines.append(f"  (not a plan: {e})")
    if scene.memory is not None:
        result["memory"] = _remember(scene, summary)
        if any(m["hit"] for m in result["memory"]):
            result["interpreted"] = True     # recalled assemblies count (exit status 0)
        for m in result["memory"]:
            if m["hit"]:
                lines.append(f"cluster {m['cluster']}: recognised from the memory ({m['hit']}"
                             f"{', ' + m['name'] if m['name'] else ''}): {m['plan']}")
    result["files"] = files
    result["_text"] = "\n".join(lines)
    return result
