"""The engine as a CFG recognizer against lark's Earley parser (App. C.1).

Same random epsilon-free grammars, same token strings (half of them words of the grammar),
both in this process. Prints the median time per string of each and the ratio.

    python benchmarks/cfg_vs_lark.py [--grammars 60] [--strings 6] [--seed 7]
"""
from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import lark  # noqa: E402

from cfg_strategies import random_grammar, sample_word  # noqa: E402
from ernest import Dataset, analyze, grammar_to_kb, loads_kb  # noqa: E402
from ernest.kbload import dump_kb_dict  # noqa: E402


def lark_parser(grammar):
    lines = []
    for lhs, alts in grammar.productions.items():
        rhs = " | ".join(" ".join(s.lower() if s in grammar.productions else f'"{s}"' for s in alt)
                         for alt in alts)
        lines.append(f"{lhs.lower()}: {rhs}")
    lines.append('%ignore " "')
    return lark.Lark("\n".join(lines), start=grammar.start.lower(), parser="earley")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grammars", type=int, default=60)
    ap.add_argument("--strings", type=int, default=6)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--max-len", type=int, default=8)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    t_engine, t_lark, agree, accepted, total = [], [], 0, 0, 0
    for _ in range(args.grammars):
        g = random_grammar(rng, n_nonterminals=rng.randint(1, 4))
        kb = loads_kb(dump_kb_dict(grammar_to_kb(g)))
        parser = lark_parser(g)
        for k in range(args.strings):
            word = sample_word(g, rng, args.max_len) if k % 2 == 0 else None
            if word is None:
                word = [rng.choice("abc") for _ in range(rng.randint(1, args.max_len))]
            t0 = time.perf_counter()
            ours = analyze(kb, Dataset.from_tokens(word), record_tree=False, max_nodes=10 ** 6).accepted
            t1 = time.perf_counter()
            try:
                parser.parse(" ".join(word))
                theirs = True
            except lark.exceptions.LarkError:
                theirs = False
            t2 = time.perf_counter()
            t_engine.append(t1 - t0)
            t_lark.append(t2 - t1)
            agree += ours == theirs
            accepted += theirs
            total += 1
    me, ml = statistics.median(t_engine), statistics.median(t_lark)
    print(f"strings: {total} ({accepted} words of their grammar), agreement {agree}/{total}")
    print(f"{'':10} {'median ms':>10} {'mean ms':>10} {'p90 ms':>10}")
    for name, ts in (("ernest", t_engine), ("lark", t_lark)):
        q = statistics.quantiles(ts, n=10)[-1]
        print(f"{name:10} {statistics.median(ts) * 1e3:10.3f} {statistics.fmean(ts) * 1e3:10.3f} {q * 1e3:10.3f}")
    print(f"ratio ernest/lark (median): {me / ml:.2f}")


if __name__ == "__main__":
    main()
