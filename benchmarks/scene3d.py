"""3-D layouts of random feasible plans: how many lay out, flat and in 3-D, and how fast.

Plans come from ``ernest plan random`` (:func:`baufix_kb.generate.random_assembly`, one
generator per plan seeded ``seed0 + i``, 1..``--max-bolts`` bolts), optionally from the
planar generator. For each plan: does the flat layout take it (``ernest render`` before the
3-D fallback), does :func:`baufix_kb.vision.layout.layout_drawing` (flat, else 3-D seen
from above: ``ernest render`` now), does the 3-D layout take it (strict and with
``--tolerance``), are there interpenetrations (must be none) and what the layout cost.

    python benchmarks/scene3d.py [--plans 200] [--seed 5000] [--max-bolts 12] [--tolerance 2.5]
"""
from __future__ import annotations

import argparse
import collections
import random
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--plans", type=int, default=200)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--max-bolts", type=int, default=12)
    ap.add_argument("--tolerance", type=float, default=2.5)
    ap.add_argument("--planar", action="store_true", help="plans of the planar generator")
    args = ap.parse_args()
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.scene3d.layout3d import Layout3DError, layout_plan_3d
    from baufix_kb.scene3d.scene import interpenetrations
    from baufix_kb.vision.layout import LayoutError, layout_assembly, layout_drawing
    from baufix_kb.vision.plan_adapter import spec_from_text

    by = collections.defaultdict(lambda: collections.Counter())
    reasons = collections.Counter()
    t3, tdraw, bad = [], [], 0
    for i in range(args.plans):
        rng = random.Random(args.seed + i)
        n = rng.randint(1, args.max_bolts)
        text = (random_planar_plan(n, seed=args.seed + i) if args.planar
                else assembly_plan(random_assembly(n, rng)))
        spec = spec_from_text(text)
        c = by[n]
        c["plans"] += 1
        try:
            layout_assembly(spec)
            c["flat"] += 1
        except LayoutError:
            pass
        t = time.perf_counter()
        try:
            layout_drawing(spec)
            c["drawn"] += 1
        except LayoutError:
            pass
        tdraw.append(time.perf_counter() - t)
        t = time.perf_counter()
        try:
            parts = layout_plan_3d(spec)
            c["3d"] += 1
            bad += bool(interpenetrations(parts))
        except Layout3DError as exc:
            words = exc.message.split(": ", 1)[-1]
            reasons["two places" if "two places" in words else
                    "interpenetrate" if "interpenetrate" in words else words] += 1
        t3.append(time.perf_counter() - t)
        try:
            parts = layout_plan_3d(spec, tolerance_mm=args.tolerance)
            c["3d-tol"] += 1
            bad += bool(interpenetrations(parts, tol=args.tolerance))
        except Layout3DError:
            pass
    tot = collections.Counter()
    print(f"{'bolts':>5} {'plans':>5} {'flat':>5} {'drawn':>5} {'3d':>5} {'3d+tol':>6}")
    for n in sorted(by):
        c = by[n]
        tot.update(c)
        print(f"{n:>5} {c['plans']:>5} {c['flat']:>5} {c['drawn']:>5} {c['3d']:>5} {c['3d-tol']:>6}")
    p = tot["plans"]
    print(f"{'all':>5} {p:>5} {tot['flat']:>5} {tot['drawn']:>5} {tot['3d']:>5} {tot['3d-tol']:>6}")
    print(f"flat {tot['flat'] / p:.1%}  drawn (flat or 3-D) {tot['drawn'] / p:.1%}  "
          f"3-D {tot['3d'] / p:.1%}  3-D with {args.tolerance} mm {tot['3d-tol'] / p:.1%}")
    print("3-D refusals:", dict(reasons))
    print(f"layouts with interpenetrations: {bad}")
    print(f"3-D layout: median {statistics.median(t3) * 1e3:.0f} ms, max {max(t3):.2f} s; "
          f"layout_drawing: median {statistics.median(tdraw) * 1e3:.0f} ms, "
          f"max {max(tdraw):.2f} s")


if __name__ == "__main__":
    main()
