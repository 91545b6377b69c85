"""Fig. 4.3: the number of syntactic structures against the number of bolts, and the time of
counting them against enumerating them, in the same run.

For 1..8 bolts (``--max-bolts``), ``--per`` random feasible assemblies each
(:func:`baufix_kb.generate.random_assembly`, seeded): the average, minimum and maximum number
of structures, the median time to count them (memoised, no graph: ``count_structures``), to
count the trees of the built AND/OR graph, and to enumerate every structure (graph plus
lazy enumeration), and the ratio enumeration/counting. Then the time to count assemblies
of ``--big`` bolts (12). Writes ``benchmarks/results/structures.png`` (log plot, as
Fig. 4.3) and ``structures.md`` (the table), and prints the table.

    python benchmarks/structures.py [--max-bolts 8] [--per 10] [--big 12] [--seed 0]

Issue 12: ``--growth 12 16 20 24`` counts ``--per`` assemblies of each size with the
canonical-form counter under a budget of ``--max-subassemblies`` distinct subassemblies
(a lower bound when it ends), against the previous counter (``--previous REV``, loaded from
git into this process; run only up to ``--previous-up-to`` bolts, it has no budget): median
seconds, memo entries, and whether the counts agree.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

from baufix_kb.andor import andor_graph, count_structures, iter_structures
from baufix_kb.generate import random_assemblies
from ernest.andor import count_trees

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def timed(fn, *args, repeat=1):
    best = []
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn(*args)
        best.append(time.perf_counter() - t)
    return value, min(best)


def enumerate_all(a):
    g = andor_graph(a)
    return sum(1 for _ in iter_structures(g))


def graph_count(a):
    return count_trees(andor_graph(a))


def _previous_andor(rev: str):
    """``baufix_kb/andor.py`` at git revision ``rev``, as a module of this process."""
    from previous import module_at
    return module_at(rev, "baufix_kb/andor.py", "baufix_kb.andor_previous")


def growth(sizes, per, seed, budget, previous, previous_up_to):
    from baufix_kb.andor import _FastCounter
    prev = _previous_andor(previous) if previous else None
    rows = []
    for n in sizes:
        t_new, t_old, memo, exact, agree, compared, counts = [], [], [], 0, 0, 0, []
        for a in random_assemblies(n, per, seed=seed):
            t = time.perf_counter()
            fc = _FastCounter(a, budget)
            c = fc.count()
            t_new.append(time.perf_counter() - t)
            memo.append(len(fc.memo))
            exact += not fc.exhausted
            counts.append(c)
            if prev is not None and n <= previous_up_to:
                t = time.perf_counter()
                old = prev._FastCounter(a)
                co = old.count()
                t_old.append(time.perf_counter() - t)
                compared += 1
                agree += (co == c) if not fc.exhausted else (c <= co)
        rows.append((n, statistics.median(t_new), max(t_new),
                     statistics.median(t_old) if t_old else float("nan"), statistics.median(memo),
                     exact, per, agree, compared, statistics.median(counts)))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-bolts", type=int, default=8)
    ap.add_argument("--per", type=int, default=10, help="assemblies per number of bolts")
    ap.add_argument("--big", type=int, default=12, help="bolts of the large counting test")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=RESULTS)
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--growth", type=int, nargs="*", default=None,
                    help="issue 12: bolts of the growth table (e.g. 12 16 20 24)")
    ap.add_argument("--max-subassemblies", type=int, default=200000)
    ap.add_argument("--previous", default="18619b1")
    ap.add_argument("--previous-up-to", type=int, default=16)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    if args.growth:
        print("| bolts | count, median (s) | max (s) | previous (s) | ratio | memo entries | "
              "exact | agree with previous | median count |")
        print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for n, tn, tmax, to, memo, exact, per, agree, compared, c in growth(
                args.growth, args.per, args.seed, args.max_subassemblies, args.previous,
                args.previous_up_to):
            ratio = f"{to / tn:.2f}x" if compared else "-"
            print(f"| {n} | {tn:.2f} | {tmax:.2f} | {to:.2f} | {ratio} | {memo:.0f} | {exact}/{per} | "
                  f"{agree}/{compared} | {c:.3g} |")
        return

    rows = []
    for n in range(1, args.max_bolts + 1):
        counts, t_fast, t_graph, t_enum = [], [], [], []
        for a in random_assemblies(n, args.per, seed=args.seed):
            c, tf = timed(count_structures, a, repeat=3)
            cg, tg = timed(graph_count, a)
            ce, te = timed(enumerate_all, a)
            assert c == cg == ce, (n, c, cg, ce)
            counts.append(c)
            t_fast.append(tf)
            t_graph.append(tg)
            t_enum.append(te)
        mf, mg, me = (statistics.median(t) for t in (t_fast, t_graph, t_enum))
        rows.append((n, statistics.mean(counts), min(counts), max(counts), mf, mg, me, me / mf))

    big = []
    for a in random_assemblies(args.big, args.per, seed=args.seed):
        c, t = timed(count_structures, a)
        big.append((c, t))

    lines = ["| bolts | mean structures | min | max | count (ms) | graph+count (ms) "
             "| enumerate (ms) | enumerate / count |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, mean, lo, hi, mf, mg, me, ratio in rows:
        lines.append(f"| {n} | {mean:.1f} | {lo} | {hi} | {mf * 1e3:.2f} | {mg * 1e3:.2f} "
                     f"| {me * 1e3:.2f} | {ratio:.1f} |")
    times = [t for _c, t in big]
    lines.append("")
    lines.append(f"{args.big} bolts, {len(big)} assemblies: mean {statistics.mean(c for c, _t in big):.0f} "
                 f"structures (max {max(c for c, _t in big)}); counting median "
                 f"{statistics.median(times) * 1e3:.1f} ms, max {max(times) * 1e3:.1f} ms")
    table = "\n".join(lines)
    print(table)
    with open(os.path.join(args.out, "structures.md"), "w", encoding="utf-8") as fh:
        fh.write(table + "\n")

    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.semilogy([r[0] for r in rows], [r[1] for r in rows], "o-", color="black")
        ax.set_xlabel("Number of bolts")
        ax.set_ylabel("Average number of different descriptions")
        ax.set_title(f"Syntactic structures of random baufix assemblies ({args.per} each)",
                     fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        path = os.path.join(args.out, "structures.png")
        fig.savefig(path, dpi=120)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
