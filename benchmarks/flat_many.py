"""Flat-renderer detection with many assemblies per image and large assemblies (issue 11, item 5).

Two kinds of scene, drawn by the flat renderer (``render_scene``, difficulty ``easy``, no loose
parts) and analysed as ``ernest analyze`` does (``detect`` + ``summarize``):

- ``multi``: eight random 3-bolt planar plans ``random_planar_plan(3, seed * 10 + j)``,
  j = 0..7, in one 640×480 image (0.9–1.2 px/mm);
- ``N`` (a number, e.g. ``12``): one random ``N``-bolt planar plan ``random_planar_plan(N, seed)``.

Two series, as in the thesis: *corrected* input (the truth regions, ``truth_to_regions``) and
*real* input (the colour segmenter, ``segment_image``). An assembly is recovered when its truth
mating feature graph is isomorphic to the graph of one detected assembly (``same_assembly``).

With ``--causes`` every assembly the real input misses gets one cause, the first that applies:

- ``segmentation: ...`` -- what the regions get wrong about the assembly's parts (a part with no
  region, a wrong label or colour, a bar with a wrong hole count, two parts merged, the parts in
  several clusters), the kinds named after the truth part (``no region: RNUT``);
- ``parse: bolt axis off`` -- the regions are right, but a bolt's line is more than 20° off the
  truth region's line (at 0.9 px/mm a bolt is a T of 30 pixels);
- ``parse: search budget`` -- the search of the cluster stopped at its budget (partial);
- ``parse: other`` -- none of these.

Usage::

    PYTHONPATH=$PWD python benchmarks/flat_many.py multi 0 40 [--causes] [--series real]
    PYTHONPATH=$PWD python benchmarks/flat_many.py 12 60 80

prints one line per seed and series, the totals and (``--causes``) the cause table. Seeds of
``benchmarks/detection_failures.md`` section 4: diagnosis 0–39, 300–339 (multi) and 60–79
(9/12 bolts); held out 200–219, 400–419 (multi), 40–55, 80–95 (9/12 bolts).
"""
from __future__ import annotations

import argparse
import os
import re
import sys
import time
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from baufix_kb import geometry as geo  # noqa: E402
from baufix_kb.detect import detect, summarize  # noqa: E402
from baufix_kb.mfg import plan_to_graph, same_assembly  # noqa: E402
from baufix_kb.planar import random_planar_plan  # noqa: E402
from baufix_kb.plans import parse_plan  # noqa: E402
from baufix_kb.vision import match, render_scene, segment_image, truth_to_regions  # noqa: E402
from ernest import load_kb  # noqa: E402
from ernest.errors import ErnestError  # noqa: E402

KB = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                  "knowledge_bases", "baufix.yaml")
AXIS_OFF_DEGREES = 20.0


def scene_plans(mode: str, seed: int) -> list[str]:
    """The plans of one probe scene."""
    if mode == "multi":
        return [random_planar_plan(3, seed * 10 + j) for j in range(8)]
    return [random_planar_plan(int(mode), seed)]


def _kind(problem: str) -> str:
    """A segmentation problem without names and numbers (a key of the cause table)."""
    if "holes) seen with" in problem:
        return "bar with a wrong hole count"
    if "merged into one region" in problem:
        return "parts merged"
    m = re.match(r"\S+ \((?:\S+ )?([A-Z]+)[^)]*\) (.*)", problem)
    if m:
        label, rest = m.groups()
        if rest.startswith("has no region"):
            return f"no region: {label}"
        if rest.startswith("labeled"):
            return f"{label} labeled {rest.split()[-1]}"
        if rest.startswith("coloured"):
            return f"{label} wrong colour"
    if "clusters" in problem:
        return "assembly in several clusters"
    return re.sub(r"\d+", "N", problem)


def _axis_error(region, truth_region) -> float:
    """Degrees between the bolt lines of a region and its truth region."""
    a, b = geo.bolt_line(region).direction, geo.bolt_line(truth_region).direction
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def failure_cause(data, truth, asm, summary) -> str:
    """The first cause that applies to a missed truth assembly ``asm`` (see the module doc)."""
    from detection import segmentation_problems  # the benchmark's own check
    one = dict(truth, assemblies=[asm])
    problems = segmentation_problems(data, one)
    if problems:
        return "segmentation: " + _kind(problems[0])
    m = match(data, truth)
    by_id = {r["id"]: r for r in data["regions"]}
    tby = {r.get("truth_id", r["id"]): r for r in truth_to_regions(truth)["regions"]}
    for pid in asm["parts"]:
        rid, t = m.get(pid), tby.get(pid)
        if rid is None or t is None or t["label"] != "BOLT" or by_id[rid]["label"] != "BOLT":
            continue
        if _axis_error(by_id[rid], t) > AXIS_OFF_DEGREES:
            return "parse: bolt axis off"
    if any(c["partial"] for c in summary["clusters"]):
        return "parse: search budget"
    return "parse: other"


def run(mode: str, seeds, series=("corrected", "real"), causes: bool = False, out=sys.stdout):
    """Probe ``seeds``; returns (totals per series as [recovered, assemblies], cause counter)."""
    kb = load_kb(KB)
    totals = {s: [0, 0] for s in series}
    cause = Counter()
    for seed in seeds:
        try:
            image, truth = render_scene(scene_plans(mode, seed), seed=seed, difficulty="easy",
                                        loose=0)
        except ErnestError as e:
            print(seed, "render failed:", e, file=out)
            continue
        gts = [plan_to_graph(parse_plan(a["plan"])) for a in truth["assemblies"]]
        for name in series:
            data = truth_to_regions(truth) if name == "corrected" else segment_image(image)
            t0 = time.perf_counter()
            s = summarize(data, detect(kb, data))
            dt = time.perf_counter() - t0
            found = [a["_graph"] for c in s["clusters"] for a in c["assemblies"]]
            hits = [any(same_assembly(f, g) for f in found) for g in gts]
            totals[name][0] += sum(hits)
            totals[name][1] += len(gts)
            line = f"{seed} {name} {sum(hits)}/{len(gts)} clusters {len(s['clusters'])} {dt:.1f}s"
            if causes and name == "real":
                why = [failure_cause(data, truth, a, s)
                       for a, ok in zip(truth["assemblies"], hits) if not ok]
                cause.update(why)
                if why:
                    line += " | " + "; ".join(why)
            print(line, file=out, flush=True)
    return totals, cause


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", help="'multi' (8 three-bolt plans per image) or a bolt count")
    ap.add_argument("first", type=int, help="first seed")
    ap.add_argument("stop", type=int, help="seed after the last")
    ap.add_argument("--series", default="corrected,real",
                    help="comma-separated: corrected, real (default both)")
    ap.add_argument("--causes", action="store_true",
                    help="give every assembly the real input misses a cause, and print the table")
    a = ap.parse_args(argv)
    if a.mode != "multi" and not a.mode.isdigit():
        ap.error("mode must be 'multi' or a bolt count")
    series = tuple(s for s in a.series.split(",") if s)
    if not series or set(series) - {"corrected", "real"}:
        ap.error("--series takes corrected and/or real")
    totals, cause = run(a.mode, range(a.first, a.stop), series, a.causes)
    for name, (ok, n) in totals.items():
        print(f"{name}: {ok}/{n} ({100 * ok / max(n, 1):.1f} %)")
    if a.causes:
        for k, v in sorted(cause.items(), key=lambda kv: (-kv[1], kv[0])):
            print(f"{v:4d}  {k}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
