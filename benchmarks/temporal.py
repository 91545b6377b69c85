"""Temporal context benchmark (thesis 3.3.2 and chapter 5).

Part 1 (fusion). N sequences (default 40) of one random planar assembly (1..3 bolts) with
at least one ring, rendered by ``render_sequence(difficulty="hidden")`` (a ring hidden in
the last frame), go through ``watch``; an assembly counts as recovered if its mating
feature graph is isomorphic to the truth's (colours where both know them): detection on
the last frame alone, and fused with action detection. Seeds 970000 + k (the fusion was
developed on seeds 700000 + k and checked on 900000 + k, 950000 + k and 960000 + k; the tests
use seeds below 100).

Part 2 (point-set matching). Interest-point sets of random planar assemblies
(:func:`baufix_kb.temporal.points.points_from_truth`): pairs of the same assembly seen
differently (rotation, translation, scale, another rendering with other poses, noise, a few
points missing) and pairs of different assemblies of similar size; each cue (affine
gradient descent, Hausdorff, type count) and the 2-of-3 vote: true and false positives.

Part 3 (speed, Fig. 5.4). For 1..9 bolts: a memory hit (recognition of a stored cluster by
the memory procedure of 5.1) against a full analysis (segmentation-free: detection on the
regions) of the same scene; medians. And frames per second of ``watch`` on a 20-frame
sequence.

Usage::

    python benchmarks/temporal.py [--fusion 40] [--pairs 200] [--per-size 5] [--skip ...]
"""
from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time

import numpy as np

from baufix_kb.mfg import plan_to_graph, same_assembly
from baufix_kb.planar import random_planar_plan
from baufix_kb.plans import parse_plan
from baufix_kb.temporal.sequence import render_sequence
from baufix_kb.temporal.watch import watch
from ernest import load_kb


def plans_with_ring(count, seed0, max_bolts=3):
    rng = random.Random(seed0)
    out = []
    while len(out) < count:
        text = random_planar_plan(rng.randint(1, max_bolts), rng)
        if " RING" in text:
            out.append(text)
    return out


def fusion_part(kb, n, seed0=970000):
    rows = []
    for k, text in enumerate(plans_with_ring(n, seed0)):
        seed = seed0 + k
        seq = render_sequence([parse_plan(text)], seed=seed, difficulty="hidden")
        t0 = time.perf_counter()
        r = watch(seq.frames, kb)
        dt = time.perf_counter() - t0
        truth = plan_to_graph(parse_plan(text))
        det = fus = False
        for a in r["assemblies"]:
            det |= a.get("_detected_graph") is not None and same_assembly(a["_detected_graph"], truth)
            fus |= a.get("_fused_graph") is not None and same_assembly(a["_fused_graph"], truth)
        acts = [h["action"] for f in r["frames"] for h in f["hypotheses"]]
        rows.append({"seed": seed, "plan": text, "detected": det, "fused": fus,
                     "actions_ok": acts == [a["action"] for a in seq.truth["actions"]],
                     "frames": len(seq.frames), "seconds": dt,
                     "inserted": [i["part"] for a in r["assemblies"] if a.get("fused") for i in a["fused"]["inserted"]],
                     "found": [d["plan"] for a in r["assemblies"] for d in a["detected"]][:1]})
    det = sum(r["detected"] for r in rows) / len(rows)
    fus = sum(r["fused"] for r in rows) / len(rows)
    acts = sum(r["actions_ok"] for r in rows) / len(rows)
    print(f"fusion: {len(rows)} sequences, hidden ring in the last frame")
    print(f"  exact recovery: detection alone {det:.1%}, fused {fus:.1%} ({(fus - det) * 100:+.1f} points)")
    print(f"  action sequence exactly right: {acts:.1%}")
    fps = [r["frames"] / r["seconds"] for r in rows]
    print(f"  watch: median {statistics.median(fps):.2f} frames/s")
    sys.stdout.flush()
    for r in rows:
        if not r["fused"]:
            print(f"  not recovered: seed {r['seed']}: {r['plan']}\n     found {r['found']} inserted {r['inserted']}")
    return {"n": len(rows), "detected": det, "fused": fus, "actions_ok": acts, "rows": rows}


def watch_fps(kb, seed=910000):
    """Frames per second of watch on a 20-frame sequence (two assemblies)."""
    rng = random.Random(seed)
    for _ in range(200):
        plans = [parse_plan(random_planar_plan(rng.randint(2, 3), rng)) for _ in range(2)]
        seq = render_sequence(plans, seed=seed)
        if len(seq.frames) >= 20:
            break
    frames = seq.frames[:20] if len(seq.frames) >= 20 else seq.frames
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        watch(frames, kb)
        times.append(time.perf_counter() - t0)
    fps = len(frames) / statistics.median(times)
    print(f"watch: {len(frames)} frames (of {len(seq.frames)}), median {statistics.median(times):.2f} s, {fps:.2f} frames/s")
    return {"frames": len(frames), "seconds": statistics.median(times), "fps": fps}


# ------------------------------------------------------------------ point-set matching
def _cluster_regions(plan, seed, real):
    from baufix_kb.vision import render_scene, segment_image, truth_to_regions
    img, t = render_scene([plan], seed=seed, loose=0)
    d = segment_image(img) if real else truth_to_regions(t)
    by = {str(r["id"]): r for r in d["regions"]}
    return [by[str(i)] for i in max(d["clusters"], key=len)]


def _structure(plan):
    """The plan's mating feature graph without colours (what interest points can know)."""
    g = plan_to_graph(parse_plan(plan))
    for _n, d in g.nodes(data=True):
        d.pop("color", None)
    return g


def _view(P, rng):
    """Another view of a point set: foreshortened along a random direction (an oblique
    camera), a few points missing, pixel noise."""
    a = rng.uniform(0, np.pi)
    f = rng.uniform(0.75, 1.0)
    u = np.array([np.cos(a), np.sin(a)])
    M = np.eye(2) - (1 - f) * np.outer(u, u)
    X = np.array([p[0] for p in P]) @ M.T
    keep = list(range(len(P)))
    for _ in range(int(rng.integers(0, max(1, len(P) // 6) + 1))):
        if len(keep) > 3:
            keep.pop(int(rng.integers(len(keep))))
    return [((float(X[i, 0] + rng.normal(0, 1.0)), float(X[i, 1] + rng.normal(0, 1.0))), P[i][1])
            for i in keep]


def point_pairs(n_pairs, seed0):
    """(same pairs, different pairs): each a pair of interest-point sets."""
    import networkx as nx
    from baufix_kb.mfg import edge_match
    from baufix_kb.temporal.points import interest_points
    rng = np.random.default_rng(seed0)
    prng = random.Random(seed0)
    plans = [random_planar_plan(prng.randint(1, 7), prng) for _ in range(n_pairs)]
    first, second = [], []
    for k, p in enumerate(plans):
        first.append(interest_points(_cluster_regions(p, seed0 + 2 * k, real=False)))
        second.append(_view(interest_points(_cluster_regions(p, seed0 + 2 * k + 1, real=True)), rng))
    same = [(first[k], second[k]) for k in range(n_pairs)]
    structs = [_structure(p) for p in plans]
    nm = lambda a, b: all(a.get(k) == b.get(k) for k in ("feature", "object", "holes"))  # noqa: E731
    diff = []
    order = [(i, j) for i in range(n_pairs) for j in range(n_pairs) if i != j]
    prng.shuffle(order)
    for i, j in order:
        if len(diff) >= n_pairs:
            break
        a, b = first[i], second[j]
        if abs(len(a) - len(b)) > 0.2 * max(len(a), len(b)):
            continue                                   # similar size only
        if nx.is_isomorphic(structs[i], structs[j], node_match=nm, edge_match=edge_match):
            continue                                   # the same structure: not different
        diff.append((a, b))
    return same, diff


def _rates(votes_same, votes_diff, key):
    return (sum(v[key] for v in votes_same) / len(votes_same),
            sum(v[key] for v in votes_diff) / len(votes_diff))


def _decide(v, th):
    c = {"gradient_descent": v["E"] < th["E"], "hausdorff": v["H"] < th["H"],
         "type_count": v["share"] >= th["share"]}
    c["same"] = sum(c.values()) >= 2
    return c


def calibrate(same, diff, max_fp=0.03):
    """Thresholds of the three cues estimated from training pairs (as the thesis estimated
    its θ "from test samples"): the grid point whose 2-of-3 vote has the most true positives
    with at most ``max_fp`` false positives there."""
    from baufix_kb.temporal.points import vote
    vs = [vote(a, b) for a, b in same]
    vd = [vote(a, b) for a, b in diff]
    Es = sorted({float(np.quantile([v["E"] for v in vd], q)) for q in np.linspace(0, 0.3, 16)})
    Hs = sorted({float(np.quantile([v["H"] for v in vd], q)) for q in np.linspace(0, 0.3, 16)})
    best = None
    for e in Es:
        for h in Hs:
            for share in (0.7, 0.8, 0.9, 0.95, 1.0):
                th = {"E": e, "H": h, "share": share}
                tp = sum(_decide(v, th)["same"] for v in vs) / len(vs)
                fp = sum(_decide(v, th)["same"] for v in vd) / len(vd)
                if fp <= max_fp and (best is None or tp > best[0]):
                    best = (tp, th)
    return best[1] if best else {"E": 0.0, "H": 0.0, "share": 1.0}


def points_part(n_pairs, seed_train=810000, seed_test=820000):
    from baufix_kb.temporal.points import vote
    same, diff = point_pairs(n_pairs, seed_test)
    t0 = time.perf_counter()
    vs = [vote(a, b) for a, b in same]
    vd = [vote(a, b) for a, b in diff]
    dt = (time.perf_counter() - t0) / (len(same) + len(diff))
    sizes = [len(a) for a, _ in same]
    print(f"point-set matching: {len(same)} same / {len(diff)} different pairs (seeds {seed_test}+), "
          f"{min(sizes)}..{max(sizes)} points, median {statistics.median(sizes)}")
    out = {"same": len(same), "different": len(diff), "thesis": {}, "calibrated": {}}
    print("  thesis parameters (τmax 20, θ 0.05, ε 1e-4; Hausdorff θ 1.0; n ≥ 0.7 n0; 2 of 3):")
    for key in ("gradient_descent", "hausdorff", "type_count", "same"):
        tp, fp = _rates(vs, vd, key)
        out["thesis"][key] = {"tp": tp, "fp": fp}
        print(f"    {key:17s} TP {tp:6.1%}  FP {fp:6.1%}")
    th = calibrate(*point_pairs(n_pairs, seed_train))
    print(f"  thresholds calibrated on other pairs (seeds {seed_train}+; vote ≤ 3 % FP there): "
          f"E < {th['E']:.3g}, H < {th['H']:.3g}, n ≥ {th['share']:.3g} n0")
    cs = [_decide(v, th) for v in vs]
    cd = [_decide(v, th) for v in vd]
    for key in ("gradient_descent", "hausdorff", "type_count", "same"):
        tp, fp = _rates(cs, cd, key)
        out["calibrated"][key] = {"tp": tp, "fp": fp}
        print(f"    {key:17s} TP {tp:6.1%}  FP {fp:6.1%}")
    out["thresholds"] = th
    print(f"  {dt * 1000:.1f} ms per pair (three cues), {statistics.median(sizes)} points median")
    sys.stdout.flush()
    return out


# ------------------------------------------------------------------ speed (Fig. 5.4)
def speed_part(kb, per_size, seed0=830000):
    """Per number of bolts: a memory hit (the interest-point dimension, the cluster moved)
    against a full analysis (detection on the regions, plan, mating feature graph)."""
    from baufix_kb.detect import detect, summarize
    from baufix_kb.temporal.memory import VisualMemory
    from baufix_kb.temporal.points import interest_points, vote
    from baufix_kb.planar import planar_plans
    rows = []
    print("speed: memory hit against full analysis (corrected input), medians")
    for n in range(1, 10):
        hit_t, full_t, cl_t, pt_t, hits, dims = [], [], [], [], 0, []
        for k, plan in enumerate(planar_plans(n, per_size, seed=seed0 + n)):
            a = _cluster_regions(plan, seed0 + 100 * n + 2 * k, real=False)
            b = _cluster_regions(plan, seed0 + 100 * n + 2 * k + 1, real=False)
            data = {"regions": a, "clusters": [[r["id"] for r in a]]}
            t0 = time.perf_counter()
            s = summarize(data, detect(kb, data), kb)
            recs = [x for c in s["clusters"] for x in c["assemblies"]]
            if recs:
                plan_to_graph(recs[0]["_plan"])
            full_t.append(time.perf_counter() - t0)
            mem = VisualMemory(":memory:")
            mem.add(a, recs[0]["_plan"] if recs else None)
            t0 = time.perf_counter()
            r = mem.recognize(a, analyze=None, register=False)
            cl_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            r = mem.recognize(b, analyze=None, register=False)
            hit_t.append(time.perf_counter() - t0)
            hits += r["hit"] in ("clusters", "points")
            dims.append(r["hit"])
            Pa, Pb = interest_points(a), interest_points(b)
            t0 = time.perf_counter()
            vote(Pa, Pb)
            pt_t.append(time.perf_counter() - t0)
            mem.close()
        row = {"bolts": n, "full_ms": 1000 * statistics.median(full_t),
               "points_ms": 1000 * statistics.median(pt_t), "hit_dimensions": dims,
               "hit_ms": 1000 * statistics.median(hit_t), "cluster_hit_ms": 1000 * statistics.median(cl_t),
               "hit_rate": hits / per_size}
        row["speedup"] = row["full_ms"] / max(row["hit_ms"], 1e-9)
        rows.append(row)
        print(f"  {n} bolts: analysis {row['full_ms']:8.1f} ms, memory hit {row['hit_ms']:6.2f} ms "
              f"(cluster hit {row['cluster_hit_ms']:.2f} ms, point-set vote {row['points_ms']:.2f} ms), "
              f"{row['speedup']:6.1f}x, hits {row['hit_rate']:.0%} "
              f"({sum(d == 'points' for d in dims)} at the points)", flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fusion", type=int, default=40)
    ap.add_argument("--pairs", type=int, default=200)
    ap.add_argument("--per-size", type=int, default=5)
    ap.add_argument("--skip", default="", help="comma list of fusion,points,speed,fps")
    ap.add_argument("--out", default=None, help="write the numbers as JSON here")
    args = ap.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    kb = load_kb("baufix")
    res = {}
    if "fusion" not in skip:
        res["fusion"] = fusion_part(kb, args.fusion)
    if "points" not in skip:
        res["points"] = points_part(args.pairs)
    if "speed" not in skip:
        res["speed"] = speed_part(kb, args.per_size)
    if "fps" not in skip:
        res["fps"] = watch_fps(kb)
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(res, fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
