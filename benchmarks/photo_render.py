"""Seconds per photo render (Mitsuba 3, scalar_rgb on the CPU): median over random scenes
of each difficulty, at 160×120 and 640×480 for a few sample counts. Scene building (the 3-D
layout) is timed apart from rendering.

    PYTHONPATH=. python benchmarks/photo_render.py [--scenes 3] [--samples 4,16,32]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=3, help="scenes per difficulty and setting")
    ap.add_argument("--samples", default="4,16,32")
    ap.add_argument("--sizes", default="160x120,640x480")
    ap.add_argument("--difficulties", default="a,b,c")
    args = ap.parse_args()
    from baufix_kb.photo.random_scenes import random_scene3d
    from baufix_kb.photo.render import render_photo
    print(f"cpus: {os.cpu_count()}, load average {os.getloadavg()[0]:.1f} (other work slows renders)")
    build_t = []
    scenes = {}
    for d in args.difficulties.split(","):
        for k in range(args.scenes):
            t = time.perf_counter()
            scenes[d, k] = random_scene3d(100 + k, d)
            build_t.append(time.perf_counter() - t)
    print(f"scene building: median {statistics.median(build_t):.2f} s over {len(build_t)} scenes")
    from baufix_kb.photo.render import sampler_count
    print(f"(spp as given; the sampler takes {', '.join(f'{n}→{sampler_count(n)}' for n in (32, 48) )})")
    print(f"{'size':>8} {'spp':>4} {'difficulty':>10} {'median s':>9} {'max s':>7}")
    for size in args.sizes.split(","):
        w, h = (int(x) for x in size.split("x"))
        for spp in (int(s) for s in args.samples.split(",")):
            for d in args.difficulties.split(","):
                times = []
                for k in range(args.scenes):
                    t = time.perf_counter()
                    render_photo(scenes[d, k], seed=100 + k, size=(w, h), samples=spp, difficulty=d)
                    times.append(time.perf_counter() - t)
                print(f"{size:>8} {spp:>4} {d:>10} {statistics.median(times):9.2f} {max(times):7.2f}",
                      flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
