"""Export of analysis results: search trees and instance trees as DOT (graphviz), JSON.

The search tree is drawn as in thesis Fig. 3.15: each node shows its rule, the concept it
touched and its judgment (cost); the nodes on the solution path are double-framed; pruned
nodes are grey, with the reason.
"""
from __future__ import annotations

import contextlib
import contextvars
import os
import re
import shutil
import subprocess
import sys
from typing import TYPE_CHECKING, Iterable

import graphviz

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


#: Search trees with more nodes than this are folded (:func:`search_tree_dot`).
FOLD_ABOVE = 40
#: Largest drawing (inches at 72 dpi: 1872 x 1080 px); Graphviz scales bigger ones down.
SCREEN_SIZE = "26,15"


def search_tree_dot(result: AnalysisResult, max_nodes: int | None = 2000,
                    solution: int = 0, fold: bool | None = None) -> graphviz.Digraph:
    """The search tree as a :class:`graphviz.Digraph`.

    A small tree is drawn whole. A tree of more than :data:`FOLD_ABOVE` nodes is folded so that
    it fits a screen (``fold`` forces either way). The solution path stays, double-framed and
    bold. Each subtree hanging off the path becomes one grey note per path node that gives
    its size, its rules and how many of its nodes were pruned. A run of path steps without
    alternatives is one box with a line per step. ``max_nodes`` still limits an unfolded
    drawing: nodes off the solution path beyond it are left out (and counted in the label).
    """
    tree = result.tree
    path = list(result.solution_path(solution))
    if fold is None:
        fold = tree.number_of_nodes() > FOLD_ABOVE and len(path) > 1
    dot = graphviz.Digraph("search_tree", graph_attr={"rankdir": "TB", "fontsize": "10"},
                           node_attr={"shape": "box", "fontsize": "9", "fontname": "Helvetica"})
    label = f"{result.kb.name}: {result.reason}; expanded {result.stats['expanded']}"
    if fold:
        _folded_tree(dot, tree, path)
        label += f"; {tree.number_of_nodes()} nodes, folded off the solution path"
        dot.attr(label=_esc(label), labelloc="t", size=SCREEN_SIZE, ranksep="0.25",
                 nodesep="0.2")
        return dot
    on_path = set(path)
    nodes = list(tree.nodes)
    if max_nodes is not None and len(nodes) > max_nodes:
        keep = set(on_path)
        for n in sorted((n for n in nodes if not isinstance(n, tuple)), key=lambda n: n):
            if len(keep) >= max_nodes:
                break
            keep.add(n)
        keep |= {n for n in nodes if isinstance(n, tuple)
                 and next(iter(tree.predecessors(n)), None) in on_path}
    else:
        keep = set(nodes)
    omitted = len(nodes) - len(keep)
    if omitted:
        label += f"; {omitted} nodes not drawn"
    dot.attr(label=_esc(label), labelloc="t", size=SCREEN_SIZE)
    for n in nodes:
        if n in keep:
            dot.node(_node_id(n), _esc(_node_text(tree.nodes[n])),
                     **_node_style(tree.nodes[n], n in on_path))
    for u, v in tree.edges:
        if u in keep and v in keep:
            dot.edge(_node_id(u), _node_id(v),
                     **({"penwidth": "2"} if u in on_path and v in on_path else {}))
    return dot


def _node_text(a: dict) -> str:
    text = f"{a['rule']}: {a['concept']}"
    if a.get("detail"):
        text += f"\n{a['detail']}"
    text += f"\ncost {a['cost']:.3g}"
    if a.get("reason"):
        text += f"\n{a['reason']}"
    return text


def _node_style(a: dict, on_path: bool) -> dict:
    style = dict(_STATUS_STYLE.get(a["status"], {}))
    if on_path:
        style["peripheries"] = "2"
        style["penwidth"] = "1.5"
    return style


def _folded_tree(dot: graphviz.Digraph, tree, path: list) -> None:
    """The solution path, runs of steps merged, each side subtree folded into a note."""
    import networkx as nx
    on_path = set(path)
    boxes: list[list] = []  # runs of path nodes drawn as one box
    for n in path:
        if boxes and not _side_children(tree, boxes[-1][-1], on_path) and \
                tree.nodes[n].get("status") == tree.nodes[boxes[-1][-1]].get("status"):
            boxes[-1].append(n)
        else:
            boxes.append([n])
    previous = None
    for run in boxes:
        lines = [f"{tree.nodes[n]['rule']}: {tree.nodes[n]['concept']}"
                 + (f" -- {tree.nodes[n]['detail']}" if tree.nodes[n].get("detail") else "")
                 for n in run]
        last = tree.nodes[run[-1]]
        lines.append(f"cost {last['cost']:.3g}" + (f"; {last['reason']}" if last.get("reason") else ""))
        if len(run) > 1:
            lines[0] = f"[{len(run)} steps] " + lines[0]
        box = _node_id(run[0])
        dot.node(box, _esc("\n".join(lines)) if len(run) == 1 else
                 "\\l".join(_esc(x) for x in lines) + "\\l",
                 **_node_style(last, True))
        if previous is not None:
            dot.edge(previous, box, penwidth="2", weight="10")
        previous = box
        side = _side_children(tree, run[-1], on_path)
        if side:
            sub = set()
            for c in side:
                sub |= {c} | nx.descendants(tree, c)
            rules: dict[str, int] = {}
            for m in sub:
                rules[tree.nodes[m]["rule"]] = rules.get(tree.nodes[m]["rule"], 0) + 1
            pruned = sum(1 for m in sub if tree.nodes[m].get("status") == "pruned")
            best = min(tree.nodes[m]["cost"] for m in sub)
            text = (f"{len(side)} alternative(s), {len(sub)} node(s)\n"
                    + ", ".join(f"{r} x{k}" for r, k in sorted(rules.items(), key=lambda x: (-x[1], x[0])))
                    + f"\n{pruned} pruned; lowest cost {best:.3g}")
            note = f"fold_{box}"
            with dot.subgraph() as row:  # the note beside its box, not below it
                row.attr(rank="same")
                row.node(box)
                row.node(note, _esc(text), shape="note", color="grey60", fontcolor="grey30",
                         fontsize="8")
            dot.edge(box, note, style="dashed", color="grey60", arrowhead="none")


def _side_children(tree, n, on_path) -> list:
    return [c for c in tree.successors(n) if c not in on_path]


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


#: the SVGs that :func:`write_dot` leaves to the end of a :func:`svgs_together` block
_PENDING: contextvars.ContextVar = contextvars.ContextVar("ernest_pending_svgs", default=None)


def write_dot(dot: graphviz.Digraph | graphviz.Graph | str, path: str, svg: bool = True,
              max_seconds: float = 60.0) -> list[str]:
    """Write ``path`` (DOT source; ``-`` for standard output) and, when the ``dot`` binary
    exists and ``svg``, the SVG next to it (``x.dot`` -> ``x.svg``). Returns the files written.

    ``dot`` may be a graphviz graph or DOT text. Layout by Graphviz is stopped after
    ``max_seconds`` (then no SVG is written); a file that cannot be written is an
    :class:`~ernest.errors.InputError` naming it. Inside :func:`svgs_together` the SVG is
    drawn when the block ends (and listed now; the block says which could not be drawn).
    """
    from .cliutil import is_regular_output, write_text
    source = dot if isinstance(dot, str) else dot.source
    if path == "-":
        sys.stdout.write(source)
        return []
    regular = is_regular_output(path)
    write_text(path, source)  # atomic; never replaces a device or a FIFO
    if not regular:
        return [path]
    written = [path]
    if svg and shutil.which("dot"):
        target = (path[:-4] if path.endswith(".dot") else path) + ".svg"
        if not is_regular_output(target):
            return written
        pending = _PENDING.get()
        if pending is not None:
            pending.append((path, target, max_seconds))
            return written + [target]
        if _draw_svg(path, target, max_seconds):
            written.append(target)
    return written


def _draw_svg(path: str, target: str, max_seconds: float) -> bool:
    """Lay out the DOT file ``path`` into ``target``; False if Graphviz failed or took too long."""
    try:
        with open(path, "rb") as fh:
            data = subprocess.run(["dot", "-Tsvg"], stdin=fh, capture_output=True,
                                  timeout=max_seconds, check=True).stdout
        with open(target, "wb") as fh:
            fh.write(data)
    except (OSError, subprocess.SubprocessError):
        return False
    return True


class SvgBatch:
    """What :func:`svgs_together` drew: ``failed``, the SVG files listed by :func:`write_dot`
    that could not be drawn (Graphviz failed or ran out of time)."""

    def __init__(self):
        self.failed: set = set()

    def kept(self, files: list) -> list:
        """``files`` without the SVGs that could not be drawn."""
        return [f for f in files if f not in self.failed]


@contextlib.contextmanager
def svgs_together():
    """Within the block, :func:`write_dot` writes the DOT files at once and Graphviz draws
    all their SVGs at the end in one ``dot`` process (``dot -O``): a start of Graphviz costs
    more than laying out a small graph (5 small graphs: 58 → 21 ms). Where
    that process fails or runs out of time, each SVG is drawn on its own, as without the
    block. Yields an :class:`SvgBatch`.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with svgs_together() as batch:
    ...         files = write_dot("digraph { a -> b }", os.path.join(d, "g.dot"))
    ...     drawn = shutil.which("dot") is None or os.path.getsize(os.path.join(d, "g.svg")) > 0
    >>> drawn, batch.failed
    (True, set())
    """
    pending: list = []
    token = _PENDING.set(pending)
    batch = SvgBatch()
    try:
        yield batch
    except BaseException as exc:
        _PENDING.reset(token)
        if pending and isinstance(exc, Exception):  # not on Ctrl-C
            _draw_svgs(pending)  # what was written before the error gets its pictures
        raise
    _PENDING.reset(token)
    if pending:
        batch.failed = _draw_svgs(pending)


_PAGE_ID = re.compile(rb'id="page\d+,\d+_graph(\d+)"')


def _draw_svgs(pending: list) -> set:
    """Draw ``[(dot file, svg file, seconds)]`` in one Graphviz process; the SVGs that could
    not be drawn."""
    args = [os.path.join(".", p) if p.startswith("-") else p for p, _, _ in pending]
    try:
        done = subprocess.run(["dot", "-Tsvg", "-O", *args], stdin=subprocess.DEVNULL,
                              capture_output=True,
                              timeout=min(t for _, _, t in pending)).returncode == 0
    except (OSError, subprocess.SubprocessError):
        done = False
    failed = set()
    for (path, target, seconds), arg in zip(pending, args):
        out = arg + ".svg"  # what -O names it
        try:
            if done and os.path.isfile(out):
                with open(out, "rb") as fh:
                    data = fh.read()
                # one process numbers its graphs as pages (id "page0,1_graph0"): the SVG
                # becomes byte for byte what a process of its own draws
                with open(target, "wb") as fh:
                    fh.write(_PAGE_ID.sub(rb'id="graph\1"', data, count=1))
                os.remove(out)
                continue
            if os.path.lexists(out):
                os.remove(out)  # possibly cut short
        except OSError:
            pass
        if not _draw_svg(path, target, seconds):
            failed.add(target)
    return failed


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
