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

Issue 12 sections (``--issue12``; the earlier table is skipped with ``--sizes``
left empty, ``--sizes``):

- ``db recognize`` with the thesis costs, top 10, for baufix mating feature graphs (random
  assemblies of 3-10 bolts) in databases of 10, 100 and 1000 models (``--db-sizes``); the
  probes are a model of the database (identical), a fresh 6-bolt and a fresh 10-bolt
  assembly (the 10-bolt probes have about 45 vertices). Each ranking with the default node
  budget is compared with one under ``--check-nodes`` (20x) per model: where every
  distance of both is proven the rankings must be equal ("same").
- matching 160 -> 240 vertices with the thesis costs, against the previous implementation
  of ``ernest/matching.py`` (``--previous REV``, loaded from git into this process).
"""
from __future__ import annotations

import argparse
import os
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


def baufix_graph(bolts: int, seed: int):
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    from baufix_kb.mfg import plan_to_graph
    from baufix_kb.plans import parse_plan
    return plan_to_graph(parse_plan(assembly_plan(random_assembly(bolts, seed=seed))))


def run_recognition(db_sizes, reps, check_nodes, seed=0):
    """Seconds of ``ModelDB.recognize`` (thesis costs, top 10, default node budget) per
    database size and probe kind: the first call on a freshly opened database (it reads
    every model) and the median of ``reps`` calls after it (the models read are kept until
    the database changes); agreement with a 20x budget where both are proven."""
    import tempfile
    from baufix_kb.modeldb import DEFAULT_MAX_NODES, ModelDB, default_config
    config = default_config()
    graphs = [baufix_graph(3 + k % 8, seed * 100000 + 1000 + k) for k in range(max(db_sizes))]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in db_sizes:
            path = os.path.join(tmp, f"models-{size}.sqlite")
            with ModelDB(path) as db:
                for g in graphs[:size]:
                    db.add(g)
            probes = {"identical": graphs[min(7, size - 1)],
                      "fresh 6 bolts": baufix_graph(6, seed * 100000 + 99),
                      "fresh 10 bolts": baufix_graph(10, seed * 100000 + 98)}
            for kind, probe in probes.items():
                with ModelDB(path) as db:
                    t0 = time.perf_counter()
                    ranked = db.recognize(probe, config, top=10, max_nodes=DEFAULT_MAX_NODES)
                    cold = time.perf_counter() - t0
                    times = []
                    for _ in range(reps):
                        t0 = time.perf_counter()
                        again = db.recognize(probe, config, top=10, max_nodes=DEFAULT_MAX_NODES)
                        times.append(time.perf_counter() - t0)
                        assert [(r.id, r.distance) for r in again] == [(r.id, r.distance) for r in ranked]
                    proven = sum(r.exact for r in ranked)
                    same = "-"
                    t_check = float("nan")
                    if check_nodes:
                        t0 = time.perf_counter()
                        check = db.recognize(probe, config, top=10, max_nodes=check_nodes)
                        t_check = time.perf_counter() - t0
                        equal = [(r.distance, r.relation) for r in ranked] == \
                            [(r.distance, r.relation) for r in check]
                        if all(r.exact for r in ranked) and all(r.exact for r in check):
                            same = "yes" if equal else "NO"
                        else:
                            same = (f"{'equal' if equal else 'differs'}, "
                                    f"{sum(r.exact for r in check)}/10 proven at {check_nodes}: "
                                    + " ".join(f"{r.distance:g}" for r in check))
                rows.append((size, kind, len(probe), cold, statistics.median(times), proven,
                             len(ranked), same, t_check, [r.distance for r in ranked]))
    return rows


def _previous_matching(rev: str):
    """``ernest/matching.py`` at git revision ``rev``, as a module of this process."""
    from previous import module_at
    return module_at(rev, "ernest/matching.py", "matching_previous")


def run_large(reps, previous, seed=0, n=160, m=240):
    """Thesis costs, 160 -> 240 vertices: ours against the previous implementation."""
    rng = random.Random(seed)
    prev = _previous_matching(previous) if previous else None
    t_new, t_old, same, nodes = [], [], 0, []
    for _ in range(reps):
        inp = random_input(rng, m)
        model = distorted_model(rng, inp, n)
        t0 = time.perf_counter()
        r = error_correcting_subgraph_match(model, inp, weights={"pos": 0})
        t_new.append(time.perf_counter() - t0)
        nodes.append(r.nodes)
        if prev is not None:
            t0 = time.perf_counter()
            q = prev.error_correcting_subgraph_match(model, inp, weights={"pos": 0})
            t_old.append(time.perf_counter() - t0)
            same += abs(q.distance - r.distance) < 1e-9
    return (statistics.median(t_new), statistics.median(t_old) if t_old else float("nan"),
            same, reps, statistics.median(nodes), max(t_new))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 20, 30, 40, 50, 60])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--nx-timeout", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--db-models", type=int, default=60,
                    help="models in the recognition benchmark (0: skip it)")
    ap.add_argument("--issue12", action="store_true",
                    help="also the recognition (10/100/1000 models) and 160->240 sections")
    ap.add_argument("--db-sizes", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--check-nodes", type=int, default=4000,
                    help="node budget of the comparison ranking (0: none)")
    ap.add_argument("--previous", default="18619b1",
                    help="git revision of the previous ernest/matching.py ('' to skip)")
    ap.add_argument("--large-reps", type=int, default=5)
    args = ap.parse_args(argv)
    if args.issue12:
        print("| models | probe | vertices | first call (ms) | later calls (ms) | proven | returned | same as 20x budget | 20x budget (ms) | distances |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for size, kind, nv, cold, t, proven, k, same, tc, ds in run_recognition(
                args.db_sizes, max(1, args.reps), args.check_nodes, args.seed):
            print(f"| {size} | {kind} | {nv} | {cold * 1e3:.0f} | {t * 1e3:.0f} | {proven}/{k} | {k} | "
                  f"{same} | {tc * 1e3:.0f} | {' '.join(f'{d:g}' for d in ds)} |")
        tn, to, same, reps, nodes, worst = run_large(args.large_reps, args.previous, args.seed)
        print(f"\n160 -> 240 vertices, thesis costs, median of {reps}: {tn * 1e3:.0f} ms "
              f"(max {worst * 1e3:.0f} ms, median {nodes:.0f} nodes); previous "
              f"({args.previous}) {to * 1e3:.0f} ms, ratio {to / tn:.2f}x, same distance "
              f"{same}/{reps}")
        if not args.sizes:
            return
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
