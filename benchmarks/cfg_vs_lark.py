"""The engine as a CFG recognizer against lark's Earley parser (App. C.1).

Same random epsilon-free grammars, same token strings (half of them words of the grammar),
both in this process. Prints the median time per string of each and the ratio.

    python benchmarks/cfg_vs_lark.py [--grammars 60] [--strings 6] [--seed 7]
    python benchmarks/cfg_vs_lark.py --lengths 4 8 12 16 24 32 40   # growth by string length

With ``--lengths``: for each length L, random grammars with one word of length about L
(a random derivation) and one random string of length L each, the peers alternating per
string (the least of ``--repeat`` runs each: a shared machine's noise only adds); then ``S -> S S | a`` accepting a^n and rejecting a^n b. Prints median times, the
median per-string ratio, agreement, and the growth exponent (least squares on log-log).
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
from ernest import Dataset, analyze, grammar_to_kb, loads_kb, parse_grammar  # noqa: E402
from ernest.kbload import dump_kb_dict  # noqa: E402


def lark_parser(grammar):
    lines = []
    for lhs, alts in grammar.productions.items():
        rhs = " | ".join(" ".join(s.lower() if s in grammar.productions else f'"{s}"' for s in alt)
                         for alt in alts)
        lines.append(f"{lhs.lower()}: {rhs}")
    lines.append('%ignore " "')
    return lark.Lark("\n".join(lines), start=grammar.start.lower(), parser="earley")


def _time(f):
    t0 = time.perf_counter()
    ok = f()
    return ok, time.perf_counter() - t0


def _lark_ok(parser, word):
    try:
        parser.parse(" ".join(word))
        return True
    except lark.exceptions.LarkError:
        return False


def _word_near(g, rng, length, tries=400):
    best = None
    for _ in range(tries):
        w = sample_word(g, rng, length, tries=1)
        if w and (best is None or len(w) > len(best)):
            best = w
        if best and len(best) >= 0.75 * length:
            return best
    return best


def _exponent(xs, ys):
    import math
    lx = [math.log(x) for x in xs]
    ly = [math.log(max(y, 1e-9)) for y in ys]
    mx, my = statistics.fmean(lx), statistics.fmean(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def by_length(args):
    rng = random.Random(args.seed)
    budget = dict(record_tree=False, max_nodes=10 ** 7, max_seconds=args.budget)
    print(f"{'L':>3} {'strings':>7} {'words':>5} {'agree':>5} {'missed':>6} {'ernest ms':>10} {'lark ms':>8} "
          f"{'ratio':>6} {'p90 ratio':>9}")
    med_e, lens = [], []
    for L in args.lengths:
        te, tl, ratios, agree, words, missed, n = [], [], [], 0, 0, 0, 0
        for _ in range(args.grammars):
            g = random_grammar(rng, n_nonterminals=rng.randint(2, 4))
            kb = loads_kb(dump_kb_dict(grammar_to_kb(g)))
            parser = lark_parser(g)
            cands = [_word_near(g, rng, L), [rng.choice("abc") for _ in range(L)]]
            for k, word in enumerate(w for w in cands if w):
                a = b = float("inf")
                for r in range(args.repeat):  # the least of R runs each, alternating
                    if (k + r) % 2 == 0:
                        ours, ta = _time(lambda: analyze(kb, Dataset.from_tokens(word), **budget).accepted)
                        theirs, tb = _time(lambda: _lark_ok(parser, word))
                    else:
                        theirs, tb = _time(lambda: _lark_ok(parser, word))
                        ours, ta = _time(lambda: analyze(kb, Dataset.from_tokens(word), **budget).accepted)
                    a, b = min(a, ta), min(b, tb)
                    if ta > 1.0:
                        break  # a slow string: once is enough
                te.append(a)
                tl.append(b)
                ratios.append(a / max(b, 1e-9))
                agree += ours == theirs
                words += theirs
                missed += theirs and not ours
                n += 1
        q = statistics.quantiles(ratios, n=10)[-1] if len(ratios) > 1 else ratios[0]
        print(f"{L:3d} {n:7d} {words:5d} {agree:5d} {missed:6d} {statistics.median(te) * 1e3:10.2f} "
              f"{statistics.median(tl) * 1e3:8.2f} {statistics.median(ratios):6.2f} {q:9.2f}")
        med_e.append(statistics.median(te))
        lens.append(L)
    print(f"growth exponent of the engine's median time: {_exponent(lens, med_e):.2f}")
    g = parse_grammar("S -> S S | a")
    kb = loads_kb(dump_kb_dict(grammar_to_kb(g)))
    parser = lark_parser(g)
    print(f"\nS -> S S | a{'':8} {'accept a^n ms':>14} {'lark':>8} {'reject a^n b ms':>16} {'lark':>8}")
    xs, ys = [], []
    for n in (4, 6, 8, 10, 12, 16, 20):
        ok1, a1 = _time(lambda: analyze(kb, Dataset.from_tokens(["a"] * n), **budget).accepted)
        _, b1 = _time(lambda: _lark_ok(parser, ["a"] * n))
        ok2, a2 = _time(lambda: analyze(kb, Dataset.from_tokens(["a"] * n + ["b"]), **budget).accepted)
        _, b2 = _time(lambda: _lark_ok(parser, ["a"] * n + ["b"]))
        assert ok1 and not ok2
        print(f"n = {n:2d}{'':12} {a1 * 1e3:14.2f} {b1 * 1e3:8.2f} {a2 * 1e3:16.2f} {b2 * 1e3:8.2f}")
        xs.append(n)
        ys.append(a2)
    print(f"growth exponent of rejecting a^n b: {_exponent(xs, ys):.2f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grammars", type=int, default=60)
    ap.add_argument("--strings", type=int, default=6)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--max-len", type=int, default=8)
    ap.add_argument("--lengths", type=int, nargs="*", default=None)
    ap.add_argument("--budget", type=float, default=30.0, help="seconds per string (engine)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="with --lengths: runs of each peer per string, the least counts (default 3)")
    args = ap.parse_args(argv)
    if args.lengths:
        return by_length(args)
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
