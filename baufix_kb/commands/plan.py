"""``ernest plan graph|check|format``: assembly sequence plans on the command line.

Other modules add further subcommands to the same ``plan`` group.
"""
from __future__ import annotations

from ernest.cliutil import add_json, add_out, bounded_int, print_json

GROUP_HELP = "Assembly sequence plans: parse, check, graph, count structures."


def add_commands(cli) -> None:
    cli.group("plan", GROUP_HELP)

    p = cli.command("graph", "Mating feature graph of a plan (the semantics S, thesis 4.2.3).",
                    group="plan")
    p.add_argument("plan", metavar="PLAN.txt", help="plan file (docs/plans.md)")
    add_json(p, help="print networkx node-link data (edges under 'edges')")
    add_out(p, "write the graph as Graphviz DOT ('-' for standard output), and an SVG next "
               "to it when Graphviz is installed", metavar="OUT.dot", aliases=("--dot",))
    p.add_argument("--all-cube-holes", action="store_true",
                   help="a vertex for every cube hole (Appendix D's literal rule), "
                        "not only for occupied ones (Fig. 4.4)")
    p.set_defaults(func=cmd_graph)

    p = cli.command("check", "Feasibility of a plan; exit 1 when infeasible.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    add_json(p, help="print {file, feasible, problems}")
    p.set_defaults(func=cmd_check)

    p = cli.command("format", "Print a plan in canonical text.", group="plan")
    p.add_argument("plan", metavar="PLAN.txt")
    p.add_argument("--indent", type=bounded_int(0, 64), metavar="N",
                   help="lay the plan out on several lines, parts indented N spaces (0..64)")
    add_json(p, help="print {file, plan}")
    p.set_defaults(func=cmd_format)


def cmd_graph(args) -> int:
    from baufix_kb.mfg import graph_to_dot, graph_to_json, objects, plan_to_graph
    from baufix_kb.plans import read_plan

    from ernest.export import write_dot

    plan = read_plan(args.plan)
    mfg = plan_to_graph(plan, all_cube_holes=args.all_cube_holes)
    if args.out:
        write_dot(graph_to_dot(mfg), args.out)
    if args.json:
        print_json(graph_to_json(mfg))
    elif not args.out:
        print(f"{mfg.number_of_nodes()} vertices, {mfg.number_of_edges()} edges, "
              f"{len(objects(mfg))} objects")
        for v, a in mfg.nodes(data=True):
            extra = "".join(f" {k}={a[k]}" for k in ("holes", "color", "xy") if k in a)
            print(f"  {v}: {a['object']} {a['feature']}{extra}")
        for u, v, r in mfg.edges(data="relation"):
            print(f"  {u} -> {v}: {r}")
    return 0


def cmd_check(args) -> int:
    from baufix_kb.plans import check_feasibility, read_plan

    plan = read_plan(args.plan)
    problems = check_feasibility(plan)
    if args.json:
        print_json({"file": args.plan, "feasible": not problems, "problems": problems})
    elif problems:
        for p in problems:
            print(f"{args.plan}: {p}")
    else:
        print(f"{args.plan}: feasible")
    return 1 if problems else 0


def cmd_format(args) -> int:
    from baufix_kb.plans import format_plan, read_plan

    text = format_plan(read_plan(args.plan), indent=args.indent)
    if args.json:
        print_json({"file": args.plan, "plan": text})
    else:
        print(text)
    return 0
