"""Matching labeled graphs: exact and subgraph isomorphism, error-correcting subgraph isomorphism.

Graphs are networkx graphs (``Graph`` or ``DiGraph``); a vertex label is the dict of its
attributes, an edge label the dict of the edge's attributes. Labels are compared component
by component with the 0/1 distance of Bauckhage (2002), Sec. 4.3.1: the cost of substituting
one label by another is ``sum(w[a] * (l1[a] != l2[a]))`` over the attribute names ``a``; a
weight of 0 removes a component from the comparison (image coordinates in stereo matching).

The error-correcting subgraph isomorphism (Sec. 4.3, after Messmer and Bunke) edits the
*model* until it is isomorphic to an induced subgraph of the *input*. The edit operations are
vertex deletion, edge deletion, edge insertion and vertex/edge label substitution; extraneous
input vertices are ignored. The subgraph distance is the minimum total cost; the search is a
depth-first branch and bound over assignments ``model vertex -> input vertex or deleted`` with
an admissible lower bound (exact costs towards assigned vertices, a half-star bound on the
edges among unassigned ones, and a linear-sum-assignment bound over all remaining vertices).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping

import networkx as nx
import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = [
    "EditCosts", "MatchResult", "label_cost", "label_matcher", "is_isomorphic",
    "isomorphisms", "subgraph_isomorphisms", "is_subgraph_isomorphic",
    "error_correcting_subgraph_match", "subgraph_distance_lower_bound", "MatchProblem",
    "brute_force_subgraph_match", "edit_cost", "GraphLabels",
]

_EPS = 1e-9
_BIG = 1e12


@dataclass(frozen=True)
class EditCosts:
    """Costs of the edit operations of an error-correcting subgraph isomorphism.

    The defaults are the thesis' choice (Bauckhage 2002, Sec. 4.3.1): vertex deletion 1,
    edge deletion 1, edge insertion 10.

    Parameters
    ----------
    vertex_deletion, edge_deletion, edge_insertion : float
        Cost of deleting a model vertex, deleting a model edge, inserting an edge into the
        model (needed when two mapped input vertices are related but their model vertices
        are not: the model must become an *induced* subgraph of the input).
    charge_incident_edges : bool
        If False (default, the thesis' definition of vertex deletion), deleting a vertex
        deletes its incident edges at no further cost; if True each such edge also costs
        ``edge_deletion`` (the convention of graph edit distance, e.g. networkx).
    """

    vertex_deletion: float = 1.0
    edge_deletion: float = 1.0
    edge_insertion: float = 10.0
    charge_incident_edges: bool = False

    def __post_init__(self):
        for name in ("vertex_deletion", "edge_deletion", "edge_insertion"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"edit cost {name} must be a finite number >= 0, got {value!r}")


@dataclass
class MatchResult:
    """An error-correcting subgraph isomorphism and its cost.

    Attributes
    ----------
    distance : float
        Total cost of the edit operations (the subgraph distance when the search completed).
    mapping : dict
        Model vertex -> input vertex for the vertices that are not deleted.
    operations : list of dict
        The edit operations with non-zero cost, each ``{"op": ..., "cost": ..., ...}``; their
        costs sum to ``distance``.
    exact : bool
        True if no edit was needed (``distance == 0``): the model is isomorphic to an induced
        subgraph of the input.
    partial : bool
        True if the search stopped at its time budget: ``distance`` is the best found, an upper
        bound of the subgraph distance, not proven minimal.
    alternatives : list of dict
        Further mappings of the same distance (only when asked for with ``max_alternatives``).
    nodes : int
        Search nodes expanded (for benchmarks).
    lower_bound : float
        A proven lower bound of the subgraph distance: ``distance`` itself when the search
        completed; when a budget ended it, the best bound the search had proven (the root
        bound, or what the finished rounds of iterative deepening excluded), so the true
        distance lies in ``[lower_bound, distance]``.
    """

    distance: float
    mapping: dict
    operations: list = field(default_factory=list)
    exact: bool = False
    partial: bool = False
    alternatives: list = field(default_factory=list)
    nodes: int = 0
    lower_bound: float = 0.0

    def to_dict(self) -> dict:
        """A JSON-ready dict ``{"distance", "lower_bound", "mapping", "operations", "exact",
        "partial"}``."""
        return {"distance": self.distance, "lower_bound": self.lower_bound,
                "mapping": {_json_key(k): v for k, v in self.mapping.items()},
                "operations": self.operations, "exact": self.exact, "partial": self.partial}


def _json_key(key):
    return key if isinstance(key, str) else str(key)


# --------------------------------------------------------------------------- labels

def _hashable(value):
    if isinstance(value, (list, tuple)):
        return tuple(_hashable(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _hashable(v)) for k, v in value.items()))
    if isinstance(value, set):
        return tuple(sorted(_hashable(v) for v in value))
    return value


def _weight(weights: Mapping[str, float] | None, name: str, default_weight: float) -> float:
    if weights is not None and name in weights:
        return float(weights[name])
    return float(default_weight)


def label_cost(l1: Mapping, l2: Mapping, weights: Mapping[str, float] | None = None,
               default_weight: float = 1.0) -> float:
    """Cost of substituting label ``l1`` by ``l2``: ``sum(w_i * d(l1_i, l2_i))`` (Sec. 4.3.1).

    ``d`` is the 0/1 distance; a component missing on one side counts as the value None.

    Examples
    --------
    >>> label_cost({"kind": "a", "color": "red"}, {"kind": "a", "color": "blue"})
    1.0
    >>> label_cost({"kind": "a", "pos": (1, 2)}, {"kind": "b", "pos": (5, 5)}, {"pos": 0, "kind": 2})
    2.0
    """
    cost = 0.0
    for name in set(l1) | set(l2):
        w = _weight(weights, name, default_weight)
        if w and _hashable(l1.get(name)) != _hashable(l2.get(name)):
            cost += w
    return cost


def label_matcher(weights: Mapping[str, float] | None = None,
                  default_weight: float = 1.0) -> Callable[[Mapping, Mapping], bool]:
    """A ``node_match``/``edge_match`` callable for networkx: labels equal in every weighted component.

    Examples
    --------
    >>> match = label_matcher({"pos": 0})
    >>> match({"kind": "a", "pos": (0, 0)}, {"kind": "a", "pos": (9, 9)})
    True
    """
    def match(l1, l2):
        return label_cost(l1, l2, weights, default_weight) == 0.0
    return match


# --------------------------------------------------------------------------- exact matching

def _matcher(big, small, weights, edge_weights, default_weight):
    cls = nx.algorithms.isomorphism.DiGraphMatcher if big.is_directed() \
        else nx.algorithms.isomorphism.GraphMatcher
    return cls(big, small, node_match=label_matcher(weights, default_weight),
               edge_match=label_matcher(edge_weights, default_weight))


def _check_kinds(g1, g2):
    if g1.is_directed() != g2.is_directed():
        raise ValueError("cannot match a directed with an undirected graph")
    if g1.is_multigraph() or g2.is_multigraph():
        raise ValueError("multigraphs are not supported")


def is_isomorphic(g1: nx.Graph, g2: nx.Graph, weights: Mapping[str, float] | None = None,
                  edge_weights: Mapping[str, float] | None = None,
                  default_weight: float = 1.0) -> bool:
    """True if a label-preserving bijection maps ``g1`` onto ``g2`` (Sec. 4.3, graph isomorphism).

    Labels are compared in the components of non-zero weight (``weights`` for vertex
    attributes, ``edge_weights`` for edge attributes, ``default_weight`` for the others).

    Examples
    --------
    >>> a = nx.DiGraph([(1, 2, {"r": "x"})]); b = nx.DiGraph([("p", "q", {"r": "x"})])
    >>> is_isomorphic(a, b), is_isomorphic(a, b.reverse())
    (True, True)
    >>> nx.set_node_attributes(a, {1: "h"}, "t"); is_isomorphic(a, b)
    False
    """
    _check_kinds(g1, g2)
    if len(g1) != len(g2) or g1.number_of_edges() != g2.number_of_edges():
        return False
    return _matcher(g1, g2, weights, edge_weights, default_weight).is_isomorphic()


def isomorphisms(g1: nx.Graph, g2: nx.Graph, weights: Mapping[str, float] | None = None,
                 edge_weights: Mapping[str, float] | None = None,
                 default_weight: float = 1.0) -> Iterator[dict]:
    """All label-preserving isomorphisms ``g1 -> g2`` as dicts (with ``g2 = g1``: the automorphisms).

    Examples
    --------
    >>> ring = nx.cycle_graph(4, create_using=nx.DiGraph)
    >>> len(list(isomorphisms(ring, ring)))
    4
    """
    _check_kinds(g1, g2)
    if len(g1) != len(g2) or g1.number_of_edges() != g2.number_of_edges():
        return iter(())
    gm = _matcher(g2, g1, weights, edge_weights, default_weight)
    return ({small: big for big, small in m.items()} for m in gm.isomorphisms_iter())


def subgraph_isomorphisms(model: nx.Graph, input: nx.Graph,
                          weights: Mapping[str, float] | None = None,
                          edge_weights: Mapping[str, float] | None = None,
                          default_weight: float = 1.0, induced: bool = True) -> Iterator[dict]:
    """Label-preserving injections of ``model`` onto an (induced) subgraph of ``input``.

    Sec. 4.3: ``f`` is a subgraph isomorphism if it is an isomorphism from the model to a
    subgraph of the input, a subgraph being *induced* (it keeps every edge among its
    vertices). With ``induced=False`` extra input edges are allowed (monomorphisms).
    Yields dicts model vertex -> input vertex.

    Examples
    --------
    >>> path = nx.path_graph(3, create_using=nx.DiGraph)
    >>> tri = nx.DiGraph([(0, 1), (1, 2), (0, 2)])
    >>> list(subgraph_isomorphisms(path, tri)), len(list(subgraph_isomorphisms(path, tri, induced=False)))
    ([], 1)
    """
    _check_kinds(model, input)
    gm = _matcher(input, model, weights, edge_weights, default_weight)
    it = gm.subgraph_isomorphisms_iter() if induced else gm.subgraph_monomorphisms_iter()
    return ({small: big for big, small in m.items()} for m in it)


def is_subgraph_isomorphic(model: nx.Graph, input: nx.Graph, **kwargs) -> bool:
    """True if ``model`` is isomorphic to an induced subgraph of ``input`` (see :func:`subgraph_isomorphisms`)."""
    return next(subgraph_isomorphisms(model, input, **kwargs), None) is not None


# --------------------------------------------------------------------------- error-correcting

class GraphLabels:
    """A graph's vertices, edges and label components as the cost tables read them, read
    once: a model database ranks many models against one input, and the input's labels
    need not be read again for each (pass the same ``GraphLabels`` to every
    :class:`MatchProblem`). The graph must not change while it is in use.

    >>> g = nx.DiGraph([(1, 2, {"r": "x"})]); nx.set_node_attributes(g, {1: "a"}, "t")
    >>> labels = GraphLabels(g)
    >>> labels.values("t"), labels.edge_keys(("r",))
    (['a', None], [('x',)])
    """

    _hidden_node: tuple = ()  # keys of node_data / edge_data that are not attributes
    _hidden_edge: tuple = ()

    def __init__(self, graph: nx.Graph):
        self._graph, self._make_graph = graph, None
        self.directed = graph.is_directed()
        self.multigraph = graph.is_multigraph()
        self.nodes = list(graph.nodes)
        self.node_data = [d for _, d in graph.nodes(data=True)]
        index = {v: i for i, v in enumerate(self.nodes)}
        edges = list(graph.edges(data=True))
        self.edge_data = [d for *_, d in edges]
        self.heads = np.array([index[u] for u, _, _ in edges], dtype=np.int64)
        self.tails = np.array([index[v] for _, v, _ in edges], dtype=np.int64)
        self.node_names = {a for d in self.node_data for a in d}
        self.edge_names = {a for d in self.edge_data for a in d}
        self._values: dict = {}
        self._keys: dict = {}

    @classmethod
    def from_node_link(cls, data, make_graph=None) -> "GraphLabels":
        """The labels of directed networkx node-link data (``nodes`` with ``id``, ``edges``
        with ``source`` and ``target``) without building the graph -- vertices in the order
        of ``nodes``, edges in the order the DiGraph built from them would give (by source
        vertex, then as listed), so the costs are those of ``GraphLabels(graph)``.
        ``make_graph()`` builds the graph when a caller needs it (a match found); a
        ``ValueError`` if the data is not such a graph.

        >>> data = {"nodes": [{"id": 1, "t": "a"}, {"id": 2}],
        ...         "edges": [{"source": 1, "target": 2, "r": "x"}]}
        >>> labels = GraphLabels.from_node_link(data)
        >>> labels.values("t"), labels.edge_keys(("r",))
        (['a', None], [('x',)])
        """
        if not data.get("directed", True) or data.get("multigraph", False):
            raise ValueError("node-link labels: directed simple graphs only")
        self = cls.__new__(cls)
        self._graph, self._make_graph = None, make_graph
        self.directed, self.multigraph = True, False
        try:
            self.nodes = [v["id"] for v in data["nodes"]]
            index = {v: i for i, v in enumerate(self.nodes)}
            edges = sorted(((index[e["source"]], index[e["target"]], e) for e in data["edges"]),
                           key=lambda t: t[0])
        except (KeyError, TypeError, AttributeError):
            raise ValueError("node-link labels: a vertex without an id, or an edge to an "
                             "unknown vertex") from None
        if len(index) != len(self.nodes):
            raise ValueError("node-link labels: repeated vertex")
        if len({(u, v) for u, v, _ in edges}) != len(edges):
            raise ValueError("node-link labels: repeated edge")
        # the node-link dicts themselves, their own keys hidden (not copied: a database
        # reads hundreds of models)
        self.node_data = data["nodes"]
        self.edge_data = [e for *_, e in edges]
        self._hidden_node, self._hidden_edge = ("id",), ("source", "target")
        self.heads = np.array([u for u, _, _ in edges], dtype=np.int64)
        self.tails = np.array([v for _, v, _ in edges], dtype=np.int64)
        self.node_names = {a for d in self.node_data for a in d}.difference(self._hidden_node)
        self.edge_names = {a for d in self.edge_data for a in d}.difference(self._hidden_edge)
        self._values, self._keys = {}, {}
        return self

    @property
    def graph(self) -> nx.Graph:
        """The graph (built on first use for :meth:`from_node_link` labels)."""
        if self._graph is None:
            if self._make_graph is None:
                raise ValueError("these labels were read without their graph")
            self._graph = self._make_graph()
        return self._graph

    def __len__(self) -> int:
        return len(self.nodes)

    def is_directed(self) -> bool:
        return self.directed

    def is_multigraph(self) -> bool:
        return self.multigraph

    def values(self, name) -> list:
        """Per vertex, its (hashable) value of attribute ``name`` (None where it has none)."""
        got = self._values.get(name)
        if got is None:
            got = self._values[name] = [None] * len(self.node_data) \
                if name in self._hidden_node else [_hashable(d.get(name)) for d in self.node_data]
        return got

    def edge_keys(self, names) -> list:
        """Per edge, the tuple of its (hashable) values of ``names``."""
        names = tuple(names)
        got = self._keys.get(names)
        if got is None:
            hidden = self._hidden_edge
            got = self._keys[names] = [tuple(None if a in hidden else _hashable(d.get(a))
                                             for a in names) for d in self.edge_data]
        return got


def _labels(graph) -> GraphLabels:
    return graph if isinstance(graph, GraphLabels) else GraphLabels(graph)


class _Problem:
    """Integer-coded cost tables of one (model, input) pair (each a :class:`GraphLabels`)."""

    def __init__(self, model: GraphLabels, input: GraphLabels, costs, weights, edge_weights,
                 default_weight):
        model, input = _labels(model), _labels(input)
        _check_kinds(model, input)
        self.directed = model.directed
        self.costs = costs
        self.mnodes = model.nodes
        self.inodes = input.nodes
        n, m = len(self.mnodes), len(self.inodes)
        self.n, self.m = n, m
        vs = _vertex_costs(model, input, weights, default_weight)
        enames = model.edge_names | input.edge_names
        self.enames = sorted((a for a in enames if _weight(edge_weights, a, default_weight)), key=str)
        am, ai, keys = _edge_codes(model, input, self.enames)
        self.L = L = len(keys) - 1
        ew = [_weight(edge_weights, a, default_weight) for a in self.enames]
        ec = _edge_costs(keys, ew, costs)
        self.ec = ec
        self.am, self.ai = am, ai
        # self-loops belong to the vertex costs
        if n and m:
            vs += ec[np.diag(am)[:, None], np.diag(ai)[None, :]]
        self.vs = vs
        np.fill_diagonal(am, 0)
        np.fill_diagonal(ai, 0)
        offdiag = [ec[a, b] for a in range(1, L + 1) for b in range(1, L + 1) if a != b]
        self.c_eff = min([costs.edge_deletion] + offdiag)
        self._pairs = None     # the search's pair tables, built when a search needs them
        self._root = None      # the search's root state, built once
        self._root_bounds: dict = {}  # its bound, with and without the assignment bound
        # deletion of a model vertex: cost of each incident edge
        self.c_inc = costs.edge_deletion if costs.charge_incident_edges else 0.0
        self.step, self.quantum = _increments(costs, vs, ec, self.c_eff)

    def pair_table(self, y):
        """The cost table of the pairs (u, v) x (x, y) by model label (below)."""
        return self._pair_tables(y)[2]

    def _pair_tables(self, y):
        """For input vertex y: cost tables of the pairs (u, v) x (x, y) by model label
        (``m * (L + 1)**2`` numbers each, built when a search first assigns a model vertex
        to y: a lower bound alone does not need them)."""
        if self._pairs is None:
            self._pairs = [None] * self.m
        got = self._pairs[y]
        if got is not None:
            return got
        ec, ai, m, L1 = self.ec, self.ai, self.m, self.L + 1
        # eout[a, x] = ec[a, ai[x, y]]  (model edge u->v of label a, input x->y)
        # ein[a, x]  = ec[a, ai[y, x]]  (model edge v->u, input y->x)
        eout = ec[:, ai[:, y]]
        ein = ec[:, ai[y, :]] if self.directed else None
        # directed: pair[a * (L + 1) + b, x] = eout[a, x] + ein[b, x] for the model labels
        # a = am[u, v], b = am[v, u]; one gather per assignment
        pair = (eout[:, None, :] + ein[None, :, :]).reshape(L1 * L1, m) if self.directed else eout
        got = self._pairs[y] = (eout, ein, pair)
        return got


def _codes(model_values, input_values):
    """Integer codes of two lists of hashable values (equal values, equal codes)."""
    codes: dict = {}
    mv = np.array([codes.setdefault(v, len(codes)) for v in model_values], dtype=np.int64)
    iv = np.array([codes.setdefault(v, len(codes)) for v in input_values], dtype=np.int64)
    return mv, iv, codes


def _vertex_costs(model: GraphLabels, input: GraphLabels, weights, default_weight):
    """vs[u, x]: the weighted label substitution cost of model vertex u onto input vertex x."""
    n, m = len(model), len(input)
    vs = np.zeros((n, m))
    if not (n and m):
        return vs
    for name in sorted(model.node_names | input.node_names, key=str):
        w = _weight(weights, name, default_weight)
        if w:
            mv, iv, _ = _codes(model.values(name), input.values(name))
            vs += w * (mv[:, None] != iv[None, :])
    return vs


def _edge_codes(model: GraphLabels, input: GraphLabels, enames):
    """Adjacency matrices of edge-label ids 1..L over the weighted components (0 = no
    edge), and the label tuple of each id (``keys[0]`` is None)."""
    mk, ik, labels = _codes(model.edge_keys(enames), input.edge_keys(enames))
    am = np.zeros((len(model), len(model)), dtype=np.int64)
    ai = np.zeros((len(input), len(input)), dtype=np.int64)
    for g, adj, k in ((model, am, mk), (input, ai, ik)):
        adj[g.heads, g.tails] = k + 1
        if not model.directed:
            adj[g.tails, g.heads] = k + 1
    keys = [None] * (len(labels) + 1)
    for key, i in labels.items():
        keys[i + 1] = key
    return am, ai, keys


def _edge_costs(keys, ew, costs):
    """ec[a, b]: the cost of model edge label a against input edge label b (0 = no edge)."""
    L = len(keys) - 1
    ec = np.zeros((L + 1, L + 1))
    ec[0, 1:] = costs.edge_insertion
    ec[1:, 0] = costs.edge_deletion
    for a in range(1, L + 1):
        for b in range(1, L + 1):
            s = sum(w for w, p, q in zip(ew, keys[a], keys[b]) if p != q)
            ec[a, b] = min(s, costs.edge_deletion + costs.edge_insertion)
    return ec


def _increments(costs, vs, ec, c_eff):
    """The smallest increment of the iterative deepening (the smallest positive cost), and
    the quantum q if every cost is a multiple of it (else 0): then so is every distance,
    and lower bounds round up to the next multiple (much stronger pruning with the thesis'
    costs)."""
    units = [c for c in (costs.vertex_deletion, costs.edge_deletion, costs.edge_insertion,
                         float(vs[vs > 0].min()) if (vs > 0).any() else 0.0, c_eff) if c > 0]
    step = min(units) if units else 1.0
    base = [costs.vertex_deletion, costs.edge_deletion, costs.edge_insertion]
    base += [float(x) for x in np.unique(vs)] + [float(x) for x in np.unique(ec)]
    for q in (1.0, 0.5, 0.25, 0.125, 0.1, 0.05, 0.01):
        if all(abs(b / q - round(b / q)) < 1e-9 for b in base):
            return step, q
    return step, 0.0


def _counts(adj, L):
    """counts[u, l] = number of edges u->* with label l (column 0 unused)."""
    n = adj.shape[0]
    flat = (np.arange(n)[:, None] * (L + 1) + adj).ravel()
    out = np.bincount(flat, minlength=n * (L + 1)).reshape(n, L + 1)
    out[:, 0] = 0
    return out


def _neighbours(adj):
    """``(ins, outs)``: per vertex ``v``, ``flatnonzero(adj[:, v])`` and
    ``flatnonzero(adj[v, :])`` (one pass over the matrix instead of one per vertex)."""
    n = adj.shape[0]
    lists = []
    for a in (adj.T, adj):
        rows, cols = np.nonzero(a)
        lists.append(np.split(cols, np.cumsum(np.bincount(rows, minlength=n))[:-1]) if n else [])
    return lists[0], lists[1]


class _State:
    """A search node.

    ``C[u, x]``: exact cost of mapping the free model vertex ``u`` to input vertex ``x`` given
    the assigned vertices (used columns hold ``_BIG``), ``Ce[u]``: of deleting ``u``. ``Cb``,
    ``Ceb``: the same plus the star bound of the edges among free vertices (maintained
    incrementally). ``MOo[u, l]``/``MOi[u, l]``: edges of label ``l`` from/to ``u`` towards free
    model vertices; ``IOoT[l, x]``/``IOiT[l, x]``: the same for input vertices towards free
    input vertices (transposed).
    """

    __slots__ = ("C", "Ce", "Cb", "Ceb", "MOo", "MOi", "IOoT", "IOiT", "rfree", "cfree")

    def copy(self, costs: bool = True):
        """A copy; without ``costs``, ``C`` and ``Cb`` are shared (the caller replaces them).
        (Spelt out: a loop over the slots took 15 % of the state updates' time.)"""
        new = _State.__new__(_State)
        new.C = self.C.copy() if costs else self.C
        new.Cb = self.Cb.copy() if costs else self.Cb
        new.Ce = self.Ce.copy()
        new.Ceb = self.Ceb.copy()
        new.rfree = self.rfree.copy()
        new.cfree = self.cfree.copy()
        new.MOo = None if self.MOo is None else self.MOo.copy()
        new.MOi = None if self.MOi is None else self.MOi.copy()
        new.IOoT = None if self.IOoT is None else self.IOoT.copy()
        new.IOiT = None if self.IOiT is None else self.IOiT.copy()
        return new


class _Search:
    """Depth-first branch and bound with iterative deepening on the lower bound.

    The star bound: an edge ``e`` among free model vertices costs, if both ends are mapped,
    at least ``c_eff`` (deleted, or matched to an edge of another label) unless it is
    matched label for label; counting per vertex how many of its edges can be matched (label
    multisets, ``sum_l min(MO[u, l], IO[x, l])``) gives at least ``mismatch(u, x)``
    such edges at ``u``; each is charged ``k_e / 2`` at each end. If deleting a vertex frees
    its edges (the thesis' definition), a deleted end refunds ``k_e / 2`` per edge, and
    ``k_e = min(c_eff, vertex_deletion / max(deg u, deg w))`` keeps a deletion at
    ``vertex_deletion / 2`` or more; if incident edges are charged, ``k_e = c_eff`` and a
    deleted end adds ``edge_deletion / 2`` per edge.
    """

    def __init__(self, p: _Problem, upper_bound, time_budget, max_alternatives, use_lsa,
                 max_nodes=None, at_least=0.0):
        self.p = p
        self.at_least = at_least
        self.max_nodes = max_nodes
        self.best = math.inf
        self.best_assign = None
        self.alternatives: list = []
        self.max_alternatives = max_alternatives
        self.deadline = None if time_budget is None else time.perf_counter() + time_budget
        self.timed_out = False
        self.complete = False
        self.proven = 0.0
        self.greedy_assign = None
        self.fallback = False
        self.nodes = 0
        self.use_lsa = use_lsa
        self.greedy = False
        self.bound = upper_bound if upper_bound is not None else math.inf
        am = p.am
        n = p.n
        self.star = bool(p.L) and p.c_eff > 0
        abool = am > 0
        # per-edge star charges k_e, per-vertex minima over out-/in-edges
        if p.costs.charge_incident_edges:
            K = np.where(abool, p.c_eff, 0.0)
        else:
            deg = abool.sum(axis=1) + (abool.sum(axis=0) if p.directed else 0)
            dmax = np.maximum(np.maximum(deg[:, None], deg[None, :]), 1)
            K = np.where(abool, np.minimum(p.c_eff, p.costs.vertex_deletion / dmax), 0.0)
        self.K = K
        self.kout = np.where(abool, K, p.c_eff).min(axis=1) if n else np.zeros(0)
        self.kin = np.where(abool, K, p.c_eff).min(axis=0) if n else np.zeros(0)
        self.half_ed = 0.5 * p.costs.edge_deletion

    def _round(self, lb):
        """``lb`` rounded up to the cost quantum (if the costs have one)."""
        q = self.p.quantum
        return q * math.ceil(lb / q - 1e-6) if q else lb

    def _prunes(self, lb):
        """True if a partial assignment with lower bound ``lb`` cannot improve the result
        (or exceeds the cap of the current iterative-deepening round)."""
        lb = self._round(lb)
        if self.greedy and self.fallback:
            return False  # the fallback dive ignores every bound
        if self.max_alternatives and self.best_assign is not None:
            if lb > self.best + _EPS:  # equal costs are kept as alternatives
                return True
        elif lb >= min(self.best, self.bound) - _EPS:
            return True
        if lb > self.cap + _EPS:
            self.next_cap = min(self.next_cap, lb)
            return True
        return False

    def root(self) -> _State:
        """The search's root node (built once per problem: it depends on the problem
        alone, and the search only reads it, every child being a copy)."""
        if self.p._root is None:
            self.p._root = self._root()
        return self.p._root

    def _root(self) -> _State:
        p = self.p
        n, m = p.n, p.m
        st = _State()
        st.C = p.vs.copy()
        st.Ce = np.full(n, float(p.costs.vertex_deletion))
        st.Cb = st.C.copy()
        st.Ceb = st.Ce.copy()
        st.rfree = np.ones(n, dtype=bool)
        st.cfree = np.ones(m, dtype=bool)
        st.MOo = st.MOi = st.IOoT = st.IOiT = None
        if self.star:
            st.MOo, IOo = _counts(p.am, p.L), _counts(p.ai, p.L)
            st.IOoT = np.ascontiguousarray(IOo.T)
            so = np.minimum(st.MOo[:, None, 1:], IOo[None, :, 1:]).sum(axis=2)
            do = st.MOo[:, 1:].sum(axis=1)
            st.Cb += 0.5 * self.kout[:, None] * (do[:, None] - so)
            deg = do
            if p.directed:
                st.MOi, IOi = _counts(p.am.T, p.L), _counts(p.ai.T, p.L)
                st.IOiT = np.ascontiguousarray(IOi.T)
                si = np.minimum(st.MOi[:, None, 1:], IOi[None, :, 1:]).sum(axis=2)
                di = st.MOi[:, 1:].sum(axis=1)
                st.Cb += 0.5 * self.kin[:, None] * (di[:, None] - si)
                deg = do + di
            if p.costs.charge_incident_edges:
                st.Ceb += self.half_ed * deg
            else:
                refund = self.K.sum(axis=1) + (self.K.sum(axis=0) if p.directed else 0)
                st.Ceb -= 0.5 * refund
        return st

    def root_bound(self, st) -> float:
        """Lower bound of the subgraph distance at the root (per-vertex minima, assignment;
        once per problem and choice of bounds: a database bounds a model, then searches it)."""
        if st is self.p._root:
            got = self.p._root_bounds.get(self.use_lsa)
            if got is None:
                got = self.p._root_bounds[self.use_lsa] = self._root_bound(st)
            return got
        return self._root_bound(st)

    def _root_bound(self, st) -> float:
        rows = np.flatnonzero(st.rfree)
        if not len(rows):
            return 0.0
        bound = 0.0
        for T, Te in ((st.Cb[rows], st.Ceb[rows]), (st.C[rows], st.Ce[rows])):
            bound = max(bound, float(np.minimum(T.min(axis=1) if T.shape[1] else np.inf, Te).sum()))
            if self.use_lsa and len(rows) > 1:
                bound = max(bound, self._lsa_bound(st, T, Te))
        return max(self._round(bound), 0.0)

    def run(self):
        # (built here: a bound alone needs neither the pair tables nor the neighbour lists)
        p = self.p
        self.pair_table = p.pair_table
        # neighbour lists: model in-/out-neighbours of v, input in-/out-neighbours of y
        self.m_in, self.m_out = _neighbours(p.am)
        self.i_in, self.i_out = _neighbours(p.ai)
        if self.star:
            self._star_tables()
        st = self.root()
        # 1. with a budget, a greedy dive first (cheapest candidate at every level, pruned
        # by the caller's bound only): an incumbent to prune with and to fall back on.
        # (Without one it does not pay: the rounds below find the optimum in about as
        # many nodes as the dive takes.)
        self.cap, self.next_cap = math.inf, math.inf
        if self.deadline is not None or self.max_nodes is not None:
            self.greedy = True
            self._dfs(st, 0.0, {})
            self.greedy = False
        # 2. iterative deepening on the bound: round k explores the nodes whose lower bound
        # is at most cap_k; a solution found within a round (with branch and bound on the
        # best so far) is optimal, since the previous round excluded every cheaper one.
        # When the incumbent is within two cost steps of the bound, rounds below it would
        # only repeat the branch and bound's work: go straight to it.
        cap = max(self.root_bound(st), self._round(self.at_least))
        self.proven = cap
        if self.best < math.inf and self.best - cap <= 2 * self.p.step + _EPS:
            cap = math.inf
        while not self.timed_out:
            if cap >= min(self.best, self.bound) - _EPS:
                cap = math.inf  # last round: plain branch and bound
            self.cap, self.next_cap = cap, math.inf
            self._dfs(st, 0.0, {})
            if self.timed_out:
                break
            if cap == math.inf or self.next_cap == math.inf or \
                    (self.best_assign is not None and self.best <= cap + _EPS):
                self.complete = True
                break
            # the round excluded every solution cheaper than next_cap
            self.proven = max(self.proven, self._round(self.next_cap))
            cap = max(self.next_cap, cap + self.p.step)
        if self.timed_out and self.best_assign is None:
            # a budget ended the search before it found anything below the caller's bound:
            # one more dive, ignoring every bound, gives a match to report (not counted)
            self.cap, self.next_cap = math.inf, math.inf
            self.greedy = self.fallback = True
            self._dfs(st, 0.0, {})
            self.greedy = self.fallback = False
        return self

    def _lsa_bound(self, st, T, Te):
        cols = np.flatnonzero(st.cfree)
        r, k = T.shape[0], len(cols)
        M = np.full((r, k + r), _BIG)
        M[:, :k] = T[:, cols]
        M[np.arange(r), k + np.arange(r)] = Te
        ri, ci = linear_sum_assignment(M)
        return float(M[ri, ci].sum())

    def _dfs(self, st, g, assign):
        self.nodes += 1
        if not self.greedy and (
                (self.max_nodes is not None and self.nodes > self.max_nodes)
                or (self.deadline is not None and time.perf_counter() > self.deadline)):
            self.timed_out = True  # a budget ended: the best found so far is the result
            return
        rows = np.flatnonzero(st.rfree)
        if len(rows) == 0:
            self._solution(g, assign)
            return
        T, Te = st.Cb[rows], st.Ceb[rows]
        rmin = np.minimum(T.min(axis=1), Te) if T.shape[1] else Te.copy()
        h = float(rmin.sum())
        if self._prunes(g + h):
            return
        # the plain bound (exact costs only, deletion at full price) is sometimes stronger:
        # when most vertices must be deleted or substituted
        C0, Ce0 = st.C[rows], st.Ce[rows]
        rmin0 = np.minimum(C0.min(axis=1), Ce0) if C0.shape[1] else Ce0
        h0 = float(rmin0.sum())
        if self._prunes(g + h0):
            return
        # the assignment bound costs a linear sum assignment: only where it may prune
        if self.use_lsa and len(rows) > 1 and \
                g + h + self.p.step > min(self.best, self.bound, self.cap):
            if self._prunes(g + self._lsa_bound(st, T, Te)):
                return
        # most constrained row: largest minimum, then fewest candidates at the minimum
        lim = rmin + _EPS
        ncand = (T <= lim[:, None]).sum(axis=1) + (Te <= lim)
        i = np.lexsort((rows, ncand, -rmin))[0]
        u = int(rows[i])
        rest = h - rmin[i]
        rest0 = h0 - rmin0[i]
        trow = np.concatenate((T[i], Te[i:i + 1]))
        m = self.p.m
        exact_row = np.concatenate((st.C[u], st.Ce[u:u + 1]))
        last = len(rows) == 1
        for j in np.argsort(trow, kind="stable"):
            if self._prunes(g + trow[j] + rest):
                break  # sorted: the remaining candidates cannot be better
            x = int(j) if j < m else -1
            inc = float(exact_row[j])
            if self._prunes(g + inc + rest0):
                continue
            assign[u] = x
            if last:  # a leaf: no child state needed
                self.nodes += 1
                self._solution(g + inc, assign)
            else:
                self._dfs(self._assign(st, u, x), g + inc, assign)
            del assign[u]
            if self.timed_out or self.greedy:
                return

    def _assign(self, st, v, y):
        p = self.p
        col_v = p.am[:, v]
        row_v = p.am[v, :]
        if y >= 0:
            idx = col_v * (p.L + 1) + row_v if p.directed else col_v
            d = self.pair_table(y).take(idx, axis=0)
            parent = st
            st = st.copy(costs=False)
            st.C = C = parent.C + d  # one pass instead of a copy and an addition
            st.Cb = Cb = parent.Cb + d
        else:
            st = st.copy()
            C, Cb = st.C, st.Cb
        st.rfree[v] = False
        if y >= 0:
            st.cfree[y] = False
            C[:, y] = _BIG
            Cb[:, y] = _BIG
            if p.c_inc:
                de = p.c_inc * ((col_v > 0).astype(float) + ((row_v > 0) if p.directed else 0))
                st.Ce += de
                st.Ceb += de
        elif p.c_inc:
            de = p.c_inc * ((col_v > 0).astype(float) + ((row_v > 0) if p.directed else 0))
            C += de[:, None]
            Cb += de[:, None]
            st.Ce += de
            st.Ceb += de
        if self.star:
            charged = p.costs.charge_incident_edges
            # the model's edges u->v (and v->w) leave the free part: per end, one matchable
            # edge of that label fewer (tables by vertex, built once per search)
            U, lu, fu, ku = self._model_tab(v, 0)
            if len(U):
                MOo = st.MOo.reshape(-1)
                dec = st.IOoT[lu] >= MOo[fu][:, None]
                Cb[U] += ku * (dec - 1.0)
                MOo[fu] -= 1
                if charged:
                    st.Ceb[U] -= self.half_ed
            if p.directed:
                W, lw, fw, kw = self._model_tab(v, 1)
                if len(W):
                    MOi = st.MOi.reshape(-1)
                    dec = st.IOiT[lw] >= MOi[fw][:, None]
                    Cb[W] += kw * (dec - 1.0)
                    MOi[fw] -= 1
                    if charged:
                        st.Ceb[W] -= self.half_ed
            if not charged:
                st.Ceb += 0.5 * (self.K[:, v] + self.K[v, :]) if p.directed \
                    else 0.5 * self.K[:, v]
            if y >= 0:
                X, lx, fx = self._input_tab(y, 0)
                if len(X):
                    IOoT = st.IOoT.reshape(-1)
                    dec = st.MOo[:, lx] >= IOoT[fx][None, :]
                    Cb[:, X] += self.kout_col * dec
                    IOoT[fx] -= 1
                if p.directed:
                    Z, lz, fz = self._input_tab(y, 1)
                    if len(Z):
                        IOiT = st.IOiT.reshape(-1)
                        dec = st.MOi[:, lz] >= IOiT[fz][None, :]
                        Cb[:, Z] += self.kin_col * dec
                        IOiT[fz] -= 1
        return st

    def _star_tables(self):
        """Tables of the star updates, filled per vertex when first needed (a proof often
        takes a few dozen nodes and touches few vertices): per model vertex v its
        in-neighbours U, the labels of u->v, their flat indices into ``MOo`` and half their
        charges as a column, and the same for out-neighbours; per input vertex y its
        in-neighbours X, the labels of x->y and their flat indices into ``IOoT``, and the
        same for out-neighbours."""
        self.kout_col = (0.5 * self.kout)[:, None]
        self.kin_col = (0.5 * self.kin)[:, None]
        self._tabs = ({}, {}, {}, {})

    def _model_tab(self, v, out):
        tab = self._tabs[out]
        got = tab.get(v)
        if got is None:
            p = self.p
            if out:
                U, lab, k = self.m_out[v], p.am[v, self.m_out[v]], self.kin
            else:
                U, lab, k = self.m_in[v], p.am[self.m_in[v], v], self.kout
            got = tab[v] = (U, lab, U * (p.L + 1) + lab, (0.5 * k[U])[:, None])
        return got

    def _input_tab(self, y, out):
        tab = self._tabs[2 + out]
        got = tab.get(y)
        if got is None:
            p = self.p
            if out:
                X, lab = self.i_out[y], p.ai[y, self.i_out[y]]
            else:
                X, lab = self.i_in[y], p.ai[self.i_in[y], y]
            got = tab[y] = (X, lab, lab * p.m + X)
        return got

    def _solution(self, g, assign):
        if self.greedy and self.greedy_assign is None:
            self.greedy_assign = (g, dict(assign))
        if g < min(self.best, self.bound) - _EPS:
            self.best = g
            self.best_assign = dict(assign)
            self.alternatives = []
        elif self.best_assign is not None and abs(g - self.best) <= _EPS \
                and len(self.alternatives) < self.max_alternatives \
                and assign != self.best_assign and assign not in self.alternatives:
            self.alternatives.append(dict(assign))


def _prefer_mapped(p: _Problem, assign: dict) -> dict:
    """Map deleted model vertices where that costs no more than deleting them (ties between
    optimal matches are broken towards keeping model vertices, e.g. deleting an edge rather
    than the vertex it ends at, Fig. 4.7)."""
    assign = dict(assign)
    for u in sorted(v for v, x in assign.items() if x < 0):
        V = np.array(sorted(v for v, x in assign.items() if x >= 0), dtype=np.int64)
        F = np.array([assign[v] for v in V], dtype=np.int64)
        cost = p.vs[u].copy()
        delete = p.costs.vertex_deletion
        if len(V):
            cost += p.ec[p.am[u, V][:, None], p.ai[:, F].T].sum(axis=0)
            if p.directed:
                cost += p.ec[p.am[V, u][:, None], p.ai[F, :]].sum(axis=0)
            edges = (p.am[u, V] > 0).sum() + ((p.am[V, u] > 0).sum() if p.directed else 0)
            delete += p.c_inc * edges
            cost[F] = math.inf
        if len(cost) and cost.min() <= delete + _EPS:
            assign[u] = int(np.argmin(cost))
    return assign


def edit_cost(model: nx.Graph, input: nx.Graph, mapping: Mapping, costs: EditCosts | None = None,
              weights: Mapping[str, float] | None = None,
              edge_weights: Mapping[str, float] | None = None,
              default_weight: float = 1.0) -> tuple[float, list]:
    """Cost and edit operations of the error-correcting subgraph isomorphism given by ``mapping``.

    ``mapping`` sends model vertices to distinct input vertices; model vertices it leaves out
    are deleted. Returns ``(distance, operations)``.

    Examples
    --------
    >>> m = nx.DiGraph([("a", "b", {"r": "v"})]); i = nx.DiGraph([(1, 2, {"r": "v"}), (2, 3)])
    >>> edit_cost(m, i, {"a": 1, "b": 2})[0], edit_cost(m, i, {"a": 1})[0]
    (0.0, 1.0)
    """
    costs = costs or EditCosts()
    _check_kinds(model, input)
    if len(set(mapping.values())) != len(mapping):
        raise ValueError("mapping is not injective")
    directed = model.is_directed()
    ops: list = []
    total = 0.0

    def add(op):
        nonlocal total
        if op["cost"] > 0:
            ops.append(op)
            total += op["cost"]

    for u, d in model.nodes(data=True):
        if u in mapping:
            x = mapping[u]
            c = label_cost(d, input.nodes[x], weights, default_weight)
            if c:
                changes = {a: [d.get(a), input.nodes[x].get(a)] for a in sorted(set(d) | set(input.nodes[x]), key=str)
                           if _weight(weights, a, default_weight)
                           and _hashable(d.get(a)) != _hashable(input.nodes[x].get(a))}
                add({"op": "substitute_vertex", "model": u, "input": x, "cost": c, "changes": changes})
        else:
            add({"op": "delete_vertex", "model": u, "cost": float(costs.vertex_deletion)})
    for u, v, d in model.edges(data=True):
        if u not in mapping or v not in mapping:
            if costs.charge_incident_edges:
                add({"op": "delete_edge", "model": [u, v], "cost": float(costs.edge_deletion)})
            continue
        x, y = mapping[u], mapping[v]
        if input.has_edge(x, y):
            c = label_cost(d, input.edges[x, y], edge_weights, default_weight)
            c = min(c, costs.edge_deletion + costs.edge_insertion)
            if c:
                add({"op": "substitute_edge", "model": [u, v], "input": [x, y], "cost": c})
        else:
            add({"op": "delete_edge", "model": [u, v], "cost": float(costs.edge_deletion)})
    inverse = {x: u for u, x in mapping.items()}
    for x, y in input.subgraph(list(inverse)).edges():
        u, v = inverse[x], inverse[y]
        if not model.has_edge(u, v):
            add({"op": "insert_edge", "model": [u, v], "input": [x, y],
                 "cost": float(costs.edge_insertion)})
    return total, ops


def error_correcting_subgraph_match(model: nx.Graph, input: nx.Graph,
                                    costs: EditCosts | None = None,
                                    weights: Mapping[str, float] | None = None,
                                    edge_weights: Mapping[str, float] | None = None,
                                    default_weight: float = 1.0,
                                    time_budget: float | None = None,
                                    upper_bound: float | None = None,
                                    max_alternatives: int = 0,
                                    use_lsa: bool = True,
                                    max_nodes: int | None = None) -> MatchResult | None:
    """Optimal error-correcting subgraph isomorphism from ``model`` to ``input`` (Sec. 4.3).

    The model is edited (vertex deletion, edge deletion, edge insertion, label substitution)
    until it is isomorphic to an induced subgraph of the input; the result is the cheapest
    such edit with its mapping. Depth-first branch and bound: the model vertex whose cheapest
    candidate is most expensive is assigned next, candidates cheapest first; the lower bound
    of a partial assignment is its exact cost plus, per remaining model vertex, its costs
    towards the assigned vertices and half a lower bound of its edges among the remaining
    ones, minimised by a linear sum assignment (admissible).

    Parameters
    ----------
    model, input : nx.Graph or nx.DiGraph
        Both directed or both undirected; vertex and edge attributes are the labels.
    costs : EditCosts, optional
        Costs of the edit operations (thesis defaults 1, 1, 10).
    weights, edge_weights : mapping, optional
        Weight of each vertex / edge attribute in a label substitution (missing: ``default_weight``).
    time_budget : float, optional
        Seconds; when exceeded, the best mapping found so far is returned with ``partial=True``.
    upper_bound : float, optional
        Only look for matches cheaper than this; returns None if the search proved there
        is none. If a budget ends the search first, the best match found is returned
        (``partial=True``, possibly not below ``upper_bound``).
    max_alternatives : int
        Also collect up to this many further mappings of the optimal distance (``alternatives``).
    use_lsa : bool
        Use the assignment bound (default); False leaves only the per-vertex minimum bound.
    max_nodes : int, optional
        Node budget (deterministic, unlike ``time_budget``): after this many search nodes,
        the best mapping found so far is returned with ``partial=True``, ``exact=False``
        and the proven ``lower_bound``. A greedy first dive (not counted against the
        budget) guarantees a mapping.

    Returns
    -------
    MatchResult or None

    Examples
    --------
    The model lacks a vertex of the input and has an edge the input does not have:

    >>> model = nx.DiGraph([("h", "b", {"r": "v"})])
    >>> input = nx.DiGraph([(1, 2, {"r": "v"}), (2, 3, {"r": "v"})])
    >>> nx.set_node_attributes(model, {"h": "head", "b": "hole"}, "t")
    >>> nx.set_node_attributes(input, {1: "head", 2: "hole", 3: "hole"}, "t")
    >>> r = error_correcting_subgraph_match(model, input)
    >>> r.distance, r.mapping, r.exact
    (0.0, {'h': 1, 'b': 2}, True)
    >>> r = error_correcting_subgraph_match(model, nx.DiGraph(input.subgraph([1, 3])))
    >>> r.distance, [op["op"] for op in r.operations]
    (1.0, ['delete_edge'])
    """
    return MatchProblem(model, input, costs, weights, edge_weights, default_weight).match(
        time_budget=time_budget, upper_bound=upper_bound, max_alternatives=max_alternatives,
        use_lsa=use_lsa, max_nodes=max_nodes)


class MatchProblem:
    """One (model, input) pair with its cost tables built once, for a lower bound of the
    subgraph distance and then, if the bound leaves it in question, the search -- as a
    model database ranks many models (:func:`subgraph_distance_lower_bound`,
    :func:`error_correcting_subgraph_match` take the same arguments).

    >>> a = nx.DiGraph([(1, 2, {"r": "x"})]); b = nx.DiGraph([(1, 2, {"r": "y"})])
    >>> prepared = MatchProblem(a, b)
    >>> prepared.lower_bound() > 0, prepared.match().distance
    (True, 1.0)
    """

    def __init__(self, model: nx.Graph, input: nx.Graph, costs: EditCosts | None = None,
                 weights: Mapping[str, float] | None = None,
                 edge_weights: Mapping[str, float] | None = None, default_weight: float = 1.0):
        model, input = _labels(model), _labels(input)
        self._graphs = (model, input)  # the graphs themselves only to report a match
        self.costs = costs or EditCosts()
        self.labels = (weights, edge_weights, default_weight)
        self.problem = _Problem(model, input, self.costs, weights, edge_weights, default_weight)
        self._bound = None
        self.nodes = 0  # search nodes spent by every ``match`` so far (a budget over calls)

    @property
    def step(self) -> float:
        """The smallest positive cost: the increment of the search's iterative deepening."""
        return self.problem.step

    @property
    def model(self) -> nx.Graph:
        return self._graphs[0].graph

    @property
    def input(self) -> nx.Graph:
        return self._graphs[1].graph

    def lower_bound(self) -> float:
        """The search's bound at its root (see :func:`subgraph_distance_lower_bound`)."""
        if self._bound is None:
            s = _Search(self.problem, None, None, 0, True)
            self._bound = s.root_bound(s.root())
        return self._bound

    def match(self, time_budget: float | None = None, upper_bound: float | None = None,
              max_alternatives: int = 0, use_lsa: bool = True,
              max_nodes: int | None = None, at_least: float = 0.0) -> MatchResult | None:
        """The optimal error-correcting subgraph isomorphism (see
        :func:`error_correcting_subgraph_match`). ``at_least``: a lower bound of the
        distance the caller has proven (an earlier search with ``upper_bound=at_least``
        found nothing): the iterative deepening starts there instead of at the root bound.

        >>> a = nx.DiGraph([(1, 2, {"r": "x"})]); b = nx.DiGraph([(1, 2, {"r": "y"})])
        >>> p = MatchProblem(a, b)
        >>> p.match(upper_bound=p.step) is None, p.match(at_least=p.step).distance
        (True, 1.0)
        """
        costs, p = self.costs, self.problem
        weights, edge_weights, default_weight = self.labels
        s = _Search(p, upper_bound, time_budget, max_alternatives, use_lsa, max_nodes,
                    at_least).run()
        self.nodes += s.nodes
        if s.best_assign is None:
            if not s.timed_out:
                return None  # proven: nothing cheaper than upper_bound
            # a budget ended the search before it found a match below upper_bound: the
            # fallback dive's match (the distance is unknown, not proven >= upper_bound)
            s.best_assign = s.greedy_assign[1] if s.greedy_assign else {}
        model, input = self.model, self.input
        best = _prefer_mapped(p, s.best_assign) if not max_alternatives else s.best_assign
        mapping = {p.mnodes[u]: p.inodes[x] for u, x in sorted(best.items()) if x >= 0}
        distance, ops = edit_cost(model, input, mapping, costs, weights, edge_weights, default_weight)
        alternatives = [{p.mnodes[u]: p.inodes[x] for u, x in sorted(a.items()) if x >= 0}
                        for a in s.alternatives]
        return MatchResult(distance=distance, mapping=mapping, operations=ops,
                           exact=distance == 0 and not s.timed_out, partial=s.timed_out,
                           alternatives=alternatives, nodes=s.nodes,
                           lower_bound=min(distance, s.proven) if s.timed_out else distance)


def subgraph_distance_lower_bound(model: nx.Graph, input: nx.Graph,
                                  costs: EditCosts | None = None,
                                  weights: Mapping[str, float] | None = None,
                                  edge_weights: Mapping[str, float] | None = None,
                                  default_weight: float = 1.0) -> float:
    """A cheap lower bound of the subgraph distance: the search's bound at its root.

    Per model vertex the cheapest of its candidates (label substitution plus half the
    star bound of its edges; or label substitution alone against the full deletion cost),
    minimised jointly by a linear sum assignment; the larger of the two. Useful to rank
    candidate models before running :func:`error_correcting_subgraph_match` on them.

    Examples
    --------
    >>> a = nx.DiGraph([(1, 2, {"r": "x"})]); b = nx.DiGraph([(1, 2, {"r": "y"})])
    >>> subgraph_distance_lower_bound(a, a), subgraph_distance_lower_bound(a, b) > 0
    (0.0, True)
    """
    return MatchProblem(model, input, costs, weights, edge_weights, default_weight).lower_bound()


def brute_force_subgraph_match(model: nx.Graph, input: nx.Graph,
                               costs: EditCosts | None = None, **label_options) -> float:
    """Subgraph distance by enumerating every partial injection (tiny graphs only; a test oracle)."""
    import itertools
    costs = costs or EditCosts()
    mnodes, inodes = list(model), list(input)
    best = math.inf
    slots = inodes + [None] * len(mnodes)
    seen = set()
    for perm in itertools.permutations(range(len(slots)), len(mnodes)):
        images = tuple(slots[k] if k < len(inodes) else None for k in perm)
        if images in seen:
            continue
        seen.add(images)
        mapping = {u: x for u, x in zip(mnodes, images) if x is not None}
        best = min(best, edit_cost(model, input, mapping, costs, **label_options)[0])
    return best
