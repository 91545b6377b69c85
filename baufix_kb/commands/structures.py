"""``ernest plan count|structures|andor`` and ``ernest learn-grammar`` (issue 4)."""
from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path

from ernest.errors import InputError, UsageError

PLAN_GROUP_HELP = "Assembly sequence plans: parse, check, graph, count structures."


def _assembly(path: str):
    from ..chains import assembly_from_plan
    from ..plans import read_plan
    return assembly_from_plan(read_plan(path))


def _count(args) -> int:
    from ..andor import count_structures
    n = count_structures(_assembly(args.plan))
    print(json.dumps({"plan": args.plan, "structures": n}) if args.json else n)
    return 0


def _structures(args) -> int:
    from ..andor import iter_structures, structure_plan, structure_word
    if args.limit is not None and args.limit < 0:
        raise UsageError("--limit must be at least 0")
    a = _assembly(args.plan)
    g = a  # lazy: no AND/OR graph is built, decompositions are made as the walk needs them
    trees = iter_structures(a)
    if args.limit is not None:
        trees = itertools.islice(trees, args.limit)
    out = sys.stdout
    printed = 0
    for t in trees:
        printed += 1
        if args.json:
            out.write(json.dumps({"plan": structure_plan(t, g),
                                  "word": structure_word(t, a)}) + "\n")
        else:
            out.write(structure_plan(t, g) + "\n")
    if not printed and args.limit != 0:
        print(f"ernest: {args.plan}: the assembly has no syntactic structure", file=sys.stderr)
        return 1
    return 0


def _andor(args) -> int:
    from ..andor import andor_dot, andor_graph, count_structures
    a = _assembly(args.plan)
    g = andor_graph(a)
    if args.dot:
        try:
            Path(args.dot).write_text(andor_dot(g), encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", file=args.dot) from None
    nodes = sum(1 for _n, k in g.nodes(data="kind") if k == "or")
    links = g.number_of_nodes() - nodes
    summary = {"plan": args.plan, "nodes": nodes, "hyperlinks": links,
               "structures": count_structures(g)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{nodes} nodes, {links} hyperlinks, {summary['structures']} structures")
    return 0


def _random(args) -> int:
    from ..andor import assembly_plan, count_structures
    from ..generate import random_assembly
    if args.bolts < 1:
        raise UsageError("--bolts must be at least 1")
    if args.count < 0:
        raise UsageError("--count must be at least 0")
    import random
    rng = random.Random(args.seed)
    for _ in range(args.count):
        a = random_assembly(args.bolts, rng)
        plan = assembly_plan(a)
        if args.json:
            print(json.dumps({"plan": plan, "structures": count_structures(a)}))
        else:
            print(plan)
    return 0


def _learn(args) -> int:
    from ..learning import learn_grammar_from_files, write_grammar_kb
    grammar, text = learn_grammar_from_files(args.plans)
    if args.output:
        write_grammar_kb(grammar, args.output)
    if args.json:
        print(json.dumps({"start": grammar.start,
                          "productions": {k: [list(r) for r in v]
                                          for k, v in grammar.productions.items()}}))
    else:
        print(text)
    return 0


def add_commands(cli) -> None:
    cli.group("plan", PLAN_GROUP_HELP)
    p = cli.command("count", "Print the number of syntactic structures of a plan's assembly "
                    "(trees of its AND/OR graph, 4.1).", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_count)

    p = cli.command("structures", "Print every syntactic structure of a plan's assembly, "
                    "one plan a line; exit 1 if it has none.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--limit", type=int, metavar="N", help="print at most N structures")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object a line: the plan and its word of object types")
    p.set_defaults(func=_structures)

    p = cli.command("andor", "Build the AND/OR graph of a plan's assembly (Fig. 4.2); "
                    "write it as Graphviz DOT.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--dot", metavar="OUT.dot", help="write the graph in DOT")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_andor)

    p = cli.command("random", "Print plans of random feasible bolted assemblies "
                    "(docs/andor.md), one a line.", group="plan")
    p.add_argument("--bolts", type=int, required=True, metavar="N", help="number of bolts")
    p.add_argument("--count", type=int, default=1, metavar="K", help="how many (default 1)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true",
                   help="one JSON object a line: the plan and its number of structures")
    p.set_defaults(func=_random)

    p = cli.command("learn-grammar", "Learn an assembly grammar from example plans (3.1.2) "
                    "and print it in the text format of `ernest kb from-grammar`.")
    p.add_argument("plans", nargs="+", metavar="PLAN.txt")
    p.add_argument("-o", "--output", metavar="KB.yaml",
                   help="also write the grammar as a knowledge base (App. C.1)")
    p.add_argument("--json", action="store_true", help="print the grammar as JSON")
    p.set_defaults(func=_learn)
