"""Recognition benchmark: `ernest segment` on generated scenes, per difficulty.

For every difficulty, N scenes are rendered from the thesis' example plans
(``examples/baufix/plans``: 1 plan at easy, 1-2 at medium, 2 at hard, 2-3 at very-hard,
plus the difficulty's loose parts) with seeds 100000 + ... (the tests use seeds < 1000).
Regions are matched to ground-truth parts by overlap (``baufix_kb.vision.evaluate``);
reported per difficulty, over parts at least 80 % visible: label accuracy, colour
accuracy; over assemblies: cluster completeness (all regions of the assembly in one
cluster) and correctness (complete, and no region of another assembly in it: at hard and
very-hard assemblies are placed touching on purpose, the 6.2 factor "adjacency"); also
label accuracy over all parts at least 30 % visible; the share of correctly labeled bars
with the right number of holes and of bolts with the right head-to-tip direction; and the median time of
``segment_image`` on 640x480 (wall clock and process CPU time: on a shared machine the CPU
time is the steadier one) beside the median time of a peer operation in the same process
(one ``cv2.GaussianBlur`` 5x5 of the image) as a machine-independent ratio.

Usage::

    python benchmarks/recognition.py [-n 40] [--out benchmarks/results]

prints a table and writes ``recognition.png`` (accuracy per difficulty) and
``recognition.json`` into ``--out``.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

import cv2
import numpy as np

from baufix_kb.vision import render_scene, score, segment_image, spec_from_file

HERE = os.path.dirname(os.path.abspath(__file__))
PLANS = sorted(glob.glob(os.path.join(HERE, "..", "examples", "baufix", "plans", "*.txt")))
PLANS_PER_SCENE = {"easy": (1, 1), "medium": (1, 2), "hard": (2, 2), "very-hard": (2, 3)}


def run(n: int, difficulties, seed0: int = 100000):
    specs = [spec_from_file(p) for p in PLANS]
    rows = {}
    times, peer, cpu = [], [], []
    for di, d in enumerate(difficulties):
        acc = dict(parts=0, label=0, color=0, parts30=0, label30=0, asm=0, clusters=0,
                   regions=0, truth_parts=0, complete=0, bars=0, bars_ok=0, bolts=0, bolts_ok=0)
        confusion = {}
        for k in range(n):
            seed = seed0 + 1000 * list(PLANS_PER_SCENE).index(d) + k
            rng = np.random.default_rng(seed)
            lo, hi = PLANS_PER_SCENE[d]
            chosen = [specs[i] for i in rng.choice(len(specs), int(rng.integers(lo, hi + 1)),
                                                    replace=False)]
            image, truth = render_scene(chosen, seed=seed, difficulty=d)
            t0, c0 = time.perf_counter(), time.process_time()
            regions = segment_image(image)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            t0 = time.perf_counter()
            cv2.GaussianBlur(image, (5, 5), 0)
            peer.append(time.perf_counter() - t0)
            s = score(regions, truth, 0.8)
            s30 = score(regions, truth, 0.3)
            acc["parts"] += s["parts"]
            acc["label"] += s["label_correct"]
            acc["color"] += s["color_correct"]
            acc["parts30"] += s30["parts"]
            acc["label30"] += s30["label_correct"]
            acc["asm"] += s["assemblies"]
            acc["clusters"] += s["clusters_correct"]
            acc["complete"] += s["clusters_complete"]
            acc["bars"] += s["bars"]
            acc["bars_ok"] += s["bar_holes_correct"]
            acc["bolts"] += s["bolts"]
            acc["bolts_ok"] += s["bolt_directions_correct"]
            acc["regions"] += sum(r["label"] != "SHADOW" for r in regions["regions"])
            acc["truth_parts"] += len(truth["parts"])
            for key, v in s["confusion"].items():
                confusion[key] = confusion.get(key, 0) + v
        rows[d] = {
            "scenes": n,
            "parts_80": acc["parts"],
            "label_accuracy_80": acc["label"] / max(acc["parts"], 1),
            "color_accuracy_80": acc["color"] / max(acc["parts"], 1),
            "parts_30": acc["parts30"],
            "label_accuracy_30": acc["label30"] / max(acc["parts30"], 1),
            "assemblies": acc["asm"],
            "cluster_correctness": acc["clusters"] / max(acc["asm"], 1),
            "cluster_completeness": acc["complete"] / max(acc["asm"], 1),
            "bar_holes_accuracy": acc["bars_ok"] / max(acc["bars"], 1),
            "bolt_direction_accuracy": acc["bolts_ok"] / max(acc["bolts"], 1),
            "regions_per_scene": acc["regions"] / n,
            "parts_per_scene": acc["truth_parts"] / n,
            "errors": {f"{a}->{b}": c for (a, b), c in sorted(confusion.items()) if a != b},
        }
    timing = {"segment_median_ms": 1000 * float(np.median(times)),
              "segment_cpu_median_ms": 1000 * float(np.median(cpu)),
              "peer_blur_median_ms": 1000 * float(np.median(peer)),
              "ratio": float(np.median(times) / max(np.median(peer), 1e-9))}
    return rows, timing


def table(rows, timing) -> str:
    out = ["| difficulty | scenes | parts (>=80% vis.) | label acc. | colour acc. | "
           "label acc. (>=30% vis.) | bar holes | bolt direction | assemblies | cluster complete | "
           "cluster correct | regions/scene | parts/scene |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d, r in rows.items():
        out.append(f"| {d} | {r['scenes']} | {r['parts_80']} | {100 * r['label_accuracy_80']:.1f} % | "
                   f"{100 * r['color_accuracy_80']:.1f} % | {100 * r['label_accuracy_30']:.1f} % | "
                   f"{100 * r['bar_holes_accuracy']:.1f} % | {100 * r['bolt_direction_accuracy']:.1f} % | "
                   f"{r['assemblies']} | {100 * r['cluster_completeness']:.1f} % | "
                   f"{100 * r['cluster_correctness']:.1f} % | "
                   f"{r['regions_per_scene']:.1f} | {r['parts_per_scene']:.1f} |")
    out.append("")
    out.append(f"segment_image on 640x480: median {timing['segment_median_ms']:.1f} ms wall, "
               f"{timing['segment_cpu_median_ms']:.1f} ms CPU "
               f"(peer GaussianBlur 5x5: {timing['peer_blur_median_ms']:.2f} ms, ratio {timing['ratio']:.0f})")
    for d, r in rows.items():
        if r["errors"]:
            out.append(f"{d} errors: " + ", ".join(f"{k} {v}" for k, v in r["errors"].items()))
    return "\n".join(out)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ds = list(rows)
    x = np.arange(len(ds))
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, (key, name) in enumerate([("label_accuracy_80", "label (>=80% visible)"),
                                     ("color_accuracy_80", "colour (>=80% visible)"),
                                     ("label_accuracy_30", "label (>=30% visible)"),
                                     ("cluster_completeness", "cluster complete")]):
        ax.bar(x + (i - 1.5) * 0.2, [100 * rows[d][key] for d in ds], 0.2, label=name)
    ax.set_xticks(x, ds)
    ax.set_ylim(50, 101)
    ax.set_ylabel("%")
    ax.axhline(98, color="k", lw=0.5, ls="--")
    ax.axhline(90, color="k", lw=0.5, ls=":")
    ax.set_title("ernest segment on rendered baufix scenes")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=40, help="scenes per difficulty (default 40)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--difficulties", default="easy,medium,hard,very-hard")
    args = ap.parse_args(argv)
    rows, timing = run(args.n, args.difficulties.split(","))
    print(table(rows, timing))
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "recognition.json"), "w") as fh:
        json.dump({"rows": rows, "timing": timing}, fh, indent=1)
    plot(rows, os.path.join(args.out, "recognition.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
