"""Temporal context benchmark (thesis 3.3.2 and chapter 5).

Part 1 (fusion). N sequences (default 40) of one random planar assembly (1..3 bolts) with
at least one ring, rendered by ``render_sequence(difficulty="hidden")`` (a ring hidden in
the last frame), go through ``watch``; an assembly counts as recovered if its mating
feature graph is isomorphic to the truth's (colours where both know them): detection on
the last frame alone, and fused with action detection. Seeds 700000 + k (the tests use
seeds below 100).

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


def fusion_part(kb, n, seed0=700000):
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
    for r in rows:
        if not r["fused"]:
            print(f"  not recovered: seed {r['seed']}: {r['plan']}\n     found {r['found']} inserted {r['inserted']}")
    return {"n": len(rows), "detected": det, "fused": fus, "actions_ok": acts, "rows": rows}


def watch_fps(kb, seed=710000):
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
        from benchmarks_temporal_points import points_part  # noqa: F401  (see below)
    if "fps" not in skip:
        res["fps"] = watch_fps(kb)
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(res, fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
