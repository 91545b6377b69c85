"""Plans: parse (LALR, ours) against lark's Earley parser on the same grammar, and the cost of
S (plan_to_graph), the feasibility check and canonical printing. Prints medians (ms) and ratios.

Run: python benchmarks/bench_plans.py [--bolts N] [--repeat R]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from lark import Lark

from baufix_kb import plans
from baufix_kb.mfg import plan_to_graph


def plan_text(bolts: int) -> str:
    """A chain of bolts: bolt i goes through bar i+1 (hole 3) and bar i (hole 1) into cube i;
    each assembly level is the misc-part of the one above (``bolts`` levels deep)."""
    words = []
    for i in range(1, bolts + 1):
        words.append("ASSEMBLY(HighestLevel)" if i == 1 else "ASSEMBLY(ComplexMisc)")
        words.append(f"BOLT{i}")
    for i in range(bolts, 0, -1):
        prev = f"(BOLT{i - 1},a)" if i > 1 else "()"
        words.append(f"BAR{i} (BOLT{i},a) () {prev}")
        words.append(f"CUBE{i} (BOLT{i}) () () ()")
    return " ".join(words)


def median_ms(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bolts", type=int, default=150)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    text = plan_text(args.bolts)
    plan = plans.parse_plan(text)
    assert plans.check_feasibility(plan) == [], plans.check_feasibility(plan)[:3]
    grammar = Path(plans.__file__).with_name("plan.lark").read_text()
    earley = Lark(grammar, parser="earley")
    plans._parser()  # warm the cache
    t_lalr = median_ms(lambda: plans.parse_plan(text), args.repeat)
    t_earley = median_ms(lambda: earley.parse(text), args.repeat)
    t_graph = median_ms(lambda: plan_to_graph(plan), args.repeat)
    t_check = median_ms(lambda: plans.check_feasibility(plan), args.repeat)
    t_format = median_ms(lambda: plans.format_plan(plan), args.repeat)
    G = plan_to_graph(plan)
    print(f"plan: {args.bolts} bolts, {len(plan.objects())} objects, {len(text)} characters; "
          f"graph {G.number_of_nodes()} vertices, {G.number_of_edges()} edges")
    print(f"parse_plan (LALR + tree)   {t_lalr:9.2f} ms")
    print(f"lark Earley, parse only    {t_earley:9.2f} ms   ratio Earley/ours {t_earley / t_lalr:6.2f}")
    print(f"plan_to_graph (S)          {t_graph:9.2f} ms   ratio to parse {t_graph / t_lalr:6.2f}")
    print(f"check_feasibility          {t_check:9.2f} ms   ratio to parse {t_check / t_lalr:6.2f}")
    print(f"format_plan                {t_format:9.2f} ms   ratio to parse {t_format / t_lalr:6.2f}")


if __name__ == "__main__":
    main()
