"""The generic matcher (ernest.matching) against brute force and networkx."""
import itertools
import random

import networkx as nx
import pytest
from hypothesis import given, settings, strategies as st

from ernest.matching import (EditCosts, brute_force_subgraph_match, edit_cost,
                             error_correcting_subgraph_match, is_isomorphic, isomorphisms,
                             is_subgraph_isomorphic, label_cost, subgraph_isomorphisms)


def random_graph(rng, n, p=0.4, directed=True, kinds="ab", colors="xy", rels="rs"):
    g = nx.DiGraph() if directed else nx.Graph()
    for i in range(n):
        g.add_node(f"v{i}", kind=rng.choice(kinds), color=rng.choice(colors),
                   pos=(rng.random(), rng.random()))
    for u, v in itertools.permutations(list(g), 2):
        if (directed or u < v) and rng.random() < p:
            g.add_edge(u, v, rel=rng.choice(rels))
    return g


COSTS = [EditCosts(), EditCosts(charge_incident_edges=True),
         EditCosts(1, 1, 0), EditCosts(2, 0.5, 3, charge_incident_edges=True)]
WEIGHTS = [{"pos": 0}, {"pos": 0, "color": 0.5, "kind": 3}]


@pytest.mark.parametrize("directed", [True, False])
@pytest.mark.parametrize("seed", range(12))
def test_against_brute_force(seed, directed):
    rng = random.Random(seed)
    model = random_graph(rng, rng.randint(1, 4), directed=directed)
    inp = random_graph(rng, rng.randint(1, 5), directed=directed)
    costs = COSTS[seed % len(COSTS)]
    weights = WEIGHTS[seed % 2]
    opts = dict(weights=weights, edge_weights={"rel": 1 + seed % 3})
    want = brute_force_subgraph_match(model, inp, costs, **opts)
    for use_lsa in (True, False):
        r = error_correcting_subgraph_match(model, inp, costs, use_lsa=use_lsa, **opts)
        assert r.distance == pytest.approx(want)
        assert not r.partial
        assert len(set(r.mapping.values())) == len(r.mapping)
        d, ops = edit_cost(model, inp, r.mapping, costs, **opts)
        assert d == pytest.approx(r.distance) == pytest.approx(sum(o["cost"] for o in ops))
        assert r.exact == (want == 0)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.integers(1, 5), st.booleans())
def test_hypothesis_brute_force(seed, n, m, charged):
    rng = random.Random(seed)
    model = random_graph(rng, n, p=0.5)
    inp = random_graph(rng, m, p=0.5)
    costs = EditCosts(charge_incident_edges=charged)
    want = brute_force_subgraph_match(model, inp, costs, weights={"pos": 0})
    r = error_correcting_subgraph_match(model, inp, costs, weights={"pos": 0})
    assert r.distance == pytest.approx(want)


def test_upper_bound_and_alternatives():
    rng = random.Random(3)
    model = random_graph(rng, 4)
    inp = random_graph(rng, 5)
    best = error_correcting_subgraph_match(model, inp, weights={"pos": 0}).distance
    assert error_correcting_subgraph_match(model, inp, weights={"pos": 0}, upper_bound=best) is None
    r = error_correcting_subgraph_match(model, inp, weights={"pos": 0}, upper_bound=best + 0.5)
    assert r.distance == best
    # a 4-cycle has 4 automorphisms, all of cost 0
    ring = nx.cycle_graph(4, create_using=nx.DiGraph)
    r = error_correcting_subgraph_match(ring, ring, max_alternatives=10)
    maps = [r.mapping] + r.alternatives
    assert r.distance == 0 and len(maps) == 4
    assert sorted(tuple(sorted(m.items())) for m in maps) == \
        sorted(tuple(sorted(m.items())) for m in isomorphisms(ring, ring))


def test_time_budget_returns_best_found_flagged():
    rng = random.Random(0)
    model = random_graph(rng, 14, p=0.3, kinds="a", colors="x", rels="r")
    inp = random_graph(rng, 20, p=0.3, kinds="a", colors="x", rels="r")
    r = error_correcting_subgraph_match(model, inp, weights={"pos": 0}, time_budget=0.0)
    assert r.partial and not r.exact
    assert edit_cost(model, inp, r.mapping, weights={"pos": 0})[0] == r.distance


def test_induced_subgraph_found_exactly():
    rng = random.Random(7)
    inp = random_graph(rng, 12, p=0.3)
    keep = ["v1", "v3", "v4", "v8", "v9", "v11"]
    model = nx.relabel_nodes(inp.subgraph(keep).copy(), {v: "m" + v for v in keep})
    r = error_correcting_subgraph_match(model, inp, weights={"pos": 0})
    assert r.exact and r.distance == 0 and r.operations == []
    assert is_subgraph_isomorphic(model, inp, weights={"pos": 0})
    for mp in itertools.islice(subgraph_isomorphisms(model, inp, weights={"pos": 0}), 5):
        assert edit_cost(model, inp, mp, weights={"pos": 0})[0] == 0
    # one model edge the input lacks: one edge deletion
    u, v = next((a, b) for a, b in itertools.permutations(model, 2) if not model.has_edge(a, b)
                and not inp.has_edge(a[1:], b[1:]))
    model.add_edge(u, v, rel="r")
    r = error_correcting_subgraph_match(model, inp, weights={"pos": 0})
    assert r.distance == 1 and len(r.operations) == 1  # delete the edge or one of its ends


def test_exact_isomorphism_and_weights():
    a = nx.DiGraph([(1, 2, {"rel": "r"}), (2, 3, {"rel": "s"})])
    b = nx.DiGraph([("z", "y", {"rel": "s"}), ("x", "z", {"rel": "r"})])
    assert is_isomorphic(a, b)
    nx.set_node_attributes(a, {1: (0, 0), 2: (1, 1), 3: (5, 5)}, "pos")
    nx.set_node_attributes(b, {"x": (9, 0), "z": (1, 8), "y": (3, 3)}, "pos")
    assert not is_isomorphic(a, b)
    assert is_isomorphic(a, b, weights={"pos": 0})
    b.edges["z", "y"]["rel"] = "r"
    assert not is_isomorphic(a, b, weights={"pos": 0})
    assert is_isomorphic(a, b, weights={"pos": 0}, edge_weights={"rel": 0})
    assert label_cost({"a": 1}, {"a": 2, "b": 3}, {"b": 0.5}) == 1.5


def test_substitution_capped_and_operations_listed():
    model = nx.DiGraph([("p", "q", {"rel": "r"})])
    inp = nx.DiGraph([(1, 2, {"rel": "s"})])
    # substituting the edge label (100) costs more than deleting the edge and inserting the
    # input's (1 + 10 = 11); deleting a vertex (1) is cheapest
    for vd, want in ((1, 1), (50, 11)):
        costs = EditCosts(vertex_deletion=vd)
        r = error_correcting_subgraph_match(model, inp, costs, edge_weights={"rel": 100})
        assert r.distance == want == brute_force_subgraph_match(model, inp, costs,
                                                                edge_weights={"rel": 100})
        assert sum(o["cost"] for o in r.operations) == want


def test_undirected_against_networkx_ged():
    # with free input vertices and edges the subgraph distance equals a networkx edit distance
    rng = random.Random(11)
    for _ in range(4):
        model = random_graph(rng, 4, directed=False, p=0.5)
        inp = random_graph(rng, 5, directed=False, p=0.5)
        costs = EditCosts(1, 1, 0, charge_incident_edges=True)
        ours = error_correcting_subgraph_match(model, inp, costs, weights={"pos": 0}).distance
        ged = nx.graph_edit_distance(
            model, inp,
            node_subst_cost=lambda a, b: label_cost(a, b, {"pos": 0}),
            node_del_cost=lambda a: 1, node_ins_cost=lambda a: 0,
            edge_subst_cost=lambda a, b: label_cost(a, b), edge_del_cost=lambda a: 1,
            edge_ins_cost=lambda a: 0)
        assert ours == pytest.approx(ged)


def test_mixed_kinds_rejected():
    with pytest.raises(ValueError):
        error_correcting_subgraph_match(nx.Graph(), nx.DiGraph())
