"""Benchmark of ernest.matching: error-correcting subgraph match and exact subgraph isomorphism.

Models of 10-60 vertices are induced subgraphs of random labelled digraphs 1.5x larger with
small distortions (a changed vertex label, an extra model edge, a changed edge label). Our
branch and bound is compared, on the same graphs in the same run, with networkx
``optimize_edit_paths`` configured for the same problem: inserting input vertices and edges
is free (they are "extraneous" input parts), model vertex/edge deletion costs 1, and the
incident edges of a deleted vertex are charged (networkx always charges them) -- i.e. our
matcher with ``EditCosts(1, 1, 0, charge_incident_edges=True)``; then both compute the same
distance. Our matcher with the thesis costs (1, 1, 10) and the exact induced subgraph
isomorphism (VF2 and our search with ``upper_bound``) are timed too.

Run: ``python benchmarks/matching.py [--sizes 10 20 40 60] [--reps 5] [--nx-timeout 2]``
"""
from __future__ import annotations

import argparse
import random
import statistics
import time

import networkx as nx

from ernest.matching import (EditCosts, error_correcting_subgraph_match, is_subgraph_isomorphic,
                             label_cost)

KINDS, SORTS, COLORS, RELS = "abc", "pqrstu", "vwxyz", ["A", "C", "0", "90", "180"]


def random_input(rng: random.Random, n: int) -> nx.DiGraph:
    """A connected random digraph: clusters joined by symmetric 'A' edges, chains, angles."""
    g = nx.DiGraph()
    for i in range(n):
        g.add_node(i, kind=rng.choice(KINDS), sort=rng.choice(SORTS), color=rng.choice(COLORS),
                   pos=(rng.random(), rng.random()))
    for i in range(1, n):
        j = rng.randrange(i)
        rel = rng.choice(RELS)
        g.add_edge(j, i, rel=rel)
        if rel == "A":
            g.add_edge(i, j, rel=rel)
    for _ in range(n // 2):
        a, b = rng.sample(range(n), 2)
        if not g.has_edge(a, b):
            g.add_edge(a, b, rel=rng.choice(RELS[1:]))
    return g


def distorted_model(rng: random.Random, g: nx.DiGraph, n: int, distort: bool = True) -> nx.DiGraph:
    """An induced, connected n-vertex subgraph of g, relabelled and (if distort) slightly distorted."""
    start = rng.randrange(len(g))
    order = [start]
    seen = {start}
    und = g.to_undirected(as_view=True)
    while len(order) < n:
        frontier = sorted({w for v in order for w in und[v]} - seen)
        w = rng.choice(frontier)
        seen.add(w)
        order.append(w)
    names = list(range(n))
    rng.shuffle(names)
    model = nx.relabel_nodes(g.subgraph(order).copy(), dict(zip(order, (f"m{k}" for k in names))))
    if not distort:
        return model
    nodes = sorted(model)
    v = rng.choice(nodes)
    model.nodes[v]["color"] = rng.choice([c for c in COLORS if c != model.nodes[v]["color"]])
    while True:
        a, b = rng.sample(nodes, 2)
        if not model.has_edge(a, b) and not model.has_edge(b, a):
            model.add_edge(a, b, rel="C")
            break
    a, b = rng.choice(sorted(model.edges()))
    model.edges[a, b]["rel"] = rng.choice([r for r in RELS if r != model.edges[a, b]["rel"]])
    return model


def _nx_distance(model, inp, timeout):
    t0 = time.perf_counter()
    best = None
    for _, _, cost in nx.optimize_edit_paths(
            model, inp,
            node_subst_cost=lambda a, b: label_cost(a, b, {"pos": 0}),
            node_del_cost=lambda a: 1.0, node_ins_cost=lambda a: 0.0,
            edge_subst_cost=lambda a, b: label_cost(a, b),
            edge_del_cost=lambda a: 1.0, edge_ins_cost=lambda a: 0.0,
            strictly_decreasing=True, timeout=timeout):
        best = cost
    return time.perf_counter() - t0, best


def run(sizes, reps, nx_timeout, seed=0):
    rng = random.Random(seed)
    rows = []
    same = EditCosts(1, 1, 0, charge_incident_edges=True)
    for n in sizes:
        t_ours, t_thesis, t_nx, t_vf2, t_iso, agree, solved, dists = [], [], [], [], [], 0, 0, []
        for _ in range(reps):
            inp = random_input(rng, int(round(1.5 * n)))
            model = distorted_model(rng, inp, n)
            t0 = time.perf_counter()
            r = error_correcting_subgraph_match(model, inp, same, weights={"pos": 0})
            t_ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            rt = error_correcting_subgraph_match(model, inp, weights={"pos": 0})
            t_thesis.append(time.perf_counter() - t0)
            dists.append(rt.distance)
            tn, dn = _nx_distance(model, inp, nx_timeout)
            t_nx.append(tn)
            if tn < nx_timeout:
                solved += 1
                # both solve the same problem: an optimal networkx run must agree with us
                assert dn is not None and abs(dn - r.distance) < 1e-9, (n, dn, r.distance)
            if dn is not None and abs(dn - r.distance) < 1e-9:
                agree += 1
            exact = distorted_model(rng, inp, n, distort=False)
            t0 = time.perf_counter()
            found = is_subgraph_isomorphic(exact, inp, weights={"pos": 0})
            t_vf2.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            ri = error_correcting_subgraph_match(exact, inp, weights={"pos": 0}, upper_bound=0.5)
            t_iso.append(time.perf_counter() - t0)
            assert found and ri is not None and ri.distance == 0
        rows.append((n, int(round(1.5 * n)), statistics.median(t_ours), statistics.median(t_nx),
                     solved, agree, reps, statistics.median(t_thesis), statistics.median(dists),
                     statistics.median(t_vf2), statistics.median(t_iso)))
    return rows


def run_db(n_models, reps, seed=0):
    """Recognition in a database of models: prefiltered ranking vs. matching every model."""
    from baufix_kb.modeldb import ModelDB
    from ernest.matchconfig import MatchConfig
    rng = random.Random(seed)
    config = MatchConfig(weights={"pos": 0})
    t_db, t_all, cut, budget = [], [], 0, 0.5
    for _ in range(reps):
        scenes = [random_input(rng, 45) for _ in range(5)]
        db = ModelDB(":memory:")
        for k in range(n_models):
            g = distorted_model(rng, scenes[k % 5], rng.randint(8, 24))
            for v in g:
                del g.nodes[v]["pos"]
            db.add(g)
        probe = nx.DiGraph(scenes[0])
        for v in probe:
            del probe.nodes[v]["pos"]
        t0 = time.perf_counter()
        ranked = db.recognize(probe, config, top=5)
        t_db.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        # the peer: every model matched on its own, without bounds (unrelated models make
        # exact matching exponential: each gets at most `budget` seconds)
        every = sorted((r.distance, r.partial) for r in
                       (error_correcting_subgraph_match(m.graph, probe, **config.options(),
                                                        time_budget=budget)
                        for m in db.models()))
        t_all.append(time.perf_counter() - t0)
        cut += sum(p for _, p in every)
        if not any(p for _, p in every[:5]):
            assert [r.distance for r in ranked] == [d for d, _ in every[:5]]
    return statistics.median(t_db), statistics.median(t_all), cut


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 20, 30, 40, 50, 60])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--nx-timeout", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--db-models", type=int, default=60,
                    help="models in the recognition benchmark (0: skip it)")
    args = ap.parse_args(argv)
    rows = run(args.sizes, args.reps, args.nx_timeout, args.seed)
    print("| model | input | ours (ms) | networkx (ms) | nx optimal | same distance | ratio "
          "| ours, thesis costs (ms) | median distance | VF2 subgraph iso (ms) | ours, iso (ms) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n, m, to, tn, solved, agree, reps, tt, d, tv, ti in rows:
        ratio = tn / to
        capped = "≥ " if solved < reps else ""
        print(f"| {n} | {m} | {to * 1e3:.1f} | {capped}{tn * 1e3:.0f} | {solved}/{reps} | "
              f"{agree}/{reps} | {capped}{ratio:.1f}x | {tt * 1e3:.1f} | {d:g} | {tv * 1e3:.2f} | "
              f"{ti * 1e3:.2f} |")
    if args.db_models:
        reps = max(1, args.reps // 4)
        td, ta, cut = run_db(args.db_models, reps, args.seed)
        print(f"\nrecognize top 5 among {args.db_models} models (8-24 vertices) for a 45-vertex "
              f"input, median of {reps}: {td * 1e3:.0f} ms with prefilter and bounds, "
              f"{ta * 1e3:.0f} ms matching every model on its own ({ta / td:.1f}x; "
              f"{cut} of {reps * args.db_models} single matches cut at 0.5 s), same top 5")


if __name__ == "__main__":
    main()
