"""Watching a construction (``ernest watch FRAME... --kb baufix``): per frame the table
objects, the action hypotheses of the rules and the hands' contents; after the last frame
assembly detection on it, the action-derived posets, and their fusion (thesis 3.3.2).

:func:`watch` takes frames (BGR images) and returns a JSON-ready dict; private keys
(``_...``) carry the plans and graphs for the report.
"""
from __future__ import annotations

import time

from ernest.errors import InputError, UsageError

from .actions import SceneModel, default_rules, poset_text
from .construction import chain_ids
from .fusion import fuse, plan_posets
from .memory import PREFIX
from .actions import joined, matches
from .observe import compare, merged, objects_of


def check_frames(frames: list, files: list | None = None) -> None:
    """Frames must exist and all have one size."""
    if not frames:
        raise UsageError("watch: give at least one frame")
    h, w = frames[0].shape[:2]
    for k, f in enumerate(frames[1:], 1):
        if f.shape[:2] != (h, w):
            name = files[k] if files else f"frame {k}"
            raise InputError(f"frame is {f.shape[1]}x{f.shape[0]}, the first is {w}x{h}: "
                             f"frames of different sizes", name)


def _names(model_objects) -> dict:
    """id -> (label, colour) of every elementary object seen."""
    out = {}
    for o in model_objects:
        c = o.as_content()
        for oid, item in zip(chain_ids(c.chain), c.items):
            out[oid] = tuple(item)
    return out


def _label_text(item) -> str:
    label, colour = item
    return f"{label}[{colour}]" if colour else label


def _one_object(model, came: list) -> list:
    """Clusters that appear together and only together look like what the hands hold are
    one object (an assembly whose parts do not all touch in the image)."""
    if len(came) < 2:
        return came
    held = [c for c in model.hands if c is not None]
    if len(held) == 2:
        held.append(joined(*held))
    if any(matches(c, o.items) for c in held for o in came):
        return came
    whole = merged(came)
    return [whole] if any(matches(c, whole.items) for c in held) else came


def watch(frames: list, kb=None, regions: list | None = None, rules=None, memory=None) -> dict:
    """Run action detection over ``frames`` and fuse with detection on the last one.

    ``regions`` (optional): each frame's regions.json data instead of segmenting.
    ``memory`` (optional): a :class:`~baufix_kb.temporal.memory.VisualMemory`; finished
    assemblies are looked up there before detection and registered after it.
    """
    from .. import photogeom
    from ..vision.segmenter import segment_image
    check_frames(frames)
    model = SceneModel(rules or default_rules())
    per_frame, names = [], {}
    t0 = time.perf_counter()
    data_last = None
    for fi, image in enumerate(frames):
        data = regions[fi] if regions is not None else segment_image(image)
        if fi == len(frames) - 1:
            photogeom.complete(data, None)   # as the reader of analyze: bolt tips, cube holes, ...
        data_last = data
        objs = objects_of(data, fi)
        fired = []
        if fi == 0:
            for o in objs:
                model.table[o.id] = o
            gone, came = [], []
        else:
            gone, came, same = compare(list(model.table.values()), objs)
            by_new = {o.id: o for o in objs}
            views = {}
            for new_id, old_id in same.items():  # the object stays: keep its latest view
                views.setdefault(old_id, []).append(by_new[new_id])
            for old_id, vs in views.items():
                v = vs[0] if len(vs) == 1 else merged(vs)
                model.table[old_id].meta = v.meta
                model.table[old_id].items = v.items
            came = _one_object(model, came)
            for n in came:
                fired += model.appears(n, fi)
            for o in gone:
                fired += model.disappears(o.id, fi)
        for o in model.table.values():
            names.update(_names([o]))
        for c in model.hands:
            if c is not None:
                names.update({oid: tuple(it) for oid, it in zip(chain_ids(c.chain), c.items)})
        per_frame.append({
            "index": fi,
            "objects": [{"id": o.id, "parts": [_label_text(i) for i in o.items],
                         "center": o.meta.get("center"),
                         "built": o.content is not None and not o.content.elementary}
                        for o in model.table.values()],
            "appeared": [o.id for o in came], "disappeared": [o.id for o in gone],
            "hypotheses": [{k: v for k, v in h.items() if k in ("action", "object", "hands")}
                           for h in fired],
            "hands": [None if c is None else poset_text(c.chain, {k: _label_text(v) for k, v in names.items()})
                      for c in model.hands],
        })
    t_actions = time.perf_counter() - t0
    label_names = {k: _label_text(v) for k, v in names.items()}
    built = [o for o in model.table.values() if o.content is not None and not o.content.elementary]
    result = {"frames": per_frame, "assemblies": [], "timing": {"actions_s": round(t_actions, 4)}}
    if kb is not None and data_last is not None:
        t1 = time.perf_counter()
        result["assemblies"], result["_summary"] = _fuse_last(kb, data_last, built, names, label_names,
                                                              memory, frames[-1])
        result["timing"]["detection_and_fusion_s"] = round(time.perf_counter() - t1, 4)
        result["_data"] = data_last
    result["hands"] = [None if c is None else poset_text(c.chain, label_names) for c in model.hands]
    return result


def _fuse_last(kb, data, built, names, label_names, memory, image):
    from ..detect import detect, summarize
    from ..mfg import graph_to_json, plan_to_graph
    from ..plans import format_plan
    summary = summarize(data, detect(kb, data), kb)
    out = []
    for o in built:
        regs = {str(r) for r in o.meta.get("regions", [])}
        best, overlap = None, 0
        for c in summary["clusters"]:
            ov = len(regs & {str(r) for r in c["regions"]})
            if ov > overlap:
                best, overlap = c, ov
        chain = o.content.chain
        entry = {"object": o.id, "action_poset": chain,
                 "action_poset_text": poset_text(chain, label_names),
                 "detected": [], "fused": None}
        recs = sorted(best["assemblies"], key=lambda a: -len(a["regions"])) if best else []
        if recs:
            det = recs[0]
            plan = det["_plan"]
            entry["detected"] = [{"plan": a["plan"], "posets": plan_posets(a["_plan"])} for a in recs]
            fused, inserted, unresolved = fuse(plan, chain, names)
            g = plan_to_graph(fused)
            entry["fused"] = {"plan": format_plan(fused), "posets": plan_posets(fused),
                              "inserted": inserted, "unresolved": unresolved,
                              "mating_feature_graph": graph_to_json(g)}
            entry["_fused_plan"], entry["_fused_graph"], entry["_detected_graph"] = fused, g, det["_graph"]
            if memory is not None:
                by_id = {str(r["id"]): r for r in data["regions"]}
                regs = [by_id[str(i)] for i in o.meta.get("regions", []) if str(i) in by_id]
                rec = memory.recognize(regs, analyze=lambda: fused, source=f"watch {o.id}")
                entry["memory"] = {"hit": rec["hit"], "name": rec["name"], "plan": rec["plan"],
                                   "entries": {d: f"{PREFIX[d]}{v}" for d, v in rec["entries"].items()}}
        out.append(entry)
    return out, summary
