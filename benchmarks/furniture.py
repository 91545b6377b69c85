"""Table-scene parsing (thesis 3.4.2) through the generic engine against a direct greedy
parser, in the same run.

For 1, 2, 4, ... ``--max-groups`` groups of furniture (a table with 4 chairs, every third
group two tables pushed together with 6 chairs, plus a chair on every table), spread on a
grid, seeded jitter: the median time of ``ernest.analyze`` with the furniture KB (search tree
not recorded), the number of search nodes expanded, and the median time of a plain-Python
greedy parser (nearest free feature pair first, the same rule) that builds no instances --
and the ratio engine / direct. Both must find the same scenes (checked).

    python benchmarks/furniture.py [--max-groups 16] [--repeat 5] [--seed 0]
"""
from __future__ import annotations

import argparse
import math
import random
import statistics
import time

import ernest
from furniture_kb.scene import parse_scene


def scene_text(groups: int, rng: random.Random) -> str:
    lines = ["items:"]
    side = math.ceil(math.sqrt(groups))
    for g in range(groups):
        ox, oy = 4.0 * (g % side), 4.0 * (g // side)

        def add(i, t, x, y, z, yaw):
            j = lambda: rng.uniform(-0.04, 0.04)  # noqa: E731
            lines.append(f"  - {{id: g{g}-{i}, type: {t}, position: [{ox + x + j():.3f}, "
                         f"{oy + y + j():.3f}, {z}], yaw: {yaw}}}")
        add("t", "table1", 0, 0, 0, 0)
        add("a", "chair1", 0.4, -0.75, 0, 90)
        add("b", "chair1", -0.4, -0.75, 0, 90)
        add("c", "chair1", 0.4, 0.75, 0, -90)
        add("d", "chair2", 1.2, 0, 0, 180)
        add("x", "chair1", 0.1, 0.1, 0.75, 0)          # on the table: left out
        if g % 3 == 2:
            add("u", "table1", 0, 0.92, 0, 0)
            add("e", "chair1", 0.4, 1.67, 0, -90)
            add("f", "chair1", -0.4, 1.67, 0, -90)
    return "\n".join(lines) + "\n"


def direct_parse(ds, kb) -> list[frozenset]:
    """The greedy parse without the engine: grow each table's scene by the nearest mating
    free feature pair in range, restart at the next unused table."""
    rng = kb.data["range"]
    mates = {("place", "front"), ("front", "place"), ("place", "place")}
    prims = ds.primitives
    used_f: set = set()
    used_items: set = set()
    scenes = []
    for t in prims:
        if not t.concept.startswith("TABLE") or t.id in used_items:
            continue
        scene = {t.id}
        grown = False
        while True:
            best = None
            for p in prims:
                if p.id in scene or not p.concept or p.data["features"] == {}:
                    continue
                if p.id in used_items and not p.concept.startswith("TABLE"):
                    continue
                for sid in scene:
                    for fn, f in index[sid].items():
                        if (sid, fn) in used_f:
                            continue
                        for gn, g in p.data["features"].items():
                            if (p.id, gn) in used_f or (f["kind"], g["kind"]) not in mates:
                                continue
                            d = math.dist(f["at"], g["at"])
                            if d <= rng and (best is None or d < best[0] - 1e-12):
                                best = (d, p.id, (sid, fn), (p.id, gn))
            if best is None:
                break
            grown = True
            scene.add(best[1])
            used_f |= {best[2], best[3]}
        if grown:
            used_items |= scene
            scenes.append(frozenset(scene))
    return scenes


index: dict = {}   # item id -> features, for direct_parse


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-groups", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    kb = ernest.load_kb("furniture")
    types = kb.hooks["reader"].args["types"]
    print("| groups | items | scenes | nodes expanded | engine ms (median) | direct ms (median) | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    g = 1
    while g <= args.max_groups:
        ds = parse_scene(scene_text(g, random.Random(args.seed + g)), types)
        index.clear()
        index.update({p.id: p.data["features"] for p in ds.primitives})
        t_engine, t_direct = [], []
        for _ in range(args.repeat):
            t = time.perf_counter()
            r = ernest.analyze(kb, ds, record_tree=False)
            t_engine.append(time.perf_counter() - t)
            t = time.perf_counter()
            direct = direct_parse(ds, kb)
            t_direct.append(time.perf_counter() - t)
        found = [frozenset(s.primitives) for s in r.best.roots if s.concept == kb.goal]
        assert sorted(map(sorted, found)) == sorted(map(sorted, direct)), "engine and direct parse differ"
        me, md = statistics.median(t_engine) * 1e3, statistics.median(t_direct) * 1e3
        print(f"| {g} | {len(ds.primitives)} | {len(found)} | {r.stats['expanded']} | "
              f"{me:.1f} | {md:.1f} | {me / md:.1f} |")
        g *= 2


if __name__ == "__main__":
    main()
