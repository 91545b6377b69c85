"""Export of analysis results: search trees and instance trees as DOT (graphviz), JSON.

The search tree is drawn as in thesis Fig. 3.15: each node shows its rule, the concept it
touched and its judgment (cost); the nodes on the solution path are double-framed; pruned
nodes are grey, with the reason.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from typing import TYPE_CHECKING, Iterable

import graphviz

from .errors import InputError
from .instances import Instance, to_dict

if TYPE_CHECKING:
    from .analysis import AnalysisResult

_STATUS_STYLE = {
    "goal": {"color": "darkgreen", "fontcolor": "darkgreen"},
    "pruned": {"color": "grey60", "fontcolor": "grey40", "style": "dashed"},
    "open": {"color": "grey40"},
    "expanded": {},
}


def _esc(text: str) -> str:
    return str(text).replace("\\", "\\\\").replace('"', '\\"')


def search_tree_dot(result: AnalysisResult, max_nodes: int | None = 2000,
                    solution: int = 0) -> graphviz.Digraph:
    """The search tree as a :class:`graphviz.Digraph`.

    ``max_nodes`` keeps big trees readable: nodes off the solution path beyond it are left
    out (and counted in the graph label).
    """
    tree = result.tree
    path = set(result.solution_path(solution))
    nodes = list(tree.nodes)
    if max_nodes is not None and len(nodes) > max_nodes:
        keep = set(path)
        for n in sorted((n for n in nodes if not isinstance(n, tuple)), key=lambda n: n):
            if len(keep) >= max_nodes:
                break
            keep.add(n)
        keep |= {n for n in nodes if isinstance(n, tuple) and next(iter(tree.predecessors(n)), None) in path}
    else:
        keep = set(nodes)
    dot = graphviz.Digraph("search_tree", graph_attr={"rankdir": "TB", "fontsize": "10"},
                           node_attr={"shape": "box", "fontsize": "9", "fontname": "Helvetica"})
    omitted = len(nodes) - len(keep)
    label = f"{result.kb.name}: {result.reason}; expanded {result.stats['expanded']}"
    if omitted:
        label += f"; {omitted} nodes not drawn"
    dot.attr(label=_esc(label), labelloc="t")
    for n in nodes:
        if n not in keep:
            continue
        a = tree.nodes[n]
        text = f"{a['rule']}: {a['concept']}"
        if a.get("detail"):
            text += f"\n{a['detail']}"
        text += f"\ncost {a['cost']:.3g}"
        if a.get("reason"):
            text += f"\n{a['reason']}"
        style = dict(_STATUS_STYLE.get(a["status"], {}))
        if n in path:
            style["peripheries"] = "2"
            style["penwidth"] = "1.5"
        dot.node(_node_id(n), _esc(text), **style)
    for u, v in tree.edges:
        if u in keep and v in keep:
            dot.edge(_node_id(u), _node_id(v), **({"penwidth": "2"} if u in path and v in path else {}))
    return dot


def _node_id(n) -> str:
    return f"p{n[1]}" if isinstance(n, tuple) else f"n{n}"


def instance_tree_dot(roots: Iterable[Instance], name: str = "instances") -> graphviz.Digraph:
    """The final instance trees (I nodes of thesis Fig. B.7-B.10), one cluster per root."""
    dot = graphviz.Digraph(name, node_attr={"shape": "box", "fontsize": "9", "fontname": "Helvetica"})
    counter = [0]

    def add(inst: Instance, parent: str | None, role: str | None):
        counter[0] += 1
        nid = f"i{counter[0]}"
        label = inst.concept if inst.primitive is None else f"{inst.concept}\n{inst.primitive.id}"
        dot.node(nid, _esc(label), **({"style": "rounded"} if inst.primitive is not None else {}))
        if parent is not None:
            dot.edge(parent, nid, label=_esc(role) if role and role != inst.concept else "")
        for r, child in inst.parts:
            add(child, nid, r)
    for root in roots:
        add(root, None, None)
    return dot


def write_dot(dot: graphviz.Digraph | graphviz.Graph | str, path: str, svg: bool = True,
              max_seconds: float = 60.0) -> list[str]:
    """Write ``path`` (DOT source; ``-`` for standard output) and, when the ``dot`` binary
    exists and ``svg``, the SVG next to it (``x.dot`` -> ``x.svg``). Returns the files written.

    ``dot`` may be a graphviz graph or DOT text. Layout by Graphviz is stopped after
    ``max_seconds`` (then no SVG is written); a file that cannot be written is an
    :class:`~ernest.errors.InputError` naming it.
    """
    source = dot if isinstance(dot, str) else dot.source
    if path == "-":
        sys.stdout.write(source)
        return []
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(source)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", path) from None
    written = [path]
    if svg and shutil.which("dot"):
        base = path[:-4] if path.endswith(".dot") else path
        try:
            data = subprocess.run(["dot", "-Tsvg"], input=source.encode("utf-8"),
                                  capture_output=True, timeout=max_seconds, check=True).stdout
        except (OSError, subprocess.SubprocessError):
            return written
        with open(base + ".svg", "wb") as fh:
            fh.write(data)
        written.append(base + ".svg")
    return written


def result_to_dict(result: AnalysisResult, with_attributes: bool = True) -> dict:
    """A JSON-ready summary of an analysis (schema in docs/kb-format.md)."""
    sols = []
    for s in result.solutions:
        sols.append({"cost": round(s.cost, 6),
                     "trees": [to_dict(r, with_attributes) for r in s.roots]})
    best = result.best
    return {
        "kb": result.kb.name,
        "accepted": result.accepted,
        "partial": result.partial,
        "reason": result.reason,
        "stats": result.stats,
        "solutions": sols,
        "best_partial": None if result.accepted or best is None else
        {"cost": round(best.cost, 6), "trees": [to_dict(r, with_attributes) for r in best.roots]},
    }
