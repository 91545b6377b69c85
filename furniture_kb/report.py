"""Report hook of the furniture KBs: what ``ernest analyze SCENE --kb furniture --out DIR``
writes besides the engine's ``result.json``, ``search_tree.dot``/``.svg`` and
``instances.dot``:

* ``structures.txt`` -- each detected scene as a syntax tree like Fig. 3.28(c) (roles as
  nodes of their own), its items and the virtual features that joined them, and the items
  left out;
* ``structures.json`` -- the same as JSON (trees in the engine's instance format);
* ``scene.png`` and ``scene.svg`` -- top and perspective view, detected scenes solid,
  the other items wireframes (Fig. 3.28(b)).

The dict returned is merged into ``result.json`` (key ``furniture``).
"""
from __future__ import annotations

import json
import os

from ernest.instances import Instance, bracketed, to_dict, walk


def _role_label(role: str) -> str:
    return role.split("#", 1)[0]


def syntax_tree_text(inst: Instance) -> str:
    """The syntactic structure as in Fig. 3.28(c): a part's role is a node above the
    instance that fills it (``TABLE-PART`` above ``TABLE-SCENE``), unless the role is named
    like the concept; items show their id.

    Examples
    --------
    >>> from ernest import Primitive
    >>> t = Instance.of_primitive(Primitive("t", "TABLE1"))
    >>> c = Instance.of_primitive(Primitive("c", "CHAIR1"))
    >>> s = Instance("TABLE-SCENE", parts=(("TABLE-PART", t), ("CHAIR-PART", c)), modality=0)
    >>> print(syntax_tree_text(s))
    TABLE-SCENE
    ├── TABLE-PART
    │   └── TABLE1 [t]
    └── CHAIR-PART
        └── CHAIR1 [c]
    """
    lines: list[str] = []

    def label(node: Instance) -> str:
        return node.concept if node.primitive is None else f"{node.concept} [{node.primitive.id}]"

    def rec(node: Instance, prefix: str):
        for k, (role, child) in enumerate(node.parts):
            last = k == len(node.parts) - 1
            inner = prefix + ("    " if last else "│   ")
            if _role_label(role) == child.concept:      # the role is the concept: one node
                lines.append(prefix + ("└── " if last else "├── ") + label(child))
                rec(child, inner)
                continue
            lines.append(prefix + ("└── " if last else "├── ") + _role_label(role))
            lines.append(inner + "└── " + label(child))
            rec(child, inner + "    ")
    lines.append(label(inst))
    rec(inst, "")
    return "\n".join(lines)


def scene_links(inst: Instance) -> list[dict]:
    """The feature pairs (attribute ``link``) of every instance of a tree, bottom first."""
    out = [dict(n.attributes["link"]) for n in walk(inst) if n.attributes.get("link")]
    return list(reversed(out))


def _solution_roots(result):
    if result.best is not None:
        return list(result.best.roots)
    if result.best_state is not None:
        return list(result.best_state.roots)
    return []


def summarize(result) -> dict:
    """The detected scenes of an analysis result as plain data (what ``structures.json``
    holds)."""
    kb, ds = result.kb, result.dataset
    roots = _solution_roots(result)
    scenes = [r for r in roots if kb.is_a(r.concept, kb.goal)]
    in_scene = set().union(*(r.primitives for r in scenes)) if scenes else set()
    order = [p.id for p in ds.primitives]
    out_scenes = []
    for k, r in enumerate(scenes):
        out_scenes.append({
            "index": k,
            "concept": r.concept,
            "structure": bracketed(r),
            "items": sorted(r.primitives, key=order.index),
            "links": scene_links(r),
            # the structure only: each level's attributes repeat what its parts hold (the
            # features used grow with the scene), which made the file quadratic in its size
            "tree": to_dict(r, with_attributes=False),
        })
    return {
        "scene": ds.meta.get("scene", ""),
        "accepted": result.accepted,
        "scenes": out_scenes,
        "left_out": [pid for pid in order if pid not in in_scene],
        "other_trees": [bracketed(r) for r in roots if not kb.is_a(r.concept, kb.goal)],
    }


def colouring(result) -> dict[str, int]:
    """Item id -> colour index: by detected scene, or, when the KB's ``data.colour_by``
    names concepts, by the topmost instances of those concepts (the table and shelf scenes
    of a room scene); items of a scene in none of them get the scene's own index."""
    kb = result.kb
    roots = [r for r in _solution_roots(result) if kb.is_a(r.concept, kb.goal)]
    by = list(kb.data.get("colour_by") or [])
    out: dict[str, int] = {}
    k = 0
    for root in roots:
        if by:
            stack = [root]
            while stack:
                node = stack.pop()
                if any(kb.is_a(node.concept, c) for c in by):
                    for pid in node.primitives:
                        out.setdefault(pid, k)
                    k += 1
                    continue
                stack.extend(i for _, i in reversed(node.parts))
        for pid in root.primitives:
            out.setdefault(pid, k)
        k += 1
    return out


def structures_text(result, summary: dict) -> str:
    lines = [f"# {result.kb.name}: {summary['scene'] or result.dataset.source or ''}".rstrip()]
    roots = [r for r in _solution_roots(result) if result.kb.is_a(r.concept, result.kb.goal)]
    if not roots:
        lines.append(f"no {result.kb.goal} found")
    for k, (r, s) in enumerate(zip(roots, summary["scenes"])):
        lines.append("")
        lines.append(f"## scene {k + 1}: {len(s['items'])} items: {', '.join(s['items'])}")
        lines.append(syntax_tree_text(r))
        for lk in s["links"]:
            (ai, af), (bi, bf) = lk["a"], lk["b"]
            lines.append(f"  joined {ai}.{af} - {bi}.{bf} ({lk['distance']:.3f} m)")
    lines.append("")
    lines.append("left out: " + (", ".join(summary["left_out"]) or "nothing"))
    return "\n".join(lines) + "\n"


def write_report(job, out_dir: str | None) -> dict:
    """Report hook (:mod:`ernest.job`): write ``structures.txt``, ``structures.json``,
    ``scene.png`` and ``scene.svg`` into ``out_dir``; return ``{"furniture":
    summary-with-file-names}``. Without ``out_dir`` nothing is written."""
    best = job.outcomes[0].best if job.outcomes else None
    if not out_dir or best is None:
        return {}
    return write_structures(best.result, out_dir, seconds=job.remaining())


#: what drawing costs per item, both views, PNG and SVG (measured on 150-item scenes)
DRAW_SECONDS_PER_ITEM = 0.02


def write_structures(result, out_dir: str, seconds: float | None = None) -> dict:
    """The pictures and structure files of one analysis result (see :func:`write_report`).
    With ``seconds`` left of a time budget, the pictures are drawn only if they fit (the
    SVG first goes); what was left out is listed under ``skipped``."""
    from .drawing import draw_scene

    summary = summarize(result)
    files = []
    path = os.path.join(out_dir, "structures.txt")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(structures_text(result, summary))
    files.append(path)
    path = os.path.join(out_dir, "structures.json")
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(summary, fh, indent=2)
    files.append(path)
    prims = {p.id: p for p in result.dataset.primitives}
    items = [dict(p.data, id=p.id) for p in result.dataset.primitives]
    scene_of = colouring(result)
    links, used = [], []
    for s in summary["scenes"]:
        for lk in s["links"]:
            (ai, af), (bi, bf) = lk["a"], lk["b"]
            links.append((prims[ai].data["features"][af]["at"], prims[bi].data["features"][bf]["at"]))
            used += [(ai, af), (bi, bf)]
    title = f"{summary['scene'] or os.path.basename(result.dataset.source or '')}: " \
            f"{len(summary['scenes'])} {result.kb.goal}(s)"
    formats = ["png", "svg"]
    if seconds is not None:
        cost = DRAW_SECONDS_PER_ITEM * max(len(items), 1)
        formats = ["png", "svg"] if seconds >= cost else ["png"] if seconds >= 0.6 * cost else []
    if formats:
        files += draw_scene(items, scene_of, [os.path.join(out_dir, f"scene.{ext}") for ext in formats],
                            links=links, used=used, title=title)
    brief = {k: v for k, v in summary.items()}
    skipped = [f"scene.{ext}" for ext in ("png", "svg") if ext not in formats]
    if skipped:
        brief["skipped"] = {"files": skipped, "reason": "time budget"}
    brief["scenes"] = [{k: v for k, v in s.items() if k != "tree"} for s in summary["scenes"]]
    brief["outputs"] = files
    return {"furniture": brief}
