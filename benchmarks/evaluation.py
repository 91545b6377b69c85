"""Accuracy by difficulty (thesis Fig. 6.5, issue 14) and the time to compute D.

Part 1: ``-n`` flat test scenes (seeds 500000 + k, the presets easy, medium, hard, very-hard
in turn; one or two random planar assemblies of 1-6 bolts each plus the preset's loose
parts), both series (corrected and real input), the shipped classifier
``baufix_kb/difficulty.yaml`` (fitted on seeds 700000-700059; the expected sizes come from
seeds 910000-910059). Prints the table of accuracy by D rounded to 0.1, the distribution of
D, and writes ``evaluation.csv``/``.json``/``.png``/``.svg`` into ``--out``.

Part 2: the time to compute D of a cluster -- features and classification
(:func:`baufix_kb.difficulty.difficulty_record`) and classification alone -- over the
clusters of ``--timing-scenes`` test scenes (both inputs), each timed ``--repeat`` times:
the median per cluster.

Usage::

    python benchmarks/evaluation.py [-n 130] [--jobs 2] [--out benchmarks/results]
                                    [--timing-scenes 20] [--repeat 20] [--skip-accuracy]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

from baufix_kb import evaluation as ev
from baufix_kb.difficulty import classifier, cluster_features, difficulty_record, image_scale

HERE = os.path.dirname(os.path.abspath(__file__))


def accuracy(n: int, jobs: int, out: str) -> dict:
    specs = ev.generated_specs(n, ev.TEST_SEED)
    done = [0]

    def tick():
        done[0] += 1
        print(f"  scene {done[0]}/{n}", file=sys.stderr, end="\r")
    t0 = time.perf_counter()
    tasks = ev.evaluate_specs(specs, ev.SERIES, None, jobs=jobs, progress=tick)
    wall = time.perf_counter() - t0
    print(" " * 40, file=sys.stderr, end="\r")
    tasks, errors = ev.split_errors(tasks)
    for e in errors:
        print(f"internal error (not counted): {e['scene']} {e['series']}: {e['error']}")
    rows = ev.accuracy_table(tasks)
    meta = {"scenes": n, "seeds": [ev.TEST_SEED, ev.TEST_SEED + n - 1], "jobs": jobs, "wall_s": round(wall, 1),
            "errors": errors}
    ev.write_table(rows, os.path.join(out, "evaluation.csv"), os.path.join(out, "evaluation.json"), meta, tasks)
    ev.plot_accuracy(rows, [os.path.join(out, "evaluation.png"), os.path.join(out, "evaluation.svg")],
                     title=f"Accuracy by difficulty, {n} flat test scenes (cf. thesis Fig. 6.5)")
    print(f"Accuracy by difficulty ({n} scenes, {wall:.0f} s with {jobs} jobs)")
    print(ev.format_table(rows))
    for s in ev.SERIES:
        sel = [t for t in tasks if t["series"] == s]
        D = np.array([t["difficulty"]["D"] for t in sel])
        ok = sum(t["success"] for t in sel)
        low = [t for t in sel if ev.rounded(t["difficulty"]["D"]) <= 0.5]
        high = [t for t in sel if ev.rounded(t["difficulty"]["D"]) > 0.5]
        print(f"{s:9s}: {len(sel)} clusters, {100 * ok / max(1, len(sel)):.1f} % overall; "
              f"D <= 0.5: {100 * sum(t['success'] for t in low) / max(1, len(low)):.1f} % of {len(low)}, "
              f"D > 0.5: {100 * sum(t['success'] for t in high) / max(1, len(high)):.1f} % of {len(high)}; "
              f"D from {D.min():.2f} to {D.max():.2f}, quartiles {np.percentile(D, 25):.2f} "
              f"{np.percentile(D, 50):.2f} {np.percentile(D, 75):.2f}")
    return {"table": rows, "meta": meta}


def timing(scenes: int, repeat: int) -> dict:
    clf = classifier()
    inputs = []
    for spec in ev.generated_specs(scenes, ev.TEST_SEED):
        scene = ev.make_scene(spec)
        inputs += [ev.corrected_input(scene), ev.real_input(scene)]
    full, only = [], []
    for data in inputs:
        for c in data["clusters"]:
            ts = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                difficulty_record(data, c, clf)
                ts.append(time.perf_counter() - t0)
            full.append(statistics.median(ts))
            x = cluster_features(data, c, image_scale(data))
            ts = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                clf.classify(x)
                ts.append(time.perf_counter() - t0)
            only.append(statistics.median(ts))
    res = {"clusters": len(full), "median_ms": 1000 * statistics.median(full), "max_ms": 1000 * max(full),
           "classify_median_ms": 1000 * statistics.median(only)}
    print(f"Time to compute D over {res['clusters']} clusters: median {res['median_ms']:.3f} ms "
          f"(max {res['max_ms']:.3f} ms; classification alone {res['classify_median_ms']:.3f} ms)")
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", "--scenes", type=int, default=130)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--timing-scenes", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--skip-accuracy", action="store_true")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    result = {}
    if not args.skip_accuracy:
        result["accuracy"] = accuracy(args.scenes, args.jobs, args.out)
    result["timing"] = timing(args.timing_scenes, args.repeat)
    with open(os.path.join(args.out, "evaluation_summary.json"), "w", encoding="utf-8") as fh:
        json.dump(result, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
