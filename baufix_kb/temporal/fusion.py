"""Fusing assembly detection with action detection (thesis 3.3.2, Fig. 3.21).

Assembly detection yields a plan -- mating details, but an occluded small part is missing;
action detection yields the partially ordered set of what was attached to which bolt-part,
in order, but no mating details. Both are compared as posets: per bolt the chain
``BOLT ⊑ o1 ⊑ o2 ...``. A part the action poset has and the detected chain of the same
bolt lacks is inserted into the plan at its place in the chain (after the parts that the
poset puts before it); the fused plan gives the fused mating feature graph.

Insertable are the parts with one simple hole that sit between a bolt's head and its
nut-part (rings, fellies, sockets: MISC-PART). A missing nut-part (a hidden rhomb-nut)
leaves its bolt without an assembly in the detection, so there is no chain to insert into;
it is reported as unresolved.

>>> from baufix_kb.plans import parse_plan, format_plan
>>> detected = parse_plan("ASSEMBLY(HighestLevel) BOLT1[orange] BAR1 () () (BOLT1,a) "
...                       "ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1[blue] (BOLT2) () (BOLT1) ()")
>>> chain = ["o", "r", "b", ["B", "c"]]
>>> names = {"o": ("BOLT", "orange"), "r": ("RING", "purple"), "b": ("BAR", "wood"),
...          "B": ("BOLT", "blue"), "c": ("CUBE", "blue")}
>>> fused, inserted, unresolved = fuse(detected, chain, names)
>>> format_plan(fused)
'ASSEMBLY(HighestLevel) BOLT1[orange] RING1[purple] (BOLT1) BAR1 () () (BOLT1,a) ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1[blue] (BOLT2) () (BOLT1) ()'
>>> inserted, unresolved
([{'part': 'RING1', 'label': 'RING', 'bolt': 'BOLT1', 'position': 0}], [])
>>> plan_posets(detected)
['BOLT1 ⊑ BAR1 ⊑ CUBE1', 'BOLT2 ⊑ CUBE1']
"""
from __future__ import annotations

from collections import Counter
from dataclasses import replace

from baufix_kb.plans import Assembly, Part, Plan, Slot, check_feasibility, format_plan, parse_plan

#: kinds fusion may insert: one simple hole, between head and nut (MISC-PART)
INSERTABLE = ("RING", "FELLY", "SOCKET")


def plan_posets(plan: Plan) -> list:
    """The detected structure as the thesis writes it: one chain per bolt."""
    return [" ⊑ ".join([bolt] + [o.name for o, _hole in chain])
            for bolt, chain in plan.chains().items()]


def _head(chain):
    """The elementary bolt a chain's bolt-part starts with."""
    x = chain[0]
    while isinstance(x, list):
        x = x[0]
    return x


def _chains(chain):
    """Every chain of a poset, nested ones included (outer first)."""
    out = [chain]
    for x in chain[1:]:
        if isinstance(x, list):
            out.extend(_chains(x))
    if isinstance(chain[0], list):
        out.extend(_chains(chain[0]))
    return out


def _labels(x, names) -> Counter:
    if isinstance(x, list):
        c = Counter()
        for y in x:
            c += _labels(y, names)
        return c
    return Counter([names[x][0]])


def _node_for(plan: Plan, bolt_colour, chain_labels: Counter, head_is_part: bool, used=()):
    """The Assembly node whose bolt-part is the bolt of this chain: matched on colour and,
    among equals, on how well its chain's labels agree; bolts another chain of the poset
    took already (``used``) are not candidates."""
    best, score = None, None
    for node in plan.root.assemblies():
        if head_is_part != isinstance(node.bolt, Part):
            continue
        bolt = node.main_bolt()
        if (bolt.name, head_is_part) in used:
            continue
        if bolt_colour and bolt.color and bolt.color != bolt_colour:
            continue
        have = Counter(o.kind for o, _ in plan.chain(bolt.name))
        s = sum((have & chain_labels).values()) - sum((have - chain_labels).values())
        if score is None or s > score:
            best, score = node, s
    return best


def _contains(node, part) -> bool:
    return node is part or (isinstance(node, Assembly) and any(o is part for o in node.objects()))


def _before_successor(plan: Plan, bolt: str, sub: list, i: int, names: dict):
    """(node, misc index) where a part inserted goes just before the object the poset puts
    after element ``i`` of chain ``sub`` -- the objects of the poset chain matched in order,
    by label, to the detected chain of ``bolt``."""
    chain = [o for o, _hole in plan.chain(bolt)]
    k = 0
    succ = None
    for j, x in enumerate(sub[1:], 1):
        labels = set(_labels(x, names)) if isinstance(x, list) else {names[x][0]}
        if j == i:
            continue
        m = next((q for q in range(k, len(chain)) if chain[q].kind in labels), None)
        if m is None:
            continue
        if j > i:
            succ = chain[m]
            break
        k = m + 1
    if succ is None:
        return None
    best = None
    for node in plan.root.assemblies():
        if node.main_bolt().name != bolt:
            continue
        for j, child in enumerate(node.misc):
            if _contains(child, succ):
                best = (node, j)
        if _contains(node.nut, succ):
            best = (node, len(node.misc))
    return best


def _swap(node, old, new):
    if node is old:
        return new
    if isinstance(node, Part):
        return node
    return replace(node, bolt=_swap(node.bolt, old, new), misc=tuple(_swap(m, old, new) for m in node.misc),
                   nut=_swap(node.nut, old, new))


def fuse(plan: Plan, chain: list, names: dict) -> tuple:
    """Insert into ``plan`` what the action poset ``chain`` has and the plan lacks.

    ``names`` maps the poset's ids to (label, colour). Returns (fused plan, inserted parts,
    unresolved differences).
    """
    inserted, unresolved = [], []
    have = Counter(o.kind for o in plan.objects())
    want = _labels(chain, names)
    missing = want - have
    if not missing:
        return plan, inserted, unresolved
    used = set()
    for sub in _chains(chain):
        head = _head(sub)
        sub_labels = Counter([names[head][0]])
        for x in sub[1:]:
            sub_labels[names[x][0] if not isinstance(x, list) else "ASSEMBLY"] += 1
        is_part = not isinstance(sub[0], list)
        node = _node_for(plan, names[head][1], sub_labels, is_part, used)
        if node is not None:
            used.add((node.main_bolt().name, is_part))
        for i, x in enumerate(sub[1:], 1):
            if isinstance(x, list):
                continue
            label, colour = names[x]
            if missing[label] <= 0:
                continue
            if node is None:
                unresolved.append({"label": label, "why": f"no detected assembly has the bolt of {label}"})
                missing[label] -= 1
                continue
            bolt = node.main_bolt().name
            on_bolt = Counter(o.kind for o, _ in plan.chain(bolt))
            in_poset = Counter(names[y][0] for y in sub[1:] if not isinstance(y, list))
            if on_bolt[label] >= in_poset[label]:
                continue                      # this bolt has all of them: another one lacks it
            if label not in INSERTABLE or i == len(sub) - 1:
                unresolved.append({"label": label, "bolt": bolt,
                                   "why": "a missing nut-part or a part with several holes cannot be inserted"})
                missing[label] -= 1
                continue
            where = _before_successor(plan, bolt, sub, i, names)
            if where is None:
                unresolved.append({"label": label, "bolt": bolt,
                                   "why": "the part after it is not in the detected chain"})
                missing[label] -= 1
                continue
            target, pos = where
            number = 1 + max([o.number for o in plan.objects() if o.kind == label] or [0])
            part = Part(label, number, (Slot(bolt),), colour if colour else None)
            new_node = replace(target, misc=target.misc[:pos] + (part,) + target.misc[pos:])
            plan = Plan(_swap(plan.root, target, new_node), plan.file)
            node = next(n for n in plan.root.assemblies() if n.main_bolt().name == bolt
                        and isinstance(n.bolt, Part) == is_part)
            inserted.append({"part": part.name, "label": label, "bolt": bolt, "position": pos})
            missing[label] -= 1
    for label, n in missing.items():
        if n > 0 and not any(u["label"] == label for u in unresolved):
            unresolved.append({"label": label, "count": n, "why": "not located in the detected chains"})
    fused = parse_plan(format_plan(plan))          # canonical and checked by the grammar
    problems = check_feasibility(fused)
    if problems:
        unresolved.append({"why": f"fused plan infeasible: {problems[0]}"})
        return plan if not inserted else fused, inserted, unresolved
    return fused, inserted, unresolved
