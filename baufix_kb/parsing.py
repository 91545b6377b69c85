"""What the search of ``knowledge_bases/baufix.yaml`` calls: candidates, roles, start points,
mating features, restrictions and the judgment of an ASSEMBLY.

They carry what the context-free grammar of 3.1.1 cannot: the search direction along the
lines of bolted objects (3.2.1, 3.3.1), the states of mating features (which cube and bar
holes hold which bolt), how much a bolt carries (Fig. 6.1(a)), the thread direction
(Fig. 6.1(b)), start points of the ASSEMBLY-ANCHOR (3.2.2), and the roles a just found
assembly may play. Each function receives its typed context (:mod:`ernest.state`).
"""
from __future__ import annotations

import math

import numpy as np

from ernest.analysis import Candidate, Verdict
from ernest.model import Role

from . import geometry as geo
from .plans import MISC_KINDS, NUT_KINDS  # noqa: F401 (one definition of the kinds)

PART_CONCEPTS = ("BOLT-PART", "MISC-PART", "NUT-PART", "MISC-NUT-PART")


# ---------------------------------------------------------------------------------------
# small helpers over instances and regions
# ---------------------------------------------------------------------------------------
def region(ctx, pid) -> dict:
    return ctx.primitives[pid].data


def label(ctx, pid) -> str:
    return ctx.primitives[pid].concept


def child(part_instance):
    """The one instance a BOLT-/MISC-/NUT-PART instance consists of."""
    return part_instance.parts[0][1] if part_instance.parts else None


def features(inst) -> dict | None:
    return inst.attributes.get("features") if inst is not None else None


def main_bolt(bolt_part) -> str | None:
    c = child(bolt_part)
    if c is None:
        return None
    if c.primitive is not None:
        return c.primitive.id
    f = features(c)
    return f["bolt"] if f else None


def kb_data(ctx, key, default=None):
    return ctx.kb.data.get(key, default)


def extent(ctx, kind: str) -> float:
    return float(kb_data(ctx, "axial_extent_mm", {}).get(kind, 10.0))


def capacity(ctx, bolt_id: str) -> float:
    table = kb_data(ctx, "bolt_capacity_mm", {})
    colour = region(ctx, bolt_id).get("color")
    return float(table.get(colour, table.get("default", 1e9)))


def shaft_is_free(ctx, bolt_id) -> bool:
    """A bolt whose whole shaft is visible (region much longer than wide) carries nothing:
    inserted bolts show only their head and a short neck (``data.max_free_shaft_ratio``).
    A reader that can tell better -- in a photograph the ratio depends on the view and on
    what hides the bolt -- says so in ``features.free_shaft``."""
    f = region(ctx, bolt_id).get("features") or {}
    if f.get("free_shaft") is not None:
        return bool(f["free_shaft"])
    limit = kb_data(ctx, "max_free_shaft_ratio")
    if not limit:
        return False
    f = region(ctx, bolt_id).get("features") or {}
    length, width = f.get("length"), f.get("width")
    return bool(length and width) and float(length) / max(float(width), 1e-6) > float(limit)


def assembly_frame(ctx):
    """The innermost modified ASSEMBLY concept on the stack (the one being built)."""
    name = ctx.args.get("assembly", "ASSEMBLY") if ctx.args else "ASSEMBLY"
    for frame in reversed(ctx.state.stack):
        if frame.concept == name:
            return frame
    return None


def _part_index(ctx, frame, role):
    mod = ctx.kb.concepts[frame.concept].modalities[frame.modality]
    for i, p in enumerate(mod.parts):
        if p.role == role:
            return i
    return None


def _adjacent(ctx, a, b) -> bool:
    adj = ctx.meta.get("adjacent", {})
    return b in adj.get(a, ())


def objects_of(inst) -> list[str]:
    """Primitive ids of a tree, in plan (left to right) order."""
    out, stack = [], [inst]
    while stack:
        node = stack.pop()
        if node.primitive is not None:
            out.append(node.primitive.id)
        stack.extend(i for _, i in reversed(node.parts))
    return out


# ---------------------------------------------------------------------------------------
# mating features (attribute of ASSEMBLY) and its restrictions
# ---------------------------------------------------------------------------------------
def _merge_features(subs: list[dict]) -> tuple[dict, list[str]]:
    merged = {"chains": {}, "holes": {}, "first_hole": {}, "bar_ref": {}, "load": {}, "through": {}}
    conflicts: list[str] = []
    for f in subs:
        for b, ch in f["chains"].items():
            if b in merged["chains"] and merged["chains"][b] != ch:
                longer = ch if len(ch) > len(merged["chains"][b]) else merged["chains"][b]
                merged["chains"][b] = longer
            else:
                merged["chains"][b] = list(ch)
        for obj, holes in f["holes"].items():
            mine = merged["holes"].setdefault(obj, {})
            for h, (bolt, side) in holes.items():
                if h in mine and mine[h][0] != bolt:
                    conflicts.append(f"hole {h} of {obj} holds {mine[h][0]} and {bolt}")
                mine[h] = [bolt, side]
        for cube, v in f.get("through", {}).items():
            old = merged["through"].setdefault(cube, v)
            if old != v:
                conflicts.append(f"two bolts pass through {cube}")
            hold = merged["holes"].get(cube, {}).get(v[1])
            if hold and hold[0] != v[0]:
                conflicts.append(f"hole {v[1]} of {cube} holds {hold[0]} where {v[0]} passes")
        for k in ("first_hole", "bar_ref"):
            for obj, v in f[k].items():
                merged[k].setdefault(obj, v)
        for b, v in f["load"].items():
            merged["load"][b] = max(v, merged["load"].get(b, 0.0))
    return merged, conflicts


def attach_objects(ctx, part_instance, line: geo.Line, kinds) -> list[str]:
    """The objects of a (possibly complex) part that the bolt on ``line`` goes through:
    the elementary object itself; of a found assembly, every object of a fitting kind with a
    free hole on the line (several for parallel bars, Fig. B.6), nearest the head first --
    for a nut part only the first."""
    c = child(part_instance)
    if c is None:
        return []
    if c.primitive is not None:
        return [c.primitive.id]
    f = features(c) or {}
    found = []
    for pid in objects_of(c):
        if label(ctx, pid) not in kinds:
            continue
        r = region(ctx, pid)
        point, hole = geo.reference_point(r, line)
        if str(hole) in f.get("holes", {}).get(pid, {}):
            continue  # that hole is taken
        off = line.off(point) / max(geo.tolerance(r, region(ctx, f["bolt"]), line.along(point)), 1.0)
        found.append((off <= 1.0, -off, line.along(point), pid))
    on_line = sorted((a, pid) for ok, _, a, pid in found if ok)
    ids = [pid for _, pid in on_line]
    return ids[:1] if set(kinds) <= set(NUT_KINDS) else ids


def mating_features(ctx) -> dict:
    """Attribute ``features`` of ASSEMBLY: the chain of objects on each bolt, which holes
    of cubes and bars hold which bolt (with the a/b side flag of bars, 3.3.1), the load of
    every bolt, and the problems found (occupied holes, thread pointing away)."""
    bp = ctx.parts["BOLT-PART"][0]
    miscs = list(ctx.parts.get("MISC-PART") or [])
    nuts = list(ctx.parts.get("NUT-PART") or [])
    both = list(ctx.parts.get("MISC-NUT-PART") or [])
    subs = [features(child(p)) for p in [bp] + miscs + nuts + both
            if child(p) is not None and child(p).primitive is None and features(child(p))]
    merged, conflicts = _merge_features(subs)
    bolt = main_bolt(bp)
    bolt_region = region(ctx, bolt)
    line = geo.bolt_line(bolt_region)
    chain = list(merged["chains"].get(bolt, []))
    behind = []
    order = misc_order(ctx, miscs, line)
    miscs = [miscs[k] for k in order]
    steps = [(m, MISC_KINDS) for m in miscs] + [(n, NUT_KINDS) for n in nuts]
    for p in both:  # one found assembly gives the misc and the nut feature (A.2)
        steps += [(p, MISC_KINDS), (p, NUT_KINDS)]
    for part, kinds in steps:
        objs = attach_objects(ctx, part, line, kinds)
        if not objs:
            conflicts.append(f"no object of {part.concept} takes {bolt}")
        for obj in objs:
            _attach(ctx, merged, conflicts, behind, chain, bolt, line, obj)
    for part in nuts:
        _check_passed_objects(ctx, part, line, bolt, chain, merged, conflicts)
    _check_beyond_nut(ctx, line, chain, conflicts)
    if chain and beside_shaft(ctx, region(ctx, chain[0]), bolt_region, line):
        conflicts.append(f"{chain[0]} lies beside the visible shaft of {bolt}")
    merged["chains"][bolt] = chain
    merged["load"][bolt] = sum(extent(ctx, label(ctx, o)) for o in chain)
    merged["bolt"] = bolt
    merged["conflicts"] = conflicts
    merged["behind"] = behind
    merged["misc_order"] = order
    return merged


def misc_order(ctx, miscs, line: geo.Line) -> list[int]:
    """The MISC-PARTs of an ASSEMBLY in their order on the bolt (indices into ``miscs``).

    Found from the bolt (:func:`_in_front`), they come nearest the head first: each next
    object lies less than a quarter of its size before the last one, and one taken before
    a nearer one (a tie) lies at most half its size beyond it. Found from the nut outwards
    (3.2.1: a nut part first, the bolt last) they come in the opposite order. So a sequence
    whose objects lie ever nearer the head, one step of which the forward search cannot
    have made, is read the other way round; the forward search's ties keep their order."""
    n = len(miscs)
    if n < 2:
        return list(range(n))
    pos = []
    for m in miscs:
        objs = attach_objects(ctx, m, line, MISC_KINDS)
        if not objs:
            return list(range(n))
        r = region(ctx, objs[0])
        pos.append((line.along(geo.reference_point(r, line)[0]), geo.size(r)))
    drops = [(pos[k][0] - pos[k + 1][0], pos[k][1], pos[k + 1][1]) for k in range(n - 1)]
    if all(d > 0 for d, _, _ in drops) and any(d > 0.5 * s0 or d >= 0.25 * s1 for d, s0, s1 in drops):
        return list(range(n))[::-1]
    return list(range(n))


#: in a top view (:func:`baufix_kb.clusters.view_of`) the most (degrees) a bar's axis may be
#: off square to the line of a bolt through it, and a cube's sides off the line of a bolt
#: entering it; rhomb-nuts, rings and fellies lie across the bolt, their long axis square to
#: it (flat drawings, regions of the colour segmenter: 99 % of the bolts' bars within 13
#: degrees, cubes 15, rhomb-nuts 15, rings 15, fellies 7; a part lying there by chance is
#: at any angle)
SQUARE_TOLERANCE_DEG = {"BAR": 20.0, "CUBE": 20.0, "RNUT": 25.0, "RING": 25.0, "FELLY": 20.0}
#: an object is this many times longer than wide before its axis counts (:func:`off_square`)
AXIS_ELONGATION = 1.5


def off_square(ctx, r: dict, line: geo.Line) -> float | None:
    """How far (degrees) a part in a top view is from square to ``line``: the axis of a bar
    (or of an elongated rhomb-nut, ring or felly) from the perpendicular, a cube's sides
    (:func:`geometry.side_angle`) from the line; None where that does not apply (sockets,
    round regions, oblique views, no outline, and a region a competing labeling gave
    another label: it has the shape of what the segmenter took it for)."""
    if ctx.meta.get("view") != "top" or r["label"] not in SQUARE_TOLERANCE_DEG:
        return None
    if str(r.get("id")) in (ctx.meta.get("labeling") or {}):
        return None
    base = _part_angle(ctx, r)
    if base is None:
        return None
    theta = math.atan2(line.direction[1], line.direction[0])
    if r["label"] != "CUBE":     # the axis from the perpendicular
        d = (base - theta - math.pi / 2) % math.pi
        return math.degrees(min(d, math.pi - d))
    d = (theta - base) % (math.pi / 2)
    return math.degrees(min(d, math.pi / 2 - d))


def _part_angle(ctx, r: dict) -> float | None:
    """The direction (radians) of a part's axis, or of a cube's sides; None where it has
    none. Kept per region in the dataset's metadata (the search asks again and again)."""
    cache = ctx.meta.setdefault("part_angles", {}) if isinstance(ctx.meta, dict) else {}
    key = (str(r.get("id")), r["label"])
    if key not in cache:
        cache[key] = _angle_of(r)
    return cache[key]


def _angle_of(r: dict) -> float | None:
    if r["label"] != "CUBE":
        if r["label"] != "BAR":
            f = r.get("features") or {}
            elong = f.get("elongation")
            if elong is None and f.get("length") and f.get("width"):
                elong = float(f["length"]) / max(float(f["width"]), 1e-6)
            if elong is None or float(elong) < AXIS_ELONGATION:
                return None     # round: no axis to be square
        (x0, y0), (x1, y1) = r["axis"]
        if math.hypot(x1 - x0, y1 - y0) < 1e-6:
            return None
        return math.atan2(y1 - y0, x1 - x0)
    return geo.side_angle(r.get("polygon"))


#: in a top view the first object on a bolt lies beyond the bolt's visible region, whose
#: far end is the neck: its reference point no more than this many times its size before
#: that end (flat drawings: corrected input at least 0.15 beyond it, the colour segmenter's
#: regions at least 0.4 before; of the parts merely touching a loose bolt on its line half
#: lie alongside its visible shaft)
SHAFT_OVERLAP = 0.5


def shaft_end(bolt_region: dict, line: geo.Line) -> float:
    """How far along ``line`` the bolt's region reaches (its outline, else its axis)."""
    pts = np.asarray(bolt_region.get("polygon") or bolt_region["axis"], float).reshape(-1, 2)
    return float(((pts - np.asarray(line.origin)) @ np.asarray(line.direction)).max())


def beside_shaft(ctx, r: dict, bolt_region: dict, line: geo.Line, end: float | None = None) -> bool:
    """In a top view, whether ``r`` lies alongside the visible part of the bolt (so it is
    not the first object on it: a bolt shows only its head and neck before that)."""
    if ctx.meta.get("view") != "top":
        return False
    end = shaft_end(bolt_region, line) if end is None else end
    a = line.along(geo.reference_point(r, line)[0])
    return a < end - SHAFT_OVERLAP * geo.size(r)


def square_to(ctx, r: dict, line: geo.Line) -> bool:
    """Whether a bolt on ``line`` can pass or enter ``r`` (see :func:`off_square`): square
    to the line, or a cube square to the line from the bolt's head to its centre (a bolt's
    axis estimated from the short region of its head may be some tens of degrees off; a
    bolt enters a cube at the middle of a face, on the line to its centre. Not so for a
    bar: the line from the head to its nearest hole has any direction)."""
    off = off_square(ctx, r, line)
    if off is None or off <= SQUARE_TOLERANCE_DEG[r["label"]]:
        return True
    if r["label"] != "CUBE":
        return False
    point = geo.center(r)
    head = np.asarray(line.origin, float)
    if np.linalg.norm(point - head) < 1e-6:
        return False
    off = off_square(ctx, r, geo.Line(tuple(head), tuple(geo.unit(point - head))))
    return off is not None and off <= SQUARE_TOLERANCE_DEG[r["label"]]


def _check_beyond_nut(ctx, line, chain, conflicts):
    """Nothing on a bolt lies beyond its nut: projection keeps the order of points on a
    line, so in any view a misc object whose reference point lies farther along the bolt's
    line than the nut's (by more than half its size) is not on this bolt -- a hole of a
    found assembly that only looks aligned (a bar behind or in front of the nut)."""
    if not chain or label(ctx, chain[-1]) not in NUT_KINDS:
        return
    nut = region(ctx, chain[-1])
    limit = line.along(geo.reference_point(nut, line)[0]) + 0.5 * geo.size(nut)
    for obj in chain[:-1]:
        if label(ctx, obj) not in MISC_KINDS:
            continue
        if line.along(geo.reference_point(region(ctx, obj), line)[0]) > limit:
            conflicts.append(f"{obj} lies beyond {chain[-1]}, the nut of the bolt")


def _check_passed_objects(ctx, nut_part, line, bolt, chain, merged, conflicts):
    """A bolt ending in a found assembly passes whatever of it lies on its line before the
    nut: such an object must be in the bolt's chain (else the assembly is a MISC-NUT-PART)."""
    c = child(nut_part)
    if c is None or c.primitive is not None or not chain:
        return
    nut = chain[-1]
    limit = line.along(geo.reference_point(region(ctx, nut), line)[0])
    bolt_region = region(ctx, bolt)
    for pid in objects_of(c):
        if pid in chain or label(ctx, pid) not in MISC_KINDS:
            continue
        r = region(ctx, pid)
        point, hole = geo.reference_point(r, line)
        if str(hole) in merged["holes"].get(pid, {}):
            continue
        if 0 < line.along(point) < limit and line.off(point) <= geo.tolerance(r, bolt_region, line.along(point)):
            conflicts.append(f"{bolt} passes {pid} of the nut part without holding it")


def _attach(ctx, merged, conflicts, behind, chain, bolt, line, obj):
    """Put ``obj`` on ``bolt``: its chain, the hole it uses, the bar side flag."""
    r = region(ctx, obj)
    point, hole = geo.reference_point(r, line)
    if line.along(point) <= 0:
        behind.append(obj)
    if obj in chain:
        return
    if not square_to(ctx, r, line):
        conflicts.append(f"{obj} is not square to {bolt}")
    if chain and label(ctx, chain[-1]) == "CUBE":
        # the bolt passes through the cube before: it leaves by the opposite hole
        prev = chain[-1]
        enter = [int(h) for h, (b, _) in merged["holes"].get(prev, {}).items() if b == bolt]
        if enter:
            exit_hole = str((enter[0] + 2) % 4)
            taken = merged["holes"].get(prev, {}).get(exit_hole)
            if taken and taken[0] != bolt:
                conflicts.append(f"{bolt} cannot pass through {prev}: hole {exit_hole} holds {taken[0]}")
            merged.setdefault("through", {})[prev] = [bolt, exit_hole]
    for cube, (other, hole_through) in merged.get("through", {}).items():
        if cube == obj and hole_through == str(hole) and other != bolt:
            conflicts.append(f"hole {hole} of {obj} is the way {other} passes through")
    chain.append(obj)
    holes = merged["holes"].setdefault(obj, {})
    side = None
    if r["label"] == "BAR":
        s = geo.side_of(r, line)
        ref = merged["bar_ref"].setdefault(obj, s)
        side = "a" if s == ref else "b"
    key = str(hole)
    if key in holes and holes[key][0] != bolt:
        conflicts.append(f"hole {hole} of {obj} holds {holes[key][0]} and {bolt}")
    holes[key] = [bolt, side]
    merged["first_hole"].setdefault(obj, hole)


def features_free(ctx):
    """Restriction: no hole holds two bolts (mating feature states, 3.2.1)."""
    f = ctx.values["features"]
    if f["conflicts"]:
        return Verdict(False, f["conflicts"][0])
    return Verdict(True)


def bolt_carries(ctx):
    """Restriction: a bolt carries no more than its thread is long (Fig. 6.1(a))."""
    f = ctx.values["features"]
    for b, load in f["load"].items():
        cap = capacity(ctx, b)
        if load > cap + 1e-9:
            return Verdict(False, f"{b} carries {load:g} mm, its thread only {cap:g} mm")
    return Verdict(True)


def thread_direction(ctx):
    """Restriction: objects lie in front of the bolt's head, where its thread points
    (Fig. 6.1(b))."""
    f = ctx.values["features"]
    if f["behind"]:
        return Verdict(False, f"{', '.join(f['behind'])} lies behind the head of {f['bolt']}")
    return Verdict(True)


def assembly_judgment(ctx) -> float:
    """Judgment of an ASSEMBLY: the mean recognition confidence of its objects."""
    f = ctx.values["features"]
    ids = {f["bolt"], *[o for ch in f["chains"].values() for o in ch]}
    conf = [float(region(ctx, i).get("confidence", 1.0) or 1.0) for i in ids]
    return float(min(1.0, max(0.0, sum(conf) / len(conf)))) if conf else 1.0


# ---------------------------------------------------------------------------------------
# the search direction: candidates for the next part
# ---------------------------------------------------------------------------------------
def _chain_so_far(ctx, frame):
    """(bolt, line, chain, mode) of the ASSEMBLY under construction.

    mode ``forward``: the bolt is known, objects follow along its thread;
    mode ``backward``: the nut part came first (a found assembly hypothesised as NUT-PART,
    3.2.1), objects and finally the bolt are searched from the nut outwards."""
    mod = ctx.kb.concepts[frame.concept].modalities[frame.modality]
    roles = [(mod.parts[i].role, inst) for i, inst in frame.bound]
    bp = [inst for role, inst in roles if role == "BOLT-PART"]
    if bp:
        bolt = main_bolt(bp[0])
        line = geo.bolt_line(region(ctx, bolt))
        c = child(bp[0])
        chain = list(features(c)["chains"].get(bolt, [])) if c.primitive is None else []
        for role, inst in roles:
            if role == "MISC-PART":
                chain.extend(attach_objects(ctx, inst, line, MISC_KINDS))
        return bolt, line, chain, "forward"
    nut = [inst for role, inst in roles if role == "NUT-PART"]
    if not nut:
        return None, None, [], "none"
    miscs = [inst for role, inst in roles if role == "MISC-PART"]
    return None, None, [nut[0]] + miscs, "backward"


def _free_nut_objects(ctx, nut_part) -> list[str]:
    c = child(nut_part)
    if c.primitive is not None:
        return [c.primitive.id]
    f = features(c)
    out = []
    for pid in objects_of(c):
        if label(ctx, pid) in NUT_KINDS:
            used = len(f["holes"].get(pid, {}))
            if used < geo.HOLES[label(ctx, pid)]:
                out.append(pid)
    return out


def _in_front(ctx, state, bolt, line, last, chain, kinds_ok=None):
    """Regions that lie next on the line, nearest first: adjacent to ``last`` or the bolt,
    or to such a region on the line."""
    tree = state.tree_primitives()
    bolt_region = region(ctx, bolt)
    last_along = line.along(geo.reference_point(region(ctx, last), line)[0]) if last != bolt else 0.0
    load = sum(extent(ctx, label(ctx, o)) for o in chain)
    cap = capacity(ctx, bolt)
    end = shaft_end(bolt_region, line) if last == bolt else None
    found = []
    for pid in ctx.order:
        if pid in tree or pid == bolt or pid in chain:
            continue
        kind = label(ctx, pid)
        if kind not in MISC_KINDS + NUT_KINDS or (kinds_ok and kind not in kinds_ok):
            continue
        r = region(ctx, pid)
        point, _ = geo.reference_point(r, line)
        a = line.along(point)
        if a <= last_along - 0.25 * geo.size(r) or a <= 0:
            continue
        if line.off(point) > geo.tolerance(r, bolt_region, a) or not square_to(ctx, r, line):
            continue
        if load + extent(ctx, kind) > cap + 1e-9:
            continue
        if end is not None and beside_shaft(ctx, r, bolt_region, line, end):
            continue
        found.append((a, pid))
    # reachable: touching the last object or the bolt, or touching a reachable object on
    # the line (in an oblique view the bolt's visible head may touch only what lies
    # beyond the next object, which hides the bolt's neck)
    on_line = {pid for _, pid in found}
    touching = {pid for pid in on_line if _adjacent(ctx, last, pid) or _adjacent(ctx, bolt, pid)}
    reach = _spread(ctx, touching, on_line)
    if not reach and BRIDGE and ctx.meta.get("view") == "top":
        reach = _spread(ctx, _reached_across(ctx, bolt, last, chain, on_line, line), on_line)
    found = sorted((a, pid) for a, pid in found if pid in reach)
    if not found:
        return []
    nearest = found[0][0]
    # ties (kept as alternatives) only among the objects that touch: one reached through
    # another comes after it
    return [found[0][1]] + [pid for a, pid in found[1:] if pid in touching
                            and a <= nearest + 0.5 * geo.size(region(ctx, pid))]


def _spread(ctx, start, on_line) -> set:
    """``start`` and every object on the line reached from it through touching objects on
    the line."""
    reach = set(start)
    todo = list(reach)
    while todo:
        q = todo.pop()
        for pid in on_line - reach:
            if _adjacent(ctx, q, pid):
                reach.add(pid)
                todo.append(pid)
    return reach


#: in a top view, an object on the line that nothing of the chain touches may be reached
#: across a part lying on top of the line between them (:func:`_reached_across`)
BRIDGE = True


def _reached_across(ctx, bolt, last, chain, on_line, line) -> set:
    """Objects on the line that touch a region lying across the line between them and the
    last object (or the bolt): a part on top of the assembly that hides where they meet
    (a loose bolt lying over a felly and a socket). The crossing region is no part of the
    chain and not on the line itself. Asked only when no object on the line is reached
    otherwise, and only in top views (in oblique views parts in front hide contacts in
    many more ways, and on the photo tuning renders it cost an assembly)."""
    import cv2
    src = [last] if last == bolt else [last, bolt]
    start = geo.reference_point(region(ctx, last), line)[0] if last != bolt else None
    out = set()
    for q in ctx.order:
        if q in on_line or q == bolt or q in chain or q not in ctx.meta.get("adjacent", {}):
            continue
        if not any(_adjacent(ctx, s, q) for s in src):
            continue
        poly = np.asarray(region(ctx, q).get("polygon") or [], np.float32).reshape(-1, 1, 2)
        if len(poly) < 3:
            continue
        for pid in on_line:
            if pid in out or not _adjacent(ctx, q, pid):
                continue
            a = np.asarray(start if start is not None else line.origin, float)
            b = np.asarray(geo.reference_point(region(ctx, pid), line)[0], float)
            pts = [a + (b - a) * k / 8 for k in range(1, 8)]
            if any(cv2.pointPolygonTest(poly, (float(x), float(y)), False) >= 0 for x, y in pts):
                out.add(pid)
    return out


def _roots_containing(state, pids, concept):
    out = []
    for root in state.roots:
        if root.concept == concept and root.primitives & set(pids):
            out.append(root)
    return out


def _next_items(ctx):
    """Candidate hook: the object(s) that come next along the current search line.

    Forward (bolt known): regions adjacent to the last object on the line, in front of the
    bolt head, within the line's tolerance, that the bolt can still carry -- nearest first
    (ties kept as alternatives, tried in a backtracking manner). Backward (nut part first):
    the first object is any region adjacent to a free nut of the found assembly; the line
    then runs from that nut through it, and the bolt must point its thread at the nut.
    For parts that only a found ASSEMBLY may fill, the finished trees containing such
    regions are offered instead."""
    frame = assembly_frame(ctx)
    if frame is None:
        return []
    state = ctx.state
    part = ctx.part
    want_tree = part.concept == (ctx.args.get("assembly", "ASSEMBLY") if ctx.args else "ASSEMBLY")
    bolt, line, chain, mode = _chain_so_far(ctx, frame)
    if mode == "forward":
        last = chain[-1] if chain else bolt
        pids = _in_front(ctx, state, bolt, line, last, chain)
        if want_tree:
            return _roots_containing(state, pids, part.concept)
        return pids
    if mode == "backward":
        return _backward_candidates(ctx, state, chain, want_tree, part)
    return []


def _backward_candidates(ctx, state, chain, want_tree, part):
    nut_part, miscs = chain[0], chain[1:]
    tree = state.tree_primitives()
    nuts = _free_nut_objects(ctx, nut_part)
    out = []
    looking_for_bolt = part.concept in ("BOLT", "BOLT-PART") or (
        want_tree and ctx.frame.concept == "BOLT-PART")
    if not miscs:
        pairs = [(n, pid) for n in nuts for pid in ctx.order
                 if pid not in tree and _adjacent(ctx, n, pid)]
    else:
        last = [o for o in objects_of(miscs[-1]) if label(ctx, o) in MISC_KINDS]
        first = [o for o in objects_of(miscs[0]) if label(ctx, o) in MISC_KINDS]
        if not last or not first:
            return []
        anchor = min(nuts, key=lambda n: np.linalg.norm(geo.center(region(ctx, n)) - geo.center(region(ctx, first[0])))) if nuts else None
        if anchor is None:
            return []
        pairs = [(anchor, pid) for pid in ctx.order if pid not in tree and _adjacent(ctx, last[-1], pid)]
    for n, pid in pairs:
        kind = label(ctx, pid)
        r, rn = region(ctx, pid), region(ctx, n)
        if kind == "BOLT":
            if not looking_for_bolt or shaft_is_free(ctx, pid):
                continue
            line = geo.bolt_line(r)
            towards = geo.unit(geo.center(rn) - np.asarray(line.origin))
            if float(np.dot(towards, line.direction)) < math.cos(math.radians(35)):
                continue  # the thread does not point at the nut
            if line.off(geo.center(rn)) > geo.tolerance(rn, r, line.along(geo.center(rn))):
                continue
            out.append(pid)
        elif kind in MISC_KINDS and not looking_for_bolt:
            if miscs:
                d = geo.unit(geo.center(region(ctx, objects_of(miscs[0])[0])) - geo.center(rn))
                line = geo.Line(tuple(geo.center(rn)), tuple(d))
                point, _ = geo.reference_point(r, line)
                if line.off(point) > geo.tolerance(r, None, line.along(point)) or line.along(point) <= 0:
                    continue
            out.append(pid)
    if want_tree:
        return _roots_containing(state, out, part.concept)
    return out


# ---------------------------------------------------------------------------------------
# start points (ASSEMBLY-ANCHOR) and roles
# ---------------------------------------------------------------------------------------
def _anchor_items(ctx):
    """Start hook of ASSEMBLY-ANCHOR: unexamined bolts first; if there are none, other
    obligatory parts (nuts); failing those, whatever is left, so that every object gets
    examined (3.2.2, footnote 13). ``args.alternatives`` limits how many are proposed at
    once (the fallback gives up just those; the others come next)."""
    s = ctx.state
    todo = [pid for pid in ctx.order if pid not in s.examined and pid not in s.used]
    limit = int(ctx.args.get("alternatives", 0)) if ctx.args else 0
    for group in (("BOLT",), NUT_KINDS):
        picked = [pid for pid in todo if label(ctx, pid) in group]
        if picked:
            return picked[:limit] if limit else picked
    return todo[:limit] if limit else todo


def _role_pairs(ctx):
    """Role hook: which larger concept a new instance may become part of.

    Elementary objects fill their functional part (BOLT → BOLT-PART, ...). A found
    ASSEMBLY may be the BOLT-PART of a larger one when its bolt can carry more and an
    object follows on its line; with ``args.nut_role`` also the NUT-PART of a larger one
    when one of its nuts has a free hole next to an unexamined object (the linear strategy
    of 3.2.1)."""
    inst = ctx.instance
    c = inst.concept
    if c == "BOLT":
        return [] if shaft_is_free(ctx, inst.primitive.id) else [("BOLT-PART", "BOLT")]
    if c in NUT_KINDS:
        return [("NUT-PART", c)]
    if c in MISC_KINDS:
        return [("MISC-PART", c)]
    if c == "BOLT-PART":
        return [("ASSEMBLY", "BOLT-PART")]
    if c == "NUT-PART":
        return [("ASSEMBLY", "NUT-PART")]
    if c != "ASSEMBLY":
        return []
    out = []
    f = features(inst)
    bolt = f["bolt"]
    chain = f["chains"][bolt]
    line = geo.bolt_line(region(ctx, bolt))
    if _in_front(ctx, ctx.state, bolt, line, chain[-1] if chain else bolt, chain):
        out.append(("BOLT-PART", "ASSEMBLY"))
    if ctx.args.get("nut_role"):
        s = ctx.state
        for pid in objects_of(inst):
            if label(ctx, pid) in NUT_KINDS and len(f["holes"].get(pid, {})) < geo.HOLES[label(ctx, pid)]:
                if any(_adjacent(ctx, pid, q) and q not in s.examined and q not in inst.primitives
                       for q in ctx.order):
                    out.append(("NUT-PART", "ASSEMBLY"))
                    break
    return out


def next_object(ctx) -> list[Candidate]:
    """Candidate hook: the object(s) that come next along the current search line
    (see :func:`_next_items`), each a regions id or a finished ASSEMBLY tree."""
    return [Candidate(item) for item in _next_items(ctx)]


def anchor_start(ctx) -> list[Candidate]:
    """Start hook of ASSEMBLY-ANCHOR (see :func:`_anchor_items`)."""
    return [Candidate(pid) for pid in _anchor_items(ctx)]


def roles(ctx) -> list[Role]:
    """Role hook (see :func:`_role_pairs`): the places of the KB that match."""
    places = ctx.kb.roles_of(ctx.instance.concept)
    return [r for whole, role in _role_pairs(ctx) for r in places if r.whole == whole and r.role == role]
