"""Honest budgets: ``ernest analyze --max-seconds T`` against the seconds it really takes.

For baufix, one cluster of N labeled regions (N = 8, 20, 40) cut from a rendered scene of
planar assemblies, every region given a competing second label (so 2^N labelings exist);
for furniture, a scene of many tables and chairs. Each run is a fresh process (start-up
included, reported separately); peak memory is the child's maximum RSS.

    python benchmarks/budgets.py [--seconds 5 10] [--sizes 8 20 40] [--seed 7]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def baufix_regions(n: int, seed: int) -> dict:
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision.plan_adapter import spec_from_text
    from baufix_kb.vision.render import render_scene
    from baufix_kb.vision.truth import truth_to_regions
    specs, k = [], 0
    regions: list = []
    while len(regions) < n:
        specs.append(spec_from_text(random_planar_plan(4, seed=seed * 100 + k)))
        k += 1
        try:
            _, truth = render_scene(specs, seed=seed, size=(1280, 960), loose=0)
        except Exception:  # this plan set does not fit: start again with a new one
            specs.pop()
            continue
        data = truth_to_regions(truth)
        regions = data["regions"]
    data["regions"] = regions[:n]
    ids = [r["id"] for r in data["regions"]]
    keep = set(ids)
    for r in data["regions"]:
        r["adjacent"] = [q for q in (r.get("adjacent") or []) if q in keep]
        r["confidence"] = 0.8
        other = "FELLY" if r["label"] != "FELLY" else "RING"
        r["alternatives"] = [[other, 0.6]]
    data["adjacency"] = [p for p in (data.get("adjacency") or []) if p[0] in keep and p[1] in keep]
    data["clusters"] = [ids]
    return data


def furniture_scene(n: int) -> str:
    lines = ["items:"]
    side = int(n ** 0.5) + 1
    for i in range(n):
        x, y = (i % side) * 0.95, (i // side) * 0.95
        kind = "table1" if i % 3 else "chair1"
        lines.append(f"  - {{id: i{i}, type: {kind}, position: [{x:.2f}, {y:.2f}], yaw: 0}}")
    return "\n".join(lines) + "\n"


def run(cmd: list[str]) -> tuple[float, float, int]:
    """Wall seconds, peak RSS in MB (of this one process) and exit status of ``cmd``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode(errors="replace").strip()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode == 2 and err:
        print("   ", err.splitlines()[-1])
    return wall, usage.ru_maxrss / 1024.0, proc.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, nargs="+", default=[5.0, 10.0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[8, 20, 40])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    tmp = tempfile.mkdtemp()
    ernest = [sys.executable, "-m", "ernest.cli"]
    startup, _, _ = run(ernest + ["--help"])
    print(f"start-up (ernest --help): {startup:.2f} s")
    inputs = []
    for n in args.sizes:
        path = os.path.join(tmp, f"regions{n}.json")
        with open(path, "w") as fh:
            json.dump(baufix_regions(n, args.seed), fh)
        inputs.append((f"baufix, {n} regions", path, "baufix"))
    path = os.path.join(tmp, "furniture.yaml")
    with open(path, "w") as fh:
        fh.write(furniture_scene(150))
    inputs.append(("furniture, 150 items", path, "furniture"))
    print(f"{'input':24} {'requested s':>11} {'measured s':>10} {'ratio':>6} {'peak MB':>8} {'exit':>4}")
    for label, path, kb in inputs:
        for t in args.seconds:
            walls, peaks, rc = [], [], None
            for _ in range(args.repeat):
                wall, peak, rc = run(ernest + ["analyze", path, "--kb", kb, "--max-seconds", str(t),
                                               "--max-nodes", "100000000", "--out", os.path.join(tmp, "o")])
                walls.append(wall)
                peaks.append(peak)
            w = statistics.median(walls)
            print(f"{label:24} {t:11.1f} {w:10.2f} {w / t:6.2f} {max(peaks):8.0f} {rc:4d}")


if __name__ == "__main__":
    main()
