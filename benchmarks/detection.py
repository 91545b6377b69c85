"""Detection benchmark: baufix assemblies found through the engine (thesis Fig. 6.5 and 5.4).

Part 1 (Fig. 6.5, success per difficulty). For every difficulty, N scenes (default 20) of
one random planar assembly each (:mod:`baufix_kb.planar`, 1..6 bolts at random) plus the
loose parts the difficulty prescribes are rendered (seeds 300000 + ...; the tests use
seeds below 1000). Two series, as in the thesis: *corrected input* -- the ground-truth
regions (``truth_to_regions``) -- and *real input* -- the regions ``segment_image`` finds.
A scene counts as a success if the mating feature graph of the ground-truth plan is
isomorphic to the graph of one detected assembly (vertices match on feature, object and
holes, and on colour where both sides know it; edges on relation; as in
``tests/test_detect.py``).

Part 2 (Fig. 5.4, time against size). For n = 1..9 bolts, 10 planar assemblies each,
rendered alone (easy, no loose parts), corrected input: the median time of ``detect`` on
the cluster holding the assembly (wall clock and process CPU time), the success rate, the
ratio t(9)/t(3) and the slope of log t against log n (the exponent of a fitted power law
t ~ n^k: polynomial, not exponential, growth). A peer operation timed in the same process
(sorting 10^5 floats) gives a machine-independent scale.

Usage::

    python benchmarks/detection.py [-n 20] [--difficulties easy,medium,hard]
                                   [--per-size 10] [--max-bolts 9] [--out benchmarks/results]
                                   [--skip-success] [--skip-timing]

prints both tables and writes ``detection.png`` (success per difficulty and series),
``detection_timing.png``, ``detection.json`` and ``detection_failures.md`` (the plans of
the failed scenes, truth against found) into ``--out``.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import time

import numpy as np

from baufix_kb.detect import detect, summarize
from baufix_kb.parsing import features
from baufix_kb.geometry import holes_of
from baufix_kb.mfg import plan_to_graph, same_assembly
from baufix_kb.planar import planar_plans, random_planar_plan
from baufix_kb.plans import parse_plan
from baufix_kb.vision import match, render_scene, segment_image, truth_to_regions
from ernest import load_kb

HERE = os.path.dirname(os.path.abspath(__file__))
SERIES = ("corrected", "real")
AIMS = {("corrected", "easy"): 1.0, ("corrected", "medium"): 1.0, ("corrected", "hard"): 0.95,
        ("real", "easy"): 0.95, ("real", "medium"): 0.95}


def isomorphic(g1, g2) -> bool:
    """Mating feature graphs equal up to colours one side does not know (test_detect.py)."""
    return same_assembly(g1, g2)


def evaluate(kb, data, truth_plan: str):
    """Detect on ``data``; (success, found plans, seconds, summary)."""
    gt = plan_to_graph(parse_plan(truth_plan))
    t0 = time.perf_counter()
    s = summarize(data, detect(kb, data))
    dt = time.perf_counter() - t0
    found = [a for c in s["clusters"] for a in c["assemblies"]]
    ok = any(isomorphic(a["_graph"], gt) for a in found)
    return ok, [a["plan"] for a in found], dt, s


def segmentation_problems(data, truth) -> list[str]:
    """What the regions get wrong about the assembly's parts (empty: nothing)."""
    asm = set(truth["assemblies"][0]["parts"])
    parts = {p["id"]: p for p in truth["parts"] if p["id"] in asm}
    by_id = {r["id"]: r for r in data["regions"]}
    m = match(data, truth)
    out, seen = [], {}
    for pid, p in parts.items():
        rid = m.get(pid)
        if rid is None:
            out.append(f"{p['name']} ({p['label']}, {100 * p['visible_fraction']:.0f}% visible) "
                       "has no region")
            continue
        r = by_id[rid]
        if r["label"] != p["label"]:
            out.append(f"{p['name']} ({p['label']}) labeled {r['label']}")
        elif p["label"] in ("BOLT", "CUBE") and r.get("color") != p["color"]:
            out.append(f"{p['name']} ({p['color']} {p['label']}) coloured {r.get('color')}")
        elif p["label"] == "BAR" and holes_of(r) != p.get("holes"):
            out.append(f"{p['name']} (bar of {p.get('holes')} holes) seen with {holes_of(r)} holes")
        if rid in seen:
            out.append(f"{p['name']} and {seen[rid]} merged into one region")
        seen[rid] = p["name"]
    clusters = {k for k, c in enumerate(data.get("clusters") or []) for rid in seen if rid in c}
    if len(clusters) > 1:
        out.append(f"the assembly's regions lie in {len(clusters)} clusters")
    return out


def chain_differences(data, truth, summary) -> list[str]:
    """Per bolt of the assembly whose chain the detection got wrong: truth against found
    (regions named after the truth parts they show)."""
    tp = {p["id"]: p for p in truth["parts"]}
    if all("truth_id" in r for r in data["regions"]):
        name = {str(r["id"]): tp[r["truth_id"]]["name"] for r in data["regions"]}
    else:
        name = {str(rid): tp[pid]["name"] for pid, rid in match(data, truth).items()
                if rid is not None}
    found = {}
    for c in summary["clusters"]:
        for inst in c["_best"].assemblies:
            for b, ch in (features(inst) or {}).get("chains", {}).items():
                found[name.get(b, f"region {b}")] = [name.get(o, f"region {o}") for o in ch]
    out = []
    for b, ch in truth["assemblies"][0]["chains"].items():
        if found.get(b) != ch:
            got = " ".join(found[b]) if b in found else "(in no found assembly)"
            out.append(f"{b}: truth {' '.join(ch)}; found {got}")
    return out


def confident(data) -> dict:
    """The regions with every label certain (confidence 1, no alternatives)."""
    out = dict(data)
    out["regions"] = [dict(r, confidence=1.0, alternatives=[]) for r in data["regions"]]
    return out


def diagnose(kb, data, truth, truth_plan, summary) -> dict:
    """Why a scene failed: segmentation problems, the search budget, and whether the same
    regions with all labels certain succeed (the detector's result depends on confidences)."""
    problems = segmentation_problems(data, truth)
    partial = any(c["partial"] for c in summary["clusters"])
    ok_confident = evaluate(kb, confident(data), truth_plan)[0]
    if problems:
        cause = "segmentation"
    elif ok_confident:
        cause = "parsing: confidence-dependent"
    elif partial:
        cause = "parsing: search budget"
    else:
        cause = "parsing"
    return {"cause": cause, "segmentation": problems, "partial": partial,
            "ok_if_confident": ok_confident, "chains": chain_differences(data, truth, summary)}


def success_part(kb, n: int, difficulties, seed0: int = 300000):
    rows, failures = {}, []
    for di, d in enumerate(difficulties):
        counts = {s: 0 for s in SERIES}
        times = {s: [] for s in SERIES}
        for k in range(n):
            seed = seed0 + 1000 * di + k
            bolts = random.Random(seed).randint(1, 6)
            text = random_planar_plan(bolts, seed)
            image, truth = render_scene([text], seed=seed, difficulty=d)
            truth_plan = truth["assemblies"][0]["plan"]
            inputs = {"corrected": lambda: truth_to_regions(truth),
                      "real": lambda: segment_image(image)}
            for series in SERIES:
                data = inputs[series]()
                ok, found, dt, s = evaluate(kb, data, truth_plan)
                counts[series] += ok
                times[series].append(dt)
                if not ok:
                    failures.append({"difficulty": d, "series": series, "seed": seed,
                                     "bolts": bolts, "truth": truth_plan, "found": found,
                                     "regions": len(data["regions"]),
                                     "truth_parts": len(truth["parts"]),
                                     "clusters": [len(c["regions"]) for c in s["clusters"]],
                                     **diagnose(kb, data, truth, truth_plan, s)})
            print(f"  {d:9s} scene {k + 1:3d}/{n}: {bolts} bolts", file=sys.stderr, end="\r")
        rows[d] = {s: {"success": counts[s] / n, "n": n,
                       "median_s": statistics.median(times[s])} for s in SERIES}
    print(" " * 60, file=sys.stderr, end="\r")
    return rows, failures


def _peer() -> float:
    x = np.random.default_rng(0).random(100_000)
    t0 = time.perf_counter()
    np.sort(x)
    return time.perf_counter() - t0


def timing_part(kb, per_size: int, max_bolts: int, seed0: int = 400000):
    rows = {}
    peers = []
    failures = []
    for n in range(1, max_bolts + 1):
        wall, cpu, ok_count, sizes, expanded, partial = [], [], 0, [], [], 0
        for j, text in enumerate(planar_plans(n, per_size, seed=seed0)):
            seed = seed0 + 100 * n + j
            image, truth = render_scene([text], seed=seed, difficulty="easy", loose=0)
            data = truth_to_regions(truth)
            parts = set(truth["assemblies"][0]["parts"])
            cluster = max(data["clusters"], key=lambda c: len(parts & set(c)))
            sub = dict(data, clusters=[cluster])
            gt = plan_to_graph(parse_plan(truth["assemblies"][0]["plan"]))
            peers.append(_peer())
            t0, c0 = time.perf_counter(), time.process_time()
            dets = detect(kb, sub)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            s = summarize(sub, dets)
            ok = any(isomorphic(a["_graph"], gt) for c in s["clusters"] for a in c["assemblies"])
            ok_count += ok
            sizes.append(len(cluster))
            expanded.append(s["clusters"][0]["search"].get("expanded", 0))
            partial += bool(s["clusters"][0]["partial"])
            if not ok:
                failures.append({"difficulty": "easy (timing, no loose parts)", "series": "corrected",
                                 "seed": seed, "bolts": n, "truth": truth["assemblies"][0]["plan"],
                                 "found": [a["plan"] for c in s["clusters"] for a in c["assemblies"]],
                                 "regions": len(data["regions"]), "truth_parts": len(truth["parts"]),
                                 "clusters": [len(c["regions"]) for c in s["clusters"]],
                                 "cause": "parsing: search budget" if s["clusters"][0]["partial"]
                                 else "parsing", "segmentation": [],
                                 "chains": chain_differences(sub, truth, s),
                                 "partial": bool(s["clusters"][0]["partial"]),
                                 "ok_if_confident": False})
            print(f"  timing {n} bolts {j + 1}/{per_size}", file=sys.stderr, end="\r")
        rows[n] = {"median_s": statistics.median(wall), "median_cpu_s": statistics.median(cpu),
                   "max_s": max(wall), "success": ok_count / per_size, "count": per_size,
                   "median_regions": statistics.median(sizes),
                   "median_expanded": statistics.median(expanded), "partial": partial / per_size}
    print(" " * 60, file=sys.stderr, end="\r")
    ns = np.array(sorted(rows), float)
    t = np.array([rows[int(k)]["median_cpu_s"] for k in ns])
    slope = float(np.polyfit(np.log(ns), np.log(t), 1)[0]) if len(ns) > 1 else float("nan")
    big = [k for k in (9, max_bolts) if k in rows]
    ratio = rows[big[0]]["median_cpu_s"] / rows[3]["median_cpu_s"] if big and 3 in rows else None
    return rows, {"exponent": slope, "ratio_t_max_over_t3": ratio, "t_max_n": big[0] if big else None,
                  "peer_sort_1e5_s": statistics.median(peers), "failures": failures}


def print_causes(failures):
    if not failures:
        return
    print("Failures by cause (see detection_failures.md)")
    counts = {}
    for f in failures:
        key = (f["difficulty"], f["series"])
        counts.setdefault(key, {}).setdefault(f["cause"], 0)
        counts[key][f["cause"]] += 1
    for (d, series), c in counts.items():
        print(f"  {d:9s} {series:9s} " + ", ".join(f"{k}: {v}" for k, v in sorted(c.items())))


def print_success(rows):
    print("Detection success (ground-truth assembly graph isomorphic to a detected one)")
    print(f"{'difficulty':10s} {'scenes':>6s} {'corrected':>10s} {'real':>8s} "
          f"{'t corr [s]':>11s} {'t real [s]':>11s}")
    for d, r in rows.items():
        marks = {}
        for s in SERIES:
            aim = AIMS.get((s, d))
            marks[s] = "" if aim is None else (" ok" if r[s]["success"] >= aim else " <aim")
        print(f"{d:10s} {r['corrected']['n']:6d} {100 * r['corrected']['success']:9.1f}%"
              f"{marks['corrected']:5s} {100 * r['real']['success']:6.1f}%{marks['real']:5s}"
              f" {r['corrected']['median_s']:8.3f} {r['real']['median_s']:11.3f}")


def print_timing(rows, fit):
    print("Detection time per cluster against the number of bolts (corrected input)")
    print(f"{'bolts':>5s} {'regions':>7s} {'median wall [s]':>15s} {'median cpu [s]':>14s} "
          f"{'max [s]':>8s} {'expanded':>8s} {'budget hit':>10s} {'success':>8s}")
    for n, r in rows.items():
        print(f"{n:5d} {r['median_regions']:7.0f} {r['median_s']:15.4f} {r['median_cpu_s']:14.4f} "
              f"{r['max_s']:8.3f} {r['median_expanded']:8.0f} {100 * r['partial']:9.0f}% "
              f"{100 * r['success']:7.0f}%")
    if fit["ratio_t_max_over_t3"] is not None:
        print(f"t({fit['t_max_n']})/t(3) = {fit['ratio_t_max_over_t3']:.2f}; "
              f"fitted exponent (slope of log t over log n) = {fit['exponent']:.2f}; "
              f"peer (sort 1e5 floats) = {1000 * fit['peer_sort_1e5_s']:.2f} ms")


def plot(rows, timing, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    if rows:
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ds = list(rows)
        x = np.arange(len(ds))
        for i, s in enumerate(SERIES):
            vals = [100 * rows[d][s]["success"] for d in ds]
            bars = ax.bar(x + (i - 0.5) * 0.38, vals, 0.38, label=f"{s} input")
            ax.bar_label(bars, fmt="%.0f", fontsize=8)
        ax.set_xticks(x, ds)
        ax.set_ylim(0, 110)
        ax.set_ylabel("scenes with the assembly found [%]")
        ax.set_title("Assembly detection (cf. thesis Fig. 6.5)")
        ax.legend(loc="lower left", fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "detection.png"))
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    if timing:
        trows, fit = timing
        fig, ax = plt.subplots(figsize=(6, 3.6))
        ns = sorted(trows)
        ax.plot(ns, [1000 * trows[n]["median_cpu_s"] for n in ns], "o-", label="median CPU time")
        ax.plot(ns, [1000 * trows[n]["median_s"] for n in ns], "s--", label="median wall time")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.set_xlabel("bolts in the assembly")
        ax.set_ylabel("detect per cluster [ms]")
        ax.set_title(f"Time against size (cf. Fig. 5.4), slope {fit['exponent']:.2f}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "detection_timing.png"))
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    return paths


def write_failures(failures, path):
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("# Detection failures (generated by benchmarks/detection.py)\n\n")
        for f in failures:
            fh.write(f"## {f['difficulty']} / {f['series']} input, seed {f['seed']}, "
                     f"{f['bolts']} bolts\n\n")
            fh.write(f"regions: {f['regions']} (truth parts {f['truth_parts']}), "
                     f"cluster sizes {f['clusters']}\n\n")
            fh.write(f"cause: **{f['cause']}**; search budget hit: {f['partial']}; "
                     f"succeeds with all labels certain: {f['ok_if_confident']}\n\n")
            for p in f["segmentation"]:
                fh.write(f"- {p}\n")
            for p in f.get("chains", []):
                fh.write(f"- chain {p}\n")
            if f["segmentation"] or f.get("chains"):
                fh.write("\n")
            fh.write(f"truth:\n\n    {f['truth']}\n\nfound:\n\n")
            for p in f["found"] or ["(nothing)"]:
                fh.write(f"    {p}\n")
            fh.write("\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", "--scenes", type=int, default=20, help="scenes per difficulty")
    ap.add_argument("--difficulties", default="easy,medium,hard",
                    help="comma-separated (easy, medium, hard, very-hard)")
    ap.add_argument("--per-size", type=int, default=10, help="assemblies per bolt count (timing)")
    ap.add_argument("--max-bolts", type=int, default=9, help="largest bolt count (timing)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--skip-success", action="store_true")
    ap.add_argument("--skip-timing", action="store_true")
    args = ap.parse_args(argv)
    if args.scenes < 1 or args.per_size < 1 or not 1 <= args.max_bolts <= 12:
        ap.error("counts must be positive and --max-bolts 1..12")
    os.makedirs(args.out, exist_ok=True)
    kb = load_kb("baufix")
    result = {}
    rows = failures = timing = None
    if not args.skip_success:
        rows, failures = success_part(kb, args.scenes, [d.strip() for d in args.difficulties.split(",")])
        print_success(rows)
        print_causes(failures)
        write_failures(failures, os.path.join(args.out, "detection_failures.md"))
        result["success"] = rows
        result["failures"] = failures
    if not args.skip_timing:
        timing = timing_part(kb, args.per_size, args.max_bolts)
        print_timing(*timing)
        result["timing"] = {str(k): v for k, v in timing[0].items()}
        result["fit"] = {k: v for k, v in timing[1].items() if k != "failures"}
        result["timing_failures"] = timing[1]["failures"]
        write_failures((failures or []) + timing[1]["failures"],
                       os.path.join(args.out, "detection_failures.md"))
    with open(os.path.join(args.out, "detection.json"), "w", encoding="utf-8") as fh:
        json.dump(result, fh, indent=1)
    for p in plot(rows, timing, args.out):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
