"""Batch throughput of ``ernest analyze FOLDER --kb baufix``: 1 worker, 2 workers of the
local process pool, and a Dask ``LocalCluster`` of 2 workers, one run each, on the same
folder of rendered flat scenes (``baufix_kb.vision.render_scene``: one random planar assembly
of 1-4 bolts each, easy, seeds 500000 + i).

Each configuration is one ``ernest analyze`` process (``--json``), timed from outside:

- one worker twice: with the default threads (every core for its image library) and with
  one thread, as each of two workers has;
- throughput: scenes / wall-clock seconds of the whole command (start-up included), and
  without the start-up overhead (scenes / (wall - start-up): the rate of a long batch);
- start-up overhead: the wall-clock time of the same command on two inputs that fail at
  once (two text files): process start, KB loading, starting the pool or the cluster;
- CPU seconds of the command and everything it started (workers, Graphviz): on a busy
  machine wall time grows, CPU time does not;
- peak memory per worker: the resident set peak (``ru_maxrss``) each worker reports;
- the result folders of the three runs are compared byte for byte (timings.json and the
  table aside);
- the commands run with byte-code caching (``PYTHONDONTWRITEBYTECODE`` unset), as an
  installed package does; the first command writes the caches.

The machine may be shared: the load average before and after each run is printed.

Usage::

    python benchmarks/batch.py [-n 40] [--repeat R] [--keep DIR]
"""
from __future__ import annotations

import argparse
import filecmp
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
#: the first three are the issue's; "1 worker, 1 thread" gives the worker the same threads
#: as each of two workers (the default of --threads is the CPU count / --jobs)
CONFIGS = {"pool, 1 worker": ["--jobs", "1"], "pool, 2 workers": ["--jobs", "2"],
           "Dask LocalCluster, 2 workers": ["--dask", "local", "--jobs", "2"],
           "pool, 1 worker, 1 thread": ["--jobs", "1", "--threads", "1"]}


def render_scenes(folder: str, n: int) -> None:
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene
    from baufix_kb.vision.imageio import write_image
    for i in range(n):
        seed = 500000 + i
        plan = random_planar_plan(random.Random(seed).randint(1, 4), seed)
        image, _ = render_scene([plan], seed=seed, difficulty="easy", loose=0)
        write_image(os.path.join(folder, f"scene-{i:03d}.png"), image)


def _cpu() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(inputs: str, out: str, options: list) -> tuple[float, dict, str, float]:
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    # byte-code caching as an installed package has it (pip compiles on install); a machine
    # that sets PYTHONDONTWRITEBYTECODE would compile ernest's sources anew in every process
    # (0.19 s of each start-up here)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    load = os.getloadavg()[0]
    cpu = _cpu()
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ernest.cli", "analyze", inputs, "--kb", "baufix",
                           "--out", out, "--json", *options], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1, 2):
        raise SystemExit(proc.stderr)
    last = json.loads(proc.stdout.strip().splitlines()[-1])["batch"]
    return wall, last, f"{load:.2f} → {os.getloadavg()[0]:.2f}", _cpu() - cpu


def same_tree(a: str, b: str) -> bool:
    skip = {"results.csv", "results.parquet", "timings.json"}
    def files(root):
        return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root)
                      for f in fs if f not in skip)
    names = files(a)
    if names != files(b):
        return False
    _, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    return not mismatch and not errors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", type=int, default=40, help="number of scenes (default 40)")
    ap.add_argument("--keep", help="keep the scenes and results in this folder")
    ap.add_argument("--repeat", type=int, default=1,
                    help="rounds over the three configurations; medians are reported (default 1)")
    args = ap.parse_args()
    work = args.keep or tempfile.mkdtemp(prefix="ernest-batch-bench-")
    scenes, failing = os.path.join(work, "scenes"), os.path.join(work, "failing")
    os.makedirs(scenes, exist_ok=True)
    os.makedirs(failing, exist_ok=True)
    for k in range(2):
        with open(os.path.join(failing, f"not-an-image-{k}.txt"), "w") as fh:
            fh.write("text\n")
    t0 = time.perf_counter()
    render_scenes(scenes, args.n)
    print(f"{args.n} scenes rendered in {time.perf_counter() - t0:.1f} s; {os.cpu_count()} CPUs")
    print(f"{'configuration':30} {'wall s':>7} {'CPU s':>6} {'img/s':>6} {'start-up s':>10} "
          f"{'img/s w/o':>9} {'peak MiB/worker':>16}  load 1 min")
    walls = {name: [] for name in CONFIGS}
    overheads = {name: [] for name in CONFIGS}
    outs = {}
    for r in range(args.repeat):   # rounds interleave the configurations (a shared machine's load drifts)
        for name, options in CONFIGS.items():
            overhead, _, _, _ = run(failing, os.path.join(work, "overhead-" + "-".join(options)), options)
            out = os.path.join(work, "out-" + "-".join(o.strip("-") for o in options))
            shutil.rmtree(out, ignore_errors=True)
            wall, batch, load, cpu = run(scenes, out, options)
            walls[name].append(wall)
            overheads[name].append(overhead)
            outs[name] = out
            peaks = ", ".join(f"{m:.0f}" for m in batch["peak_mb_per_worker"])
            print(f"{name:30} {wall:7.2f} {cpu:6.1f} {args.n / wall:6.2f} {overhead:10.2f} "
                  f"{args.n / max(wall - overhead, 1e-9):9.2f} {peaks:>16}  {load}"
                  f"   ({batch['ok']} ok, {batch['none']} none, {batch['errors']} errors)")
    med = statistics.median
    rates = {k: args.n / med(v) for k, v in walls.items()}
    steady = {k: args.n / max(med(walls[k]) - med(overheads[k]), 1e-9) for k in CONFIGS}
    one, two, dask, single = (rates[k] for k in CONFIGS)
    what = "median of {} rounds".format(args.repeat) if args.repeat > 1 else "one run"
    print(f"({what}) speed-up 1 → 2 workers: {two / one:.2f}× against 1 worker with every "
          f"core's threads, {two / single:.2f}× against 1 worker of 1 thread (aim ≥ 1.8×); "
          f"Dask / pool: {dask / two:.2f} (aim ≥ 0.9)")
    s1, s2, sd, ss = (steady[k] for k in CONFIGS)
    print(f"without start-up: speed-up {s2 / s1:.2f}× and {s2 / ss:.2f}×, Dask / pool {sd / s2:.2f}")
    first, *others = outs.values()
    print("result folders identical byte for byte:", all(same_tree(first, o) for o in others))
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
