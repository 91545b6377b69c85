"""``ernest plan count|structures|andor|random`` and ``ernest learn-grammar`` (issue 4).

Counting, enumerating and learning are exponential in the number of bolts, so each of these
commands runs under ``--max-seconds`` (default :data:`DEFAULT_SECONDS`): when it runs out the
command stops with one line on stderr and exit 2; what was printed before stays printed.
"""
from __future__ import annotations

import itertools
import sys

from ernest.errors import UsageError
from ernest.cliutil import (MAX_COUNT, add_json, add_max_seconds, add_out,
                            bounded_int, json_line, print_json, time_limit, write_text)

PLAN_GROUP_HELP = "Assembly sequence plans: parse, check, graph, count structures."

#: Default time budget (seconds) of the commands here.
DEFAULT_SECONDS = 60.0
#: Most bolts ``plan random`` draws (the feasibility check grows fast beyond that).
MAX_RANDOM_BOLTS = 100
#: Most plans ``plan random`` prints in one call.
MAX_RANDOM_COUNT = 100_000
#: Most assemblies ``plan random`` draws for one plan that can be built.
MAX_DRAWS = 200


def _assembly(path: str):
    from ..chains import assembly_from_plan
    from ..plans import read_plan
    return assembly_from_plan(read_plan(path))


def _count(args) -> int:
    from ..andor import count_structures
    a = _assembly(args.plan)
    with time_limit(args.max_seconds, f"plan count {args.plan}"):
        n = count_structures(a)
    if args.json:
        print_json({"plan": args.plan, "structures": n})
    else:
        print(n)
    return 0


def _structures(args) -> int:
    from ..andor import iter_structures, structure_plan, structure_word
    a = _assembly(args.plan)
    trees = iter_structures(a)  # lazy: decompositions are made as the walk needs them
    if args.limit is not None:
        trees = itertools.islice(trees, args.limit)
    out = sys.stdout
    printed = 0
    with time_limit(args.max_seconds, f"plan structures {args.plan}"):
        for t in trees:
            printed += 1
            if args.json:
                out.write(json_line({"plan": structure_plan(t, a),
                                     "word": structure_word(t, a)}) + "\n")
            else:
                out.write(structure_plan(t, a) + "\n")
    if not printed and args.limit != 0:
        print(f"ernest: {args.plan}: the assembly has no syntactic structure", file=sys.stderr)
        return 1
    return 0


def _andor(args) -> int:
    from ..andor import andor_dot, andor_graph, count_structures
    a = _assembly(args.plan)
    with time_limit(args.max_seconds, f"plan andor {args.plan}"):
        g = andor_graph(a)
        structures = count_structures(g)
    files = []
    if args.out:
        from ernest.export import write_dot
        files = write_dot(andor_dot(g), args.out)
    nodes = sum(1 for _n, k in g.nodes(data="kind") if k == "or")
    links = g.number_of_nodes() - nodes
    summary = {"plan": args.plan, "nodes": nodes, "hyperlinks": links,
               "structures": structures, "files": files}
    if args.json:
        print_json(summary)
    else:
        print(f"{nodes} nodes, {links} hyperlinks, {structures} structures")
    return 0


def drawable(plan_text: str) -> bool:
    """Whether the renderers can build ``plan_text`` (:func:`~baufix_kb.vision.layout.layout_drawing`:
    flat, or in 3-D with the kit's sizes). Some combinatorially feasible plans cannot be
    built: two cubes on neighbouring holes of a bar on the same side would interpenetrate,
    as would a bolt that must lie on two axes (docs/baufix-parts.md)."""
    from ..vision.layout import LayoutError, layout_drawing
    from ..vision.plan_adapter import spec_from_text
    try:
        layout_drawing(spec_from_text(plan_text))
    except LayoutError:
        return False
    return True


def _random(args) -> int:
    import random
    from ..andor import assembly_plan, count_structures
    from ..generate import random_assembly
    rng = random.Random(args.seed)
    with time_limit(args.max_seconds, f"plan random --bolts {args.bolts}"):
        for _ in range(args.count):
            for _draw in range(MAX_DRAWS):
                a = random_assembly(args.bolts, rng)
                plan = assembly_plan(a)
                if not args.buildable or drawable(plan):
                    break
            else:
                raise UsageError(f"plan random --bolts {args.bolts} --buildable: no assembly "
                                 f"that can be built in {MAX_DRAWS} draws")
            if args.json:
                print(json_line({"plan": plan, "structures": count_structures(a)}))
            else:
                print(plan)
            sys.stdout.flush()
    return 0


def _learn(args) -> int:
    from ernest.grammar import grammar_to_kb
    from ernest.kbload import dump_kb_dict
    from ..learning import learn_grammar_from_files
    with time_limit(args.max_seconds, "learn-grammar"):
        grammar, text = learn_grammar_from_files(args.plans)
    if args.out:
        write_text(args.out, dump_kb_dict(grammar_to_kb(grammar, name="learned-assembly-grammar")))
    if args.json:
        print_json({"plans": list(args.plans), "file": args.out, "start": grammar.start,
                    "productions": {k: [list(r) for r in v]
                                    for k, v in grammar.productions.items()}})
    else:
        print(text)
    return 0


def _budget(p) -> None:
    add_max_seconds(p, default=DEFAULT_SECONDS,
                    help=f"time budget in seconds (default {DEFAULT_SECONDS:g}); when it ends "
                         "the command stops with exit 2")


def add_commands(cli) -> None:
    cli.group("plan", PLAN_GROUP_HELP)
    p = cli.command("count", "Print the number of syntactic structures of a plan's assembly "
                    "(trees of its AND/OR graph, 4.1).", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    add_json(p, help="print {plan, structures} as JSON")
    _budget(p)
    p.set_defaults(func=_count)

    p = cli.command("structures", "Print every syntactic structure of a plan's assembly, "
                    "one plan a line; exit 1 if it has none.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--limit", type=bounded_int(0), metavar="N",
                   help=f"print at most N structures (N <= {MAX_COUNT})")
    add_json(p, help="print one JSON object a line: the plan and its word of object types")
    _budget(p)
    p.set_defaults(func=_structures)

    p = cli.command("andor", "Build the AND/OR graph of a plan's assembly (Fig. 4.2); "
                    "write it as Graphviz DOT (and SVG).", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    add_out(p, "write the graph here in DOT, and an SVG next to it when Graphviz is installed",
            metavar="OUT.dot", aliases=("--dot",))
    add_json(p, help="print {plan, nodes, hyperlinks, structures, files} as JSON")
    _budget(p)
    p.set_defaults(func=_andor)

    p = cli.command("random", "Print plans of random feasible bolted assemblies "
                    "(docs/andor.md), one a line.", group="plan")
    p.add_argument("--bolts", type=bounded_int(1, MAX_RANDOM_BOLTS), required=True, metavar="N",
                   help=f"number of bolts (1..{MAX_RANDOM_BOLTS})")
    p.add_argument("--count", type=bounded_int(0, MAX_RANDOM_COUNT), default=1, metavar="K",
                   help="how many (default 1)")
    p.add_argument("--seed", type=bounded_int(0, 2**63 - 1), default=0,
                   help="random seed (default 0)")
    p.add_argument("--buildable", action="store_true",
                   help="only plans the kit's parts can build, as `ernest render` draws them "
                        "(drawn again otherwise; slow beyond about 10 bolts)")
    add_json(p, help="one JSON object a line: the plan and its number of structures "
                     "(counting is exponential: mind --max-seconds)")
    _budget(p)
    p.set_defaults(func=_random)

    p = cli.command("learn-grammar", "Learn an assembly grammar from example plans (3.1.2) "
                    "and print it in the text format of `ernest kb from-grammar`.")
    p.add_argument("plans", nargs="+", metavar="PLAN.txt")
    add_out(p, "also write the grammar as a knowledge base (App. C.1)", metavar="KB.yaml",
            aliases=("--output",))
    add_json(p, help="print {plans, file, start, productions} as JSON")
    _budget(p)
    p.set_defaults(func=_learn)
