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


def test_budget_returns_best_found_flagged():
    rng = random.Random(0)
    model = random_graph(rng, 8, p=0.3, kinds="a", colors="x", rels="r")
    inp = random_graph(rng, 11, p=0.3, kinds="a", colors="x", rels="r")
    for budget in ({"time_budget": 0.0}, {"max_nodes": 1}):
        r = error_correcting_subgraph_match(model, inp, weights={"pos": 0}, **budget)
        assert r.partial and not r.exact
        assert edit_cost(model, inp, r.mapping, weights={"pos": 0})[0] == r.distance
        # the greedy first dive always completes: better than deleting the whole model
        assert r.mapping and r.distance < len(model)
    optimum = error_correcting_subgraph_match(model, inp, weights={"pos": 0})
    full = error_correcting_subgraph_match(model, inp, weights={"pos": 0}, max_nodes=10**9)
    assert not full.partial and full.distance == optimum.distance
    # a node budget is deterministic: the nodes the search needed are enough, half are not
    enough = error_correcting_subgraph_match(model, inp, weights={"pos": 0},
                                             max_nodes=full.nodes)
    assert not enough.partial and enough.distance == full.distance
    some = error_correcting_subgraph_match(model, inp, weights={"pos": 0},
                                           max_nodes=full.nodes // 2)
    assert some.partial and some.distance >= full.distance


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


# ----------------------------------------------------------------------------- lower bound, doctests

@pytest.mark.parametrize("directed", [True, False])
def test_one_input_read_once_for_many_models(directed):
    """A database's way: the input's GraphLabels shared by many MatchProblems, each bounded
    and then searched (the root and its bound kept between the two) -- the distances of
    brute force, and of matching each pair on its own."""
    from ernest.matching import GraphLabels, MatchProblem
    rng = random.Random(11 + directed)
    inp = random_graph(rng, 5, directed=directed)
    shared = GraphLabels(inp)
    for k in range(16):
        model = random_graph(rng, rng.randint(1, 4), directed=directed)
        costs = COSTS[k % len(COSTS)]
        opts = dict(weights=WEIGHTS[k % 2], edge_weights={"rel": 1 + k % 3})
        want = brute_force_subgraph_match(model, inp, costs, **opts)
        problem = MatchProblem(GraphLabels(model), shared, costs, **opts)
        assert problem.lower_bound() <= want + 1e-6
        for use_lsa in (True, False):
            r = problem.match(use_lsa=use_lsa)
            assert r.distance == pytest.approx(want)
            assert r.mapping == error_correcting_subgraph_match(model, inp, costs, use_lsa=use_lsa,
                                                                **opts).mapping
        if want > 0:   # nothing below the distance itself: proven by the same problem again
            assert problem.match(upper_bound=want) is None


def test_labels_from_node_link_data_match_as_the_graph_does():
    """Labels read from node-link data (a model database's JSON) give the bound, distance
    and mapping of the graph built from it; the graph itself is built only for a match."""
    from ernest.matching import GraphLabels, MatchProblem
    rng = random.Random(23)
    inp = random_graph(rng, 6, directed=True)
    built = []
    for k in range(16):
        model = random_graph(rng, rng.randint(1, 5), directed=True)
        data = nx.node_link_data(model, edges="edges")
        rng.shuffle(data["edges"])  # listed in any order: read in the graph's
        opts = dict(costs=COSTS[k % len(COSTS)], weights=WEIGHTS[k % 2],
                    edge_weights={"rel": 1 + k % 3})
        labels = GraphLabels.from_node_link(data, lambda m=model: built.append(1) or m)
        assert labels.nodes == list(model.nodes)
        plain = GraphLabels(nx.node_link_graph(data, edges="edges"))  # edges in data's order
        for name in ("kind", "id", "pos"):    # "id": the node-link key is no attribute
            assert labels.values(name) == plain.values(name)
        for names in (("rel",), ("source", "rel", "target")):
            assert labels.edge_keys(names) == plain.edge_keys(names)
        assert (labels.node_names, labels.edge_names) == (plain.node_names, plain.edge_names)
        mine, theirs = MatchProblem(labels, inp, **opts), MatchProblem(model, inp, **opts)
        assert mine.lower_bound() == theirs.lower_bound()
        before = len(built)
        want = theirs.match()
        if want.distance > 0:
            assert mine.match(upper_bound=want.distance) is None and len(built) == before
        got = mine.match()
        assert (got.distance, got.mapping) == (want.distance, want.mapping)
        assert len(built) == before + 1
    with pytest.raises(ValueError):
        GraphLabels.from_node_link({"nodes": [{"id": 1}], "edges": [{"source": 1, "target": 2}]})
    with pytest.raises(ValueError):
        GraphLabels.from_node_link({"directed": False, "nodes": [], "edges": []})
    for bad in ({"nodes": [{"id": [1]}], "edges": []}, {"nodes": [{"t": 1}], "edges": []},
                {"nodes": [{"id": 1}, {"id": 1}], "edges": []}):
        with pytest.raises(ValueError):
            GraphLabels.from_node_link(bad)


def _small_cases(seed, count):
    """``count`` random (model, input, costs, brute-force distance) of up to 4 and 5 vertices."""
    rng = random.Random(seed)
    for k in range(count):
        model = random_graph(rng, rng.randint(1, 4))
        inp = random_graph(rng, rng.randint(1, 5))
        costs = COSTS[k % len(COSTS)]
        yield model, inp, costs, brute_force_subgraph_match(model, inp, costs, weights={"pos": 0})


def test_lower_bound_is_admissible():
    from ernest.matching import subgraph_distance_lower_bound
    for model, inp, costs, want in _small_cases(5, 20):
        lb = subgraph_distance_lower_bound(model, inp, costs, weights={"pos": 0})
        assert 0 <= lb <= want + 1e-6


def test_search_from_a_proven_bound_keeps_the_distance():
    """``at_least`` (a bound the caller proved) only skips rounds: every proven bound up to
    the distance gives the distance; with ``upper_bound`` just above a bound, the search
    finds a match at that bound or proves there is none (db recognize's round by round)."""
    from ernest.matching import MatchProblem
    for model, inp, costs, want in _small_cases(11, 24):
        problem = MatchProblem(model, inp, costs, weights={"pos": 0})
        b, rounds = problem.lower_bound(), 0
        while True:
            assert b <= want + 1e-9
            assert problem.match(at_least=b).distance == pytest.approx(want)
            cut = problem.match(at_least=b, max_nodes=1)  # reports what is proven, no more
            assert b - 1e-9 <= cut.lower_bound <= want + 1e-9 <= cut.distance + 2e-9
            r = problem.match(at_least=b, upper_bound=b + problem.step)
            if r is not None:
                assert r.distance == pytest.approx(want) and not r.partial
                break
            b += problem.step
            rounds += 1
        assert rounds <= want / problem.step + 1


def test_doctests():
    import doctest
    import ernest.matchconfig
    import ernest.matching
    for module in (ernest.matching, ernest.matchconfig):
        assert doctest.testmod(module).failed == 0


# ----------------------------------------------------------------------------- the thesis, the CLI

from pathlib import Path

PLANS = Path(__file__).resolve().parent.parent / "examples" / "baufix" / "plans"
WITHOUT_RING, WITH_RING = PLANS / "fig3-21-without-ring.txt", PLANS / "fig3-21-with-ring.txt"


def test_fig_4_7_ring_example_costs_one_chain_edge():
    from baufix_kb.mfg import MATCH_WEIGHTS, plan_to_graph
    from baufix_kb.plans import read_plan
    model = plan_to_graph(read_plan(WITHOUT_RING))
    inp = plan_to_graph(read_plan(WITH_RING))
    r = error_correcting_subgraph_match(model, inp, weights=MATCH_WEIGHTS)
    assert r.distance == 1 and not r.exact and not r.partial
    (op,) = r.operations
    assert op["op"] == "delete_edge" and model.edges[op["model"]]["relation"] == "CHAIN"
    u, v = op["model"]
    assert model.nodes[u]["object"] == "BOLT" and model.nodes[u]["color"] == "orange"
    assert model.nodes[v]["object"] == "BAR"
    # the reverse direction needs more: the ring must go, and the bolt-bar edge be inserted
    assert error_correcting_subgraph_match(inp, model, weights=MATCH_WEIGHTS).distance > 1


def test_cli_match(capsys, tmp_path):
    import json
    from ernest.cli import main
    from baufix_kb.mfg import graph_to_json, plan_to_graph
    from baufix_kb.plans import read_plan
    assert main(["match", str(WITHOUT_RING), str(WITH_RING), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"version", "distance", "mapping", "operations", "exact", "partial",
                        "lower_bound"}
    assert out["distance"] == 1 and out["exact"] is False and out["partial"] is False
    assert out["operations"][0]["op"] == "delete_edge"
    # graph JSON input, costs from YAML and options
    gj = tmp_path / "g.json"
    gj.write_text(json.dumps(graph_to_json(plan_to_graph(read_plan(WITH_RING)))))
    costs = tmp_path / "costs.yaml"
    costs.write_text("costs:\n  edge_deletion: 4\nweights:\n  xy: 0\n")
    assert main(["match", str(WITHOUT_RING), str(gj), "--json", "--costs", str(costs)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["distance"] == 1 and out["operations"][0]["op"] == "delete_vertex"
    assert main(["match", str(WITHOUT_RING), str(gj), "--json", "--costs", str(costs),
                 "--edge-deletion", "0.5"]) == 0
    assert json.loads(capsys.readouterr().out)["distance"] == 0.5
    for budget in ("--max-seconds", "--time-budget"):  # the old spelling still works
        assert main(["match", str(WITH_RING), str(WITH_RING), "--json", budget, "5"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["exact"] and out["distance"] == 0
    assert main(["match", str(WITHOUT_RING), str(WITH_RING)]) == 0
    assert "subgraph distance 1" in capsys.readouterr().out
    # bad input: one line naming the file, exit 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("costs: [1, 2\n")
    worse = tmp_path / "worse.yaml"
    worse.write_text("costs:\n  vertex_deletion: -1\n")
    broken = tmp_path / "broken.json"
    broken.write_text("{\"nodes\": ")
    for argv in (["match", str(WITHOUT_RING), str(WITH_RING), "--costs", str(bad)],
                 ["match", str(WITHOUT_RING), str(WITH_RING), "--costs", str(worse)],
                 ["match", str(WITHOUT_RING), str(broken)],
                 ["match", str(WITHOUT_RING), str(WITH_RING), "--weight", "xy"]):
        assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4
    assert "bad.yaml:" in err[0] and "worse.yaml" in err[1] and "broken.json:1:" in err[2]


def test_config_file_errors(tmp_path):
    from ernest.errors import InputError
    from ernest.matchconfig import config_from_mapping, load_match_config
    for data in ([1], {"cost": {}}, {"costs": {"vertex_deletion": "x"}},
                 {"costs": {"charge_incident_edges": 1}}, {"weights": {"a": -2}},
                 {"costs": {"bogus": 1}}):
        with pytest.raises(InputError):
            config_from_mapping(data, file="c.yaml")
    empty = tmp_path / "e.yaml"
    empty.write_text("")
    with pytest.raises(InputError, match="empty"):
        load_match_config(empty)
    good = tmp_path / "g.yaml"
    good.write_text("costs: {vertex_deletion: 2, charge_incident_edges: true}\n"
                    "weights: {color: 0.5}\nedge_weights: {relation: 3}\ndefault_weight: 2\n")
    c = load_match_config(good)
    assert c.costs == EditCosts(2, 1, 10, True)
    assert (c.weights, c.edge_weights, c.default_weight) == ({"color": 0.5}, {"relation": 3}, 2)


@pytest.mark.parametrize("seed", range(10))
def test_budgeted_results_bracket_the_distance(seed):
    """Cut by a node budget, a search reports a match (its true cost) and a proven lower
    bound: lower_bound <= brute-force distance <= distance, also under an upper bound."""
    rng = random.Random(100 + seed)
    model = random_graph(rng, rng.randint(2, 5), p=0.5)
    inp = random_graph(rng, rng.randint(2, 5), p=0.5)
    opts = dict(weights={"pos": 0})
    want = brute_force_subgraph_match(model, inp, **opts)
    full = error_correcting_subgraph_match(model, inp, **opts)
    assert full.distance == want and full.lower_bound == want and not full.partial
    for nodes in (1, 2, 3, max(1, full.nodes // 2)):
        for upper in (None, want + 0.5, max(want - 0.5, 0.1)):
            r = error_correcting_subgraph_match(model, inp, **opts, max_nodes=nodes,
                                                upper_bound=upper)
            if r is None:  # only when the search proved there is nothing below upper
                assert upper is not None and want >= upper
                continue
            assert edit_cost(model, inp, r.mapping, **opts)[0] == r.distance
            assert r.lower_bound <= want + 1e-9 <= r.distance + 2e-9
            if not r.partial:
                assert r.distance == want == r.lower_bound
            else:
                assert not r.exact


def test_iterative_deepening_lower_bound_grows():
    """A search cut after some rounds has proven more than the root bound."""
    from ernest.matching import subgraph_distance_lower_bound
    rng = random.Random(3)
    model = random_graph(rng, 8, p=0.35)
    inp = random_graph(rng, 9, p=0.35)
    opts = dict(weights={"pos": 0})
    full = error_correcting_subgraph_match(model, inp, **opts)
    root = subgraph_distance_lower_bound(model, inp, **opts)
    bounds = [error_correcting_subgraph_match(model, inp, **opts, max_nodes=k).lower_bound
              for k in (1, full.nodes // 4, full.nodes // 2, full.nodes - 1, full.nodes)]
    assert bounds == sorted(bounds) and bounds[0] >= root - 1e-9 and bounds[-1] == full.distance


def test_cli_match_node_budget(capsys):
    """``ernest match --max-nodes``: the budget reaches the search; a cut search is
    reported as partial with a lower bound at most its distance (JSON and text)."""
    import json
    from ernest.cli import main
    from baufix_kb.mfg import MATCH_WEIGHTS, plan_to_graph
    from baufix_kb.plans import read_plan
    full = error_correcting_subgraph_match(
        plan_to_graph(read_plan(WITH_RING)), plan_to_graph(read_plan(WITHOUT_RING)),
        weights=MATCH_WEIGHTS)
    assert full.nodes > 1 and not full.partial
    assert main(["match", str(WITH_RING), str(WITHOUT_RING), "--json", "--max-nodes", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["partial"] is True and out["exact"] is False
    assert out["lower_bound"] <= full.distance <= out["distance"]
    assert main(["match", str(WITH_RING), str(WITHOUT_RING), "--max-nodes", "1"]) == 0
    assert "best found within the budget, at least" in capsys.readouterr().out
    assert main(["match", str(WITH_RING), str(WITHOUT_RING), "--json",
                 "--max-nodes", str(10 ** 6)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert not out["partial"] and out["distance"] == out["lower_bound"] == full.distance
