"""The expected unoccluded sizes s̄ of thesis 6.2 (``baufix_kb.difficulty.EXPECTED_MM2``).

Renders 60 training scenes of the flat renderer (seeds 910000-910059, one random planar
assembly of 1-6 bolts each, the four difficulty presets in turn; the evaluation's test seeds
are elsewhere) and prints per kind (a bar by its holes) the median of ``own_area / scale²``:
the area in mm² at 1 px/mm that a part shows of itself when nothing of another object covers
it (``docs/formats.md``: ``own_area``; an assembled bolt's shaft is hidden by its own mates).

    python tools/expected_sizes.py [--scenes 60]
"""
from __future__ import annotations

import argparse
import random
import statistics
import sys

from baufix_kb.planar import random_planar_plan
from baufix_kb.vision import render_scene

SEED0 = 910000
PRESETS = ("easy", "medium", "hard", "very-hard")


def expected_sizes(scenes: int = 60) -> dict:
    areas: dict[str, list[float]] = {}
    for k in range(scenes):
        seed = SEED0 + k
        plan = random_planar_plan(random.Random(seed).randint(1, 6), seed)
        _, truth = render_scene([plan], seed=seed, difficulty=PRESETS[k % len(PRESETS)])
        s = float(truth["scale"])
        for p in truth["parts"]:
            key = p["label"] + (str(p.get("holes")) if p["label"] == "BAR" else "")
            areas.setdefault(key, []).append(p["own_area"] / s ** 2)
    return {k: (round(statistics.median(v)), len(v)) for k, v in sorted(areas.items())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=60)
    args = ap.parse_args(argv)
    table = expected_sizes(args.scenes)
    print(f"{'kind':8s} {'parts':>5s} {'median mm2':>10s}")
    for k, (m, n) in table.items():
        print(f"{k:8s} {n:5d} {m:10d}")
    print("EXPECTED_MM2 = {" + ", ".join(f'"{k}": {m}.0' for k, (m, _n) in table.items()) + "}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
