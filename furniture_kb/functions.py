"""Functions the furniture knowledge bases name as ``furniture.<function>`` (thesis 3.4.2).

The analysis itself is the engine's generic bottom-up search; these functions supply the
domain knowledge it asks for, as the attributes of the thesis' Ernest network did:

* the *state of virtual mating features* -- which features of which items are used --
  is the attribute ``used`` of every scene instance (:func:`used_features`); the features
  of the whole analysis state are the union over its trees (:func:`state_used`);
* *where to start*: :func:`start` proposes the next unexamined table (generally: the next
  item of the first concept group in ``args.concepts`` that has one);
* *which item to attach*: :func:`mating_candidates` offers every item with an unused
  virtual feature within range of an unused feature of the scene under construction,
  nearest first, as :class:`ernest.Candidate` with the feature pair as frame note ``link``;
* *which role a new tree plays*: :func:`roles` hypothesises the grown scene as the first
  part of every modality whose other part has a candidate, the nearest first;
* *when analysis is done*: :func:`goal` -- no start point is left and a scene was found.

Features are ``(item id, feature name)`` pairs; a feature's world position is in the
primitive's data (``features``), placed there by the scene reader (:mod:`furniture_kb.scene`).
Which kinds of features mate is the KB's ``data.mates`` table; the range is ``data.range``
(or the hook's ``range`` argument).

Examples
--------
>>> import ernest
>>> from furniture_kb.scene import parse_scene
>>> kb = ernest.load_kb("furniture")
>>> scene = parse_scene('''items:
...   - {id: t, type: table2, position: [0, 0]}
...   - {id: far, type: chair1, position: [0.85, 0], yaw: 180}
...   - {id: near, type: chair1, position: [0, -0.76], yaw: 90}
...   - {id: up, type: chair1, position: [0, 0, 0.72]}
... ''', kb.hooks["reader"].args["types"])
>>> result = ernest.analyze(kb, scene)
>>> root = result.best.root
>>> ernest.bracketed(root), [i.primitive.id for i in ernest.instances.leaves(root)]
('TABLE-SCENE(TABLE-SCENE(TABLE2 CHAIR1) CHAIR1)', ['t', 'near', 'far'])
>>> root.attributes["link"]
{'a': ['t', 'east'], 'b': ['far', 'front'], 'distance': 0.1}
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Iterable, Mapping

import numpy as np

from ernest import Candidate, Instance
from ernest.analysis import Context, Frame, PartContext, Verdict
from ernest.errors import KnowledgeBaseError

from .geometry import feature_distance

Feature = tuple[str, str]


# ---------------------------------------------------------------------------------------
# the state of virtual mating features
# ---------------------------------------------------------------------------------------
def _used_of(inst: Instance) -> set[Feature]:
    return {tuple(f) for f in inst.attributes.get("used", ())}


def state_used(ctx: Context) -> set[Feature]:
    """Every feature used in the analysis state: by finished trees, by parts bound in the
    modified concepts under construction, and by the links noted in those."""
    used: set[Feature] = set()
    state = ctx.state
    if state is None:
        return used
    for root in state.roots:
        used |= _used_of(root)
    for frame in state.stack:
        for _, inst in frame.bound:
            used |= _used_of(inst)
        link = frame.note("link")
        if link:
            used |= {tuple(link["a"]), tuple(link["b"])}
    return used


def _features(ctx: Context, pid: str) -> dict[str, dict]:
    p = ctx.primitives[pid]
    return dict(p.data.get("features") or {})


def _mates(kb) -> dict[str, set[str]]:
    cached = _MATES_CACHE.get(id(kb))
    if cached is not None and cached[0] is kb:
        return cached[1]
    out = _read_mates(kb)
    _MATES_CACHE.clear()
    _MATES_CACHE[id(kb)] = (kb, out)
    return out


_MATES_CACHE: dict[int, tuple] = {}


def _read_mates(kb) -> dict[str, set[str]]:
    """``data.mates`` made symmetric: kind -> the kinds it mates with."""
    table = kb.data.get("mates") or {}
    if not isinstance(table, Mapping):
        raise KnowledgeBaseError(f"{kb.name}: data.mates must map a feature kind to the kinds it mates with")
    out: dict[str, set[str]] = {}
    for kind, others in table.items():
        for other in ([others] if isinstance(others, str) else list(others or ())):
            out.setdefault(str(kind), set()).add(str(other))
            out.setdefault(str(other), set()).add(str(kind))
    return out


def _range(ctx: Context) -> float:
    value = ctx.args.get("range", ctx.kb.data.get("range"))
    if value is None:
        raise KnowledgeBaseError(f"{ctx.kb.name}: no feature range (data.range or the hook's 'range')")
    return float(value)


def _position(ctx: Context) -> dict[str, int]:
    """Primitive id -> index in the input order (cached on the order list's identity)."""
    key = id(ctx.order)
    cached = _ORDER_CACHE.get(key)
    if cached is None or cached[0] is not ctx.order:
        cached = (ctx.order, {pid: k for k, pid in enumerate(ctx.order)})
        _ORDER_CACHE.clear()
        _ORDER_CACHE[key] = cached
    return cached[1]


_ORDER_CACHE: dict[int, tuple] = {}


def _free(ctx: Context, items: Iterable[str], used: set[Feature]) -> list[tuple[str, str, dict]]:
    out = []
    pos = _position(ctx)
    for pid in sorted(items, key=pos.__getitem__):
        for name, f in _features(ctx, pid).items():
            if (pid, name) not in used:
                out.append((pid, name, f))
    return out


def _best_pair(ctx: Context, scene_free, item_free, mates) -> tuple[float, dict] | None:
    """The closest mating pair (scene feature, item feature); ties go to the earlier ones."""
    best = None
    for a_id, a_name, a in scene_free:
        ok = mates.get(a["kind"], set())
        for b_id, b_name, b in item_free:
            if b["kind"] not in ok:
                continue
            d = feature_distance(a["at"], b["at"])
            if best is None or d < best[0] - 1e-12:
                best = (d, {"a": [a_id, a_name], "b": [b_id, b_name], "distance": round(d, 9)})
    return best


# ---------------------------------------------------------------------------------------
# hooks
# ---------------------------------------------------------------------------------------
def _start_points(ctx: Context) -> list[str]:
    groups = ctx.args.get("concepts")
    if groups is None:  # the goal condition asks what the start hook would propose
        hook = ctx.kb.hooks.get("start")
        groups = (hook.args.get("concepts") if hook is not None else None) or [ctx.kb.goal]
    s = ctx.state
    for concept in groups:
        if concept not in ctx.kb.concepts:
            raise KnowledgeBaseError(f"{ctx.kb.name}: start concept {concept!r} is not defined")
        for pid in ctx.order:
            if pid in s.examined or pid in s.used:
                continue
            if ctx.kb.is_a(ctx.primitives[pid].concept, concept):
                return [pid]
    return []


def start(ctx: Context) -> list[Candidate]:
    """Start hook: the next start point of a parse -- the first item (in scene order) not
    yet examined whose concept is a specialization of the first concept of
    ``args.concepts`` that still has one (thesis 3.4.2: "a table serves as the starting
    point ... parsing restarts at another table if there is any")."""
    return [Candidate(pid) for pid in _start_points(ctx)]


def goal(ctx: Context) -> bool:
    """Goal condition: no start point is left (the start hook's ``concepts``) and at least
    one finished tree is an instance of the goal concept (a scene with no table scene is
    not accepted)."""
    if _start_points(replace(ctx, args={})):
        return False
    return any(ctx.kb.is_a(r.concept, ctx.kb.goal) for r in ctx.state.roots)


def mating_candidates(ctx: Context) -> list[Candidate]:
    """Candidate hook (thesis 3.4.2): the items that may fill the pending part ``ctx.part``
    of the modified concept ``ctx.frame`` -- every item outside the scene under
    construction whose concept fits the part and that has an unused virtual mating feature
    within range of an unused, mating feature of the scene; nearest first (ties in scene
    order). Each candidate notes ``link`` = ``{a: [item, feature], b: [item, feature],
    distance}``, the pair that the instance will use."""
    frame, part = ctx.frame, ctx.part
    if frame is None or part is None or not frame.bound:
        return []          # nothing to measure from (a top-down hypothesis)
    used = state_used(ctx)
    scene = frame.primitives
    busy = ctx.state.tree_primitives() if ctx.state is not None else frozenset()
    mates = _mates(ctx.kb)
    rng = _range(ctx)
    scene_free = _free(ctx, scene, used)
    if not scene_free:
        return []
    # every free feature of every fitting item against every free scene feature, at once
    owners, b_at, b_kind, b_name = [], [], [], []
    for k, pid in enumerate(ctx.order):
        if pid in scene or pid in busy:
            continue
        if not ctx.kb.is_a(ctx.primitives[pid].concept, part.concept):
            continue
        for name, f in _features(ctx, pid).items():
            if (pid, name) not in used:
                owners.append(k)
                b_at.append(f["at"])
                b_kind.append(f["kind"])
                b_name.append(name)
    if not owners:
        return []
    a_at = np.array([f["at"] for _, _, f in scene_free], dtype=float)
    dist = np.linalg.norm(a_at[:, None, :] - np.array(b_at, dtype=float)[None, :, :], axis=2)
    masks: dict[str, np.ndarray] = {}
    for row, (_, _, f) in enumerate(scene_free):
        mask = masks.get(f["kind"])
        if mask is None:
            allowed = mates.get(f["kind"], set())
            mask = masks[f["kind"]] = np.array([k not in allowed for k in b_kind])
        dist[row, mask] = np.inf
    owners_arr = np.array(owners)
    near = owners_arr[dist.min(axis=0) <= rng + 1e-9]     # only items with a feature in range
    found = []
    for k in dict.fromkeys(near.tolist()):
        cols = np.flatnonzero(owners_arr == k)
        block = dist[:, cols]
        flat = int(np.argmin(block))          # first minimum: scene feature, then item feature
        row, col = divmod(flat, len(cols))
        d = float(block[row, col])
        if d <= rng + 1e-9:
            a_id, a_name, _ = scene_free[row]
            pid = ctx.order[k]
            found.append((round(d, 9), k, pid, {"a": [a_id, a_name], "b": [pid, b_name[cols[col]]],
                                                "distance": round(d, 9)}))
    found.sort(key=lambda t: (t[0], t[1]))
    return [Candidate(pid, notes={"link": link, "distance": link["distance"]})
            for _, _, pid, link in found]


def _candidates_hook(kb, concept: str):
    c = kb.concepts[concept]
    return c.hooks.get("candidates") or kb.hooks.get("candidates")


def roles(ctx: Context) -> list:
    """Role hook: the places a new tree (``ctx.instance``) may take -- a part of a modality
    of a larger concept whose other part has a candidate (asked from that concept's
    candidate hook). A tree first grows (it takes the *first* part and the candidate the
    other), nearest candidate first, so the nearest item is attached first (thesis 3.4.2);
    then, when it cannot grow, it may become the later part of a larger whole (a finished
    table scene is the space consuming part of a room scene). A role whose part has the
    concept of an earlier part of the same modality is left out (it would only mirror the
    earlier one). KB order breaks ties."""
    inst = ctx.instance
    scored = []
    for k, role in enumerate(ctx.kb.roles_of(inst.concept)):
        mod = ctx.kb.concepts[role.whole].modalities[role.modality]
        if any(p.concept == mod.parts[role.index].concept for p in mod.parts[:role.index]):
            continue
        comp = _candidates_hook(ctx.kb, role.whole)
        if comp is None or comp.function is None:
            continue
        others = tuple(i for i in range(len(mod.parts)) if i != role.index)
        if not others:
            continue
        frame = Frame(role.whole, role.modality, bound=((role.index, inst),), agenda=others,
                      origin="bottom-up")
        probe = PartContext(ctx.kb, ctx.state, ctx.primitives, ctx.order, ctx.meta, args=comp.args,
                            frame=frame, part=mod.parts[others[0]])
        best = None
        for cand in comp.function(probe) or ():
            cand = cand if isinstance(cand, Candidate) else Candidate(cand)
            d = float(cand.notes.get("distance", 0.0))
            best = d if best is None else min(best, d)
        if best is not None:
            scored.append((role.index != 0, best, k, role))
    scored.sort(key=lambda t: t[:3])
    return [t[3] for t in scored]


def containing(ctx: Context) -> list[Candidate]:
    """Candidate hook of a space providing part (thesis 3.4.1, Fig. 3.26): the items of
    the pending part's concept (a room) whose footprint contains every item of the scene
    under construction; nearest (room origin to the scene's centroid) first."""
    frame, part = ctx.frame, ctx.part
    if frame is None or part is None or not frame.bound:
        return []
    scene = sorted(frame.primitives, key=ctx.order.index)
    busy = ctx.state.tree_primitives() if ctx.state is not None else frozenset()
    pts = [ctx.primitives[p].data["position"] for p in scene]
    cx = sum(p[0] for p in pts) / len(pts)
    cy = sum(p[1] for p in pts) / len(pts)
    found = []
    for k, pid in enumerate(ctx.order):
        if pid in frame.primitives or pid in busy:
            continue
        prim = ctx.primitives[pid]
        if not ctx.kb.is_a(prim.concept, part.concept):
            continue
        if all(_inside(prim.data, q) for q in pts):
            x, y = prim.data["position"][:2]
            found.append((round(math.hypot(cx - x, cy - y), 9), k, pid))
    found.sort()
    return [Candidate(pid, notes={"distance": d}) for d, _, pid in found]


def _inside(room: Mapping, point) -> bool:
    """Is ``point`` (x, y) on the footprint of ``room`` (its position, yaw and size)?"""
    x0, y0 = room["position"][:2]
    a = math.radians(room["yaw"])
    dx, dy = point[0] - x0, point[1] - y0
    u = math.cos(a) * dx + math.sin(a) * dy
    v = -math.sin(a) * dx + math.cos(a) * dy
    return abs(u) <= room["size"][0] / 2 + 1e-9 and abs(v) <= room["size"][1] / 2 + 1e-9


def inside(ctx: Context):
    """Restriction of a room scene: every item of its later parts stands in the room of
    its first part."""
    a, b = _first_and_rest(ctx)
    rooms = [p for i in a for p in sorted(i.primitives)
             if ctx.kb.is_a(ctx.primitives[p].concept, ctx.args.get("concept", "ROOM"))]
    if not rooms:
        return Verdict(False, "no room among the space providing part")
    room = ctx.primitives[rooms[0]].data
    items = [p for i in b for p in sorted(i.primitives)]
    out = [p for p in items if not _inside(room, ctx.primitives[p].data["position"])]
    if out:
        return Verdict(False, "outside the room: " + ", ".join(out))
    return Verdict(True)


# ---------------------------------------------------------------------------------------
# attributes
# ---------------------------------------------------------------------------------------
def _first_and_rest(ctx: Context) -> tuple[list[Instance], list[Instance]]:
    mod = ctx.kb.concepts[ctx.concept].modalities[ctx.frame.modality]
    first = mod.parts[0].role
    a = list(ctx.parts.get(first, ()))
    b = [i for r, v in ctx.parts.items() if r != first for i in v]
    return a, b


def link(ctx: Context) -> dict | None:
    """Attribute: the pair of virtual features joining the first part of the instance to
    the other one -- the frame note ``link`` the candidate hook made, or, when the instance
    is rebuilt by a conjoin (no notes), the closest free mating pair between the parts."""
    noted = ctx.note("link")
    if noted:
        return dict(noted)
    a, b = _first_and_rest(ctx)
    mates = _mates(ctx.kb)
    used_a = set().union(*(_used_of(i) for i in a)) if a else set()
    used_b = set().union(*(_used_of(i) for i in b)) if b else set()
    items_a = set().union(*(i.primitives for i in a)) if a else set()
    items_b = set().union(*(i.primitives for i in b)) if b else set()
    best = _best_pair(ctx, _free(ctx, items_a, used_a), _free(ctx, items_b, used_b), mates)
    return best[1] if best else None


def used_features(ctx: Context) -> list[list[str]]:
    """Attribute ``used``: the virtual features used within the instance -- those of its
    parts and the two of its ``link`` (computed before it), sorted."""
    used: set[Feature] = set()
    for insts in ctx.parts.values():
        for i in insts:
            used |= _used_of(i)
    lk = ctx.values.get("link")
    if lk:
        used |= {tuple(lk["a"]), tuple(lk["b"])}
    return [list(f) for f in sorted(used)]


def in_range(ctx: Context):
    """Restriction: the link's features are at most the range apart."""
    lk = ctx.values.get("link")
    if not lk:
        return Verdict(False, "no free pair of mating features between the parts")
    rng = _range(ctx)
    if lk["distance"] > rng + 1e-9:
        return Verdict(False, f"features {lk['distance']:.3f} apart, more than {rng:g}")
    return Verdict(True)


from .report import write_report  # noqa: E402  (hooks of run_analysis_job)
from .scene import read_scene  # noqa: E402

FUNCTIONS = {
    "read_scene": read_scene,
    "write_report": write_report,
    "start": start,
    "goal": goal,
    "mating_candidates": mating_candidates,
    "roles": roles,
    "containing": containing,
    "inside": inside,
    "link": link,
    "used_features": used_features,
    "in_range": in_range,
}

