"""``ernest plan graph|check|format``: assembly sequence plans on the command line.

Other modules add further subcommands to the same ``plan`` group.
"""
from __future__ import annotations

import json
from pathlib import Path

from ernest.errors import InputError, UsageError

GROUP_HELP = "Assembly sequence plans: parse, check, graph, count structures."


def add_commands(cli) -> None:
    cli.group("plan", GROUP_HELP)

    p = cli.command("graph", "Mating feature graph of a plan (the semantics S, thesis 4.2.3).",
                    group="plan")
    p.add_argument("plan", metavar="PLAN.txt", help="plan file (docs/plans.md)")
    p.add_argument("--json", action="store_true",
                   help="print networkx node-link data (edges under 'edges')")
    p.add_argument("--dot", metavar="OUT.dot",
                   help="write the graph as Graphviz DOT ('-' for standard output)")
    p.add_argument("--all-cube-holes", action="store_true",
                   help="a vertex for every cube hole (Appendix D's literal rule), "
                        "not only for occupied ones (Fig. 4.4)")
    p.set_defaults(func=cmd_graph)

    p = cli.command("check", "Feasibility of a plan; exit 1 when infeasible.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--json", action="store_true", help="print {file, feasible, problems}")
    p.set_defaults(func=cmd_check)

    p = cli.command("format", "Print a plan in canonical text.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--indent", type=int, metavar="N",
                   help="lay the plan out on several lines, parts indented N spaces")
    p.add_argument("--json", action="store_true", help="print {file, plan}")
    p.set_defaults(func=cmd_format)


def cmd_graph(args) -> int:
    from baufix_kb.mfg import graph_to_dot, graph_to_json, objects, plan_to_graph
    from baufix_kb.plans import read_plan

    plan = read_plan(args.plan)
    G = plan_to_graph(plan, all_cube_holes=args.all_cube_holes)
    if args.dot:
        text = graph_to_dot(G)
        if args.dot == "-":
            print(text, end="")
        else:
            try:
                Path(args.dot).write_text(text, encoding="utf-8")
            except OSError as exc:
                raise InputError(f"cannot write: {exc.strerror or exc}", file=args.dot) from None
    if args.json:
        print(json.dumps(graph_to_json(G), indent=1, ensure_ascii=False))
    elif not args.dot:
        print(f"{G.number_of_nodes()} vertices, {G.number_of_edges()} edges, "
              f"{len(objects(G))} objects")
        for v, a in G.nodes(data=True):
            extra = "".join(f" {k}={a[k]}" for k in ("holes", "color", "xy") if k in a)
            print(f"  {v}: {a['object']} {a['feature']}{extra}")
        for u, v, r in G.edges(data="relation"):
            print(f"  {u} -> {v}: {r}")
    return 0


def cmd_check(args) -> int:
    from baufix_kb.plans import check_feasibility, read_plan

    plan = read_plan(args.plan)
    problems = check_feasibility(plan)
    if args.json:
        print(json.dumps({"file": args.plan, "feasible": not problems, "problems": problems},
                         indent=1, ensure_ascii=False))
    elif problems:
        for p in problems:
            print(f"{args.plan}: {p}")
    else:
        print(f"{args.plan}: feasible")
    return 1 if problems else 0


def cmd_format(args) -> int:
    from baufix_kb.plans import format_plan, read_plan

    if args.indent is not None and args.indent < 0:
        raise UsageError("--indent must not be negative")
    text = format_plan(read_plan(args.plan), indent=args.indent)
    if args.json:
        print(json.dumps({"file": args.plan, "plan": text}, indent=1))
    else:
        print(text)
    return 0
