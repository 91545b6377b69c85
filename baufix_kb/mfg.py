"""Mating feature graphs: the denotational semantics S of assembly sequence plans.

Bauckhage (2002), 4.2.2-4.2.3 and Appendix D. A mating feature graph is an ``nx.DiGraph``
whose vertices are the mating features of the objects of an assembly and whose edges relate
them:

Vertices (ids are strings)
    ``"BOLTn"``  the head of bolt n (feature ``HEAD``);
    ``"BARn.j"`` hole j of bar n, one vertex per hole (``HOLE``);
    ``"CUBEn"``  the centre of cube n, a virtual feature (``CENTER``), and ``"CUBEn.j"`` its
    hole j (``HOLE``) -- by default only occupied holes, as in Fig. 4.4(c); with
    ``all_cube_holes=True`` every hole, the literal rule ``cubeholeS[[()]]`` of Appendix D;
    ``"RNUTn"``, ``"RINGn"``, ``"FELLYn"``, ``"SOCKETn"`` the one hole of these (``HOLE``).

Vertex attributes
    ``feature`` (HEAD, HOLE, CENTER), ``object`` (BOLT, BAR, CUBE, RNUT, RING, FELLY, SOCKET),
    ``holes`` (3, 5 or 7; bars only), ``color`` (when known: from the plan, else the constant
    colour of the kind -- rhomb-nuts orange, rings purple, fellies red, sockets ivory, bars
    wood), ``xy`` (image coordinates ``(x, y)``, when the plan gives them, 4.3.2).

Edge attribute ``relation``
    ``"ADJ"``   between neighbouring holes of a bar and between a cube's centre and its holes,
    in both directions (``intrapartS``); ``"CHAIN"`` the ⊑ edges: from the last feature on
    a bolt to the feature put on next (``...holeS``); ``"0"``, ``"90"``, ``"180"`` between
    the heads of two bolts attached to the same bar (0 for equal side flags, else 180) or
    cube (90 for neighbouring holes, 180 for opposite ones), in both directions
    (``interpartS``).

Examples
--------
>>> from baufix_kb.plans import parse_plan
>>> G = plan_to_graph(parse_plan(
...     "ASSEMBLY(HighestLevel) BOLT3 ASSEMBLY(ComplexNut) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 "
...     "BAR1 () (BOLT1,a) () (BOLT2,a) () CUBE2 (BOLT1) () () () CUBE1 (BOLT2) () (BOLT3) ()"))
>>> G.number_of_nodes(), len(objects(G))                  # Fig. 4.4(c)
(13, 6)
>>> G.edges["BOLT1", "BOLT2"]["relation"], G.edges["BOLT2", "BOLT3"]["relation"]
('0', '180')
>>> [v for v in nx.dfs_preorder_nodes(chain_subgraph(G), "BOLT2")]
['BOLT2', 'BAR1.4', 'CUBE1.1']
"""
from __future__ import annotations

import json
from typing import Any

import networkx as nx

from ernest.errors import InputError

from .plans import Assembly, Part, Plan

__all__ = [
    "RELATIONS", "FEATURES", "plan_to_graph", "graph_to_dot", "graph_to_json",
    "graph_from_json", "node_match", "edge_match", "is_isomorphic", "objects",
    "object_of", "chain_subgraph", "NODE_LABELS", "MATCH_WEIGHTS",
]

#: Edge labels (4.2.2: ν : E → {ADJ, ⊑, 0°, 90°, 180°}); "CHAIN" stands for ⊑.
RELATIONS = ("ADJ", "CHAIN", "0", "90", "180")
#: Vertex feature types.
FEATURES = ("HEAD", "HOLE", "CENTER")
#: Vertex attributes that make up a vertex label for matching (image coordinates excluded).
NODE_LABELS = ("feature", "object", "holes", "color")
#: Weights for :mod:`ernest.matching`: ignore image coordinates (4.3.2, weight 0).
MATCH_WEIGHTS = {"xy": 0.0}


def _angle_bar(s: str, t: str) -> str:
    return "0" if s == t else "180"          # ϕ(s, s') of 4.2.3


def _angle_cube(i: int, k: int) -> str:
    return "90" if abs(i - k) % 2 == 1 else "180"   # ψ(i, i') of Appendix D


class _Semantics:
    """partS and its subfunctions, applied to one growing graph (Appendix D)."""

    def __init__(self, all_cube_holes: bool):
        self.G = nx.DiGraph()
        self.all_cube_holes = all_cube_holes
        self.last: dict[str, str] = {}       # bolt name -> last vertex of its ⊑ chain
        self.seen: set[str] = set()

    # partS[[ASSEMBLY(f) B M1 ... Mn N]] Γ = partS[[N]] ... partS[[M1]] partS[[B]] Γ
    def run(self, root: Assembly) -> None:
        for node in root.objects():          # left to right, not recursive
            self.part(node)

    def part(self, node: Part) -> None:
        if node.name in self.seen:
            raise InputError(f"{node.name} appears twice in the plan; S is undefined",
                             line=node.line, column=node.column)
        self.seen.add(node.name)
        if node.kind == "BOLT":
            self.bolt(node)
        elif node.kind in ("BAR", "CUBE"):
            self.multi(node)
        else:
            self.single(node)

    def _vertex(self, v: str, part: Part, feature: str, xy=None, **extra) -> None:
        attrs: dict[str, Any] = {"feature": feature, "object": part.kind}
        attrs.update(extra)
        color = part.known_color
        if color is not None:
            attrs["color"] = color
        if xy is not None:
            attrs["xy"] = tuple(xy)
        self.G.add_node(v, **attrs)

    # boltS[[BOLT n]]
    def bolt(self, part: Part) -> None:
        self._vertex(part.name, part, "HEAD", part.xy)
        self.last[part.name] = part.name

    # the ⊑ edge of rnutholeS, barholeS, cubeholeS, ...: from the last element of the chain
    def attach(self, v: str, bolt: str, part: Part, slot) -> None:
        if bolt not in self.last:
            raise InputError(f"{part.name} holds {bolt}, which is not (yet) in the plan; "
                             f"S is undefined", line=slot.line, column=slot.column)
        self.G.add_edge(self.last[bolt], v, relation="CHAIN")
        self.last[bolt] = v

    # rnutholeS, ringholeS, fellyholeS, socketholeS
    def single(self, part: Part) -> None:
        slot = part.slots[0] if part.slots else None
        xy = slot.xy if slot is not None and slot.xy is not None else part.xy
        self._vertex(part.name, part, "HOLE", xy)
        for s in part.slots:
            if s.bolt is not None:
                self.attach(part.name, s.bolt, part, s)

    # partS[[BAR n H1..Hm]] = interpartS intrapartS barholeS[[Hm]] n m ... barholeS[[H1]] n 1
    # partS[[CUBE n H1..H4]] likewise with cubeholeS
    def multi(self, part: Part) -> None:
        bar = part.kind == "BAR"
        holes: list[str] = []
        for j, s in enumerate(part.slots, 1):
            if not bar and s.bolt is None and not self.all_cube_holes:
                continue
            v = f"{part.name}.{j}"
            if bar:
                self._vertex(v, part, "HOLE", s.xy, holes=part.holes)
            else:
                self._vertex(v, part, "HOLE", s.xy)
            holes.append(v)
            if s.bolt is not None:
                self.attach(v, s.bolt, part, s)
        # intrapartS
        if bar:
            for a, b in zip(holes, holes[1:]):
                self.G.add_edge(a, b, relation="ADJ")
                self.G.add_edge(b, a, relation="ADJ")
        else:
            self._vertex(part.name, part, "CENTER", part.xy)
            for h in holes:
                self.G.add_edge(h, part.name, relation="ADJ")
                self.G.add_edge(part.name, h, relation="ADJ")
        # interpartS: P1 = bolts in the holes with their side flag (bars) or hole index (cubes)
        if bar:
            p1 = [(s.bolt, s.side) for s in part.slots if s.bolt is not None and s.side is not None]
        else:
            p1 = [(s.bolt, j) for j, s in enumerate(part.slots, 1) if s.bolt is not None]
        for v, s in p1:
            for w, t in p1:
                if v != w:
                    label = _angle_bar(s, t) if bar else _angle_cube(s, t)
                    self.G.add_edge(v, w, relation=label)


def plan_to_graph(plan: Plan | Assembly, all_cube_holes: bool = False) -> nx.DiGraph:
    """The mating feature graph of a plan: the semantics function S (4.2.3, Appendix D).

    Parameters
    ----------
    plan : Plan or Assembly
    all_cube_holes : bool
        If True, every cube hole gets a vertex (Appendix D's literal ``cubeholeS[[()]]``);
        by default only occupied ones do, as in Fig. 4.4(c).

    Returns
    -------
    networkx.DiGraph
        Attributes as described in the module docstring; vertices are added in the order S
        creates them. Different syntactic structures of one assembly give isomorphic graphs.

    Raises
    ------
    ernest.errors.InputError
        Where S is undefined: a slot names a bolt that is not in the plan or comes later,
        or an object appears twice.

    Notes
    -----
    Where two objects relate the same pair of bolts, the label computed last wins, as in
    ``ν⟨e ↦ ϕ(s, s')⟩``; in a feasible assembly both agree.

    Examples
    --------
    >>> from baufix_kb.plans import parse_plan
    >>> p = parse_plan("ASSEMBLY(HighestLevel) BOLT1[red] CUBE1[yellow] (BOLT1) () () ()")
    >>> sorted(plan_to_graph(p).nodes(data=True))
    [('BOLT1', {'feature': 'HEAD', 'object': 'BOLT', 'color': 'red'}), ('CUBE1', {'feature': 'CENTER', 'object': 'CUBE', 'color': 'yellow'}), ('CUBE1.1', {'feature': 'HOLE', 'object': 'CUBE', 'color': 'yellow'})]
    >>> plan_to_graph(p, all_cube_holes=True).number_of_nodes()
    6
    """
    root = plan.root if isinstance(plan, Plan) else plan
    sem = _Semantics(all_cube_holes)
    try:
        sem.run(root)
    except InputError as exc:
        file = plan.file if isinstance(plan, Plan) else None
        raise InputError(exc.message, file=file, line=exc.line, column=exc.column) from None
    return sem.G


# --------------------------------------------------------------------------- inspection

def object_of(vertex: str) -> str:
    """The object a vertex belongs to: ``"BAR1.3" -> "BAR1"``, ``"BOLT2" -> "BOLT2"``."""
    return vertex.split(".", 1)[0]


def objects(G: nx.DiGraph) -> list[set]:
    """The vertex sets of the objects: components of the ADJ edges (4.2.2), in vertex order."""
    H = nx.Graph()
    H.add_nodes_from(G)
    H.add_edges_from((u, v) for u, v, r in G.edges(data="relation") if r == "ADJ")
    order = {v: i for i, v in enumerate(G)}
    return sorted((set(c) for c in nx.connected_components(H)),
                  key=lambda c: min(order[v] for v in c))


def chain_subgraph(G: nx.DiGraph) -> nx.DiGraph:
    """The subgraph of the ⊑ (CHAIN) edges: one path per bolt, starting at its head."""
    return G.edge_subgraph((u, v) for u, v, r in G.edges(data="relation") if r == "CHAIN").copy()


# --------------------------------------------------------------------------- matching

def node_match(a: dict, b: dict) -> bool:
    """Vertex labels equal on :data:`NODE_LABELS` (coordinates ignored); for networkx."""
    return all(a.get(k) == b.get(k) for k in NODE_LABELS)


def edge_match(a: dict, b: dict) -> bool:
    """Edge labels equal (``relation``); for networkx."""
    return a.get("relation") == b.get("relation")


def is_isomorphic(G1: nx.DiGraph, G2: nx.DiGraph) -> bool:
    """Whether two mating feature graphs describe the same assembly topology (4.3.1)."""
    return nx.is_isomorphic(G1, G2, node_match=node_match, edge_match=edge_match)


def node_match_where_known(a: dict, b: dict) -> bool:
    """Like :func:`node_match`, but a colour only counts where both graphs know it (a plan
    may leave colours out; an image always has them)."""
    if any(a.get(k) != b.get(k) for k in NODE_LABELS if k != "color"):
        return False
    return a.get("color") is None or b.get("color") is None or a["color"] == b["color"]


def same_assembly(G1: nx.DiGraph, G2: nx.DiGraph) -> bool:
    """The success criterion of detection (thesis 6.3): the graphs are isomorphic, colours
    compared where both know them."""
    return nx.is_isomorphic(G1, G2, node_match=node_match_where_known, edge_match=edge_match)


# --------------------------------------------------------------------------- JSON / DOT

def graph_to_json(G: nx.DiGraph) -> dict:
    """``networkx.node_link_data(G, edges="edges")``, with ``xy`` as a list."""
    data = nx.node_link_data(G, edges="edges")
    for n in data["nodes"]:
        if "xy" in n:
            n["xy"] = list(n["xy"])
    return data


def graph_from_json(data: dict | str) -> nx.DiGraph:
    """Inverse of :func:`graph_to_json` (a dict or JSON text); ``xy`` back to a tuple.

    Raises
    ------
    ernest.errors.InputError
        When the data is no node-link graph.
    """
    try:
        if isinstance(data, str):
            data = json.loads(data)
        G = nx.node_link_graph(data, edges="edges")
    except (ValueError, KeyError, TypeError, nx.NetworkXError) as exc:
        raise InputError(f"not a node-link mating feature graph: {exc}") from None
    for _, attrs in G.nodes(data=True):
        if "xy" in attrs and attrs["xy"] is not None:
            attrs["xy"] = tuple(attrs["xy"])
    return G


#: Graphviz fill colours for baufix colours.
_FILL = {"red": "#d62728", "orange": "#ff7f0e", "yellow": "#ffd700", "green": "#2ca02c",
         "blue": "#1f77b4", "purple": "#9467bd", "ivory": "#fffff0", "wood": "#deb887",
         "white": "#ffffff", "black": "#000000"}
_DARK = {"red", "green", "blue", "purple", "black"}
_EDGE_LABEL = {"ADJ": "ADJ", "CHAIN": "⊑", "0": "0°", "90": "90°", "180": "180°"}


def graph_to_dot(G: nx.DiGraph, name: str = "mfg") -> str:
    """DOT text drawing a mating feature graph as in Fig. 4.4(c).

    Vertices are labelled ``OBJECT, FEATURE`` (bars ``5HBAR``, as in Table 4.1) and filled
    with their object's colour (grey when unknown); edges carry ``ADJ``, ``⊑`` or the angle.
    Pairs of opposite edges with the same label (ADJ, angles) are drawn as one undirected
    line. The text is deterministic.
    """
    import graphviz

    dot = graphviz.Digraph(name, graph_attr={"rankdir": "LR"},
                           node_attr={"shape": "ellipse", "style": "filled", "fontsize": "10"},
                           edge_attr={"fontsize": "9"})
    ids = {v: f"n{i}" for i, v in enumerate(G)}
    for v, a in G.nodes(data=True):
        obj = a.get("object", "?")
        if obj == "BAR" and a.get("holes"):
            obj = f"{a['holes']}HBAR"
        color = a.get("color")
        attrs = {"fillcolor": _FILL.get(color, "#cccccc") if color else "#cccccc",
                 "tooltip": v}
        if color in _DARK:
            attrs["fontcolor"] = "white"
        dot.node(ids[v], f"{obj}, {a.get('feature', '?')}", **attrs)
    done = set()
    for u, v, r in G.edges(data="relation"):
        if (u, v) in done:
            continue
        label = _EDGE_LABEL.get(r, str(r))
        if G.has_edge(v, u) and G.edges[v, u].get("relation") == r:
            done.add((v, u))
            dot.edge(ids[u], ids[v], label=label, dir="none")
        else:
            dot.edge(ids[u], ids[v], label=label)
    return dot.source
