"""``ernest match``, ``ernest stereo`` and ``ernest db ...``: matching mating feature graphs (4.3)."""
from __future__ import annotations

import math

from ernest.cliutil import add_alias, add_json, bounded_int, non_negative, print_json
from ernest.errors import UsageError


def _config(args):
    from ernest.matchconfig import config_from_args
    from baufix_kb.modeldb import default_config
    return config_from_args(args, base=default_config())



def add_commands(cli) -> None:
    from ernest.matchconfig import add_cost_options

    p = cli.command("match", "Error-correcting subgraph isomorphism of a model into an input "
                             "graph (thesis 4.3).")
    p.add_argument("model", metavar="MODEL", help="plan file or graph JSON")
    p.add_argument("input", metavar="INPUT", help="plan file or graph JSON")
    add_json(p, help='print {"distance", "lower_bound", "mapping", "operations", "exact", '
                     '"partial"}')
    add_cost_options(p, max_nodes=True)
    p.set_defaults(func=cmd_match)

    p = cli.command("stereo", "3-D feature positions from the graphs of a left and a right "
                              "view (thesis 4.3.2).")
    p.add_argument("left", metavar="LEFT", help="plan file or graph JSON with coordinates")
    p.add_argument("right", metavar="RIGHT", help="plan file or graph JSON with coordinates")
    p.add_argument("--focal", type=float, required=True, metavar="F",
                   help="focal length (pixels)")
    p.add_argument("--baseline", type=float, required=True, metavar="B",
                   help="distance of the optical centres (unit of the result)")
    p.add_argument("--principal-point", type=float, nargs=2, default=(0.0, 0.0),
                   metavar=("CX", "CY"), help="image coordinates of the optical axis (0 0)")
    add_json(p, help="print the correspondences and points")
    add_cost_options(p)
    p.set_defaults(func=cmd_stereo)

    cli.group("db", "The model database: add, recognize, learn, name, list (thesis 4.3.1).")

    def db_parser(name, help):
        q = cli.command(name, help, group="db")
        q.add_argument("--db", metavar="PATH",
                       help="database file (default: models.sqlite in the user data directory)")
        add_json(q)
        return q

    q = db_parser("add", "Insert a graph as a model.")
    q.add_argument("graph", metavar="PLAN|GRAPH")
    q.add_argument("--name", help="name of the model")
    q.set_defaults(func=cmd_db_add)

    q = db_parser("recognize", "Rank the models: identical, subassembly of, contains, similar.")
    q.add_argument("graph", metavar="PLAN|GRAPH")
    q.add_argument("--limit", type=bounded_int(1), default=10, metavar="K",
                   help="at most K models (10)")
    add_alias(q, "--top", "limit", type=bounded_int(1), metavar="K")
    q.add_argument("--max-distance", type=non_negative, metavar="D",
                   help="leave out similar models farther than D")
    add_cost_options(q, max_nodes=True)
    q.set_defaults(func=cmd_db_recognize)

    q = db_parser("learn", "Recognise a graph, else insert it as a new model.")
    q.add_argument("graph", metavar="PLAN|GRAPH")
    q.add_argument("--name", help="name of the model if it is new")
    q.add_argument("--max-distance", type=non_negative, default=0.0, metavar="D",
                   help="a model within subgraph distance D counts as recognised (0: only "
                        "identical ones)")
    add_alias(q, "--threshold", "max_distance", type=non_negative, metavar="D")
    add_cost_options(q, max_nodes=True)
    q.set_defaults(func=cmd_db_learn)

    q = db_parser("name", "Name a model.")
    q.add_argument("id", type=int, metavar="ID")  # the database checks the range
    q.add_argument("name", metavar="NAME")
    q.set_defaults(func=cmd_db_name)

    q = db_parser("list", "List the models.")
    q.set_defaults(func=cmd_db_list)


# ----------------------------------------------------------------------------- match

def cmd_match(args) -> int:
    from ernest.matching import error_correcting_subgraph_match
    from baufix_kb.graphs import read_graph

    config = _config(args)
    model, inp = read_graph(args.model), read_graph(args.input)
    r = error_correcting_subgraph_match(model, inp, **config.options(),
                                        time_budget=args.max_seconds, max_nodes=args.max_nodes)
    if args.json:
        print_json(r.to_dict())
        return 0
    state = "exact" if r.exact else (f"best found within the budget, at least {r.lower_bound:g}"
                                     if r.partial else "optimal")
    print(f"subgraph distance {r.distance:g} ({state})")
    for u, x in r.mapping.items():
        print(f"  {u} -> {x}")
    for op in r.operations:
        where = op["model"] if isinstance(op["model"], str) else " -> ".join(map(str, op["model"]))
        print(f"  {op['op']} {where}  cost {op['cost']:g}")
    return 0


# ----------------------------------------------------------------------------- stereo

def cmd_stereo(args) -> int:
    from baufix_kb.graphs import read_graph
    from baufix_kb.stereo import reconstruct

    config = _config(args)
    left, right = read_graph(args.left), read_graph(args.right)
    if not (args.focal > 0 and math.isfinite(args.focal)):
        raise UsageError("--focal must be a positive number")
    if not (args.baseline > 0 and math.isfinite(args.baseline)):
        raise UsageError("--baseline must be a positive number")
    if not all(math.isfinite(c) for c in args.principal_point):
        raise UsageError("--principal-point must be two finite numbers")
    r = reconstruct(left, right, args.focal, args.baseline, config,
                    principal_point=tuple(args.principal_point), time_budget=args.max_seconds)
    if args.json:
        print_json(r.to_dict())
        return 0
    print(f"{len(r.points)} features, sigma {r.sigma:.3f} "
          f"(best of {r.alternatives} correspondence(s)), subgraph distance {r.distance:g}")
    for u, pt in r.points.items():
        xyz = "undefined (disparity <= 0)" if pt["xyz"] is None else \
            "(" + ", ".join(f"{c:.3f}" for c in pt["xyz"]) + ")"
        print(f"  {u} <-> {pt['right']}  d = {pt['disparity']:g}  xyz = {xyz}")
    return 0


# ----------------------------------------------------------------------------- db

def _db(args):
    from baufix_kb.modeldb import ModelDB, default_db_path
    return ModelDB(args.db or default_db_path())


def cmd_db_add(args) -> int:
    from baufix_kb.graphs import read_graph
    g = read_graph(args.graph)
    with _db(args) as db:
        mid = db.add(g, name=args.name, source=str(args.graph))
    if args.json:
        print_json({"id": mid, "name": args.name})
    else:
        print(f"model {mid} added" + (f" ({args.name})" if args.name else ""))
    return 0


def _print_ranked(ranked, as_json, file):
    if as_json:
        print_json({"input": file, "matches": [r.to_dict() for r in ranked]})
        return
    if not ranked:
        print("no model matches")
    for r in ranked:
        name = f" ({r.name})" if r.name else ""
        dist = f"  distance {r.distance:g}" if r.relation == "similar" else ""
        flag = f"  (best found within the budget, at least {r.lower_bound:g})" if r.partial else ""
        print(f"{r.id}{name}: {r.relation}{dist}{flag}")


def _max_nodes(args):
    """``--max-nodes``, else the database's default per-model budget."""
    from baufix_kb.modeldb import DEFAULT_MAX_NODES
    return args.max_nodes if args.max_nodes is not None else DEFAULT_MAX_NODES


def cmd_db_recognize(args) -> int:
    from baufix_kb.graphs import read_graph
    config = _config(args)
    g = read_graph(args.graph)
    with _db(args) as db:
        ranked = db.recognize(g, config, top=args.limit, max_distance=args.max_distance,
                              time_budget=args.max_seconds, max_nodes=_max_nodes(args))
    _print_ranked(ranked, args.json, str(args.graph))
    return 0 if ranked else 1


def cmd_db_learn(args) -> int:
    from baufix_kb.graphs import read_graph
    config = _config(args)
    g = read_graph(args.graph)
    with _db(args) as db:
        learned, r = db.learn(g, config, threshold=args.max_distance, name=args.name,
                              source=str(args.graph), time_budget=args.max_seconds,
                              max_nodes=_max_nodes(args))
    if args.json:
        print_json({"learned": learned, **r.to_dict()})
    elif learned:
        print(f"new model {r.id}" + (f" ({r.name})" if r.name else ""))
    else:
        name = f" ({r.name})" if r.name else ""
        dist = f", distance {r.distance:g}" if r.relation == "similar" else ""
        print(f"recognised model {r.id}{name}: {r.relation}{dist}")
    return 0


def cmd_db_name(args) -> int:
    with _db(args) as db:
        db.name(args.id, args.name)
    if args.json:
        print_json({"id": args.id, "name": args.name})
    else:
        print(f"model {args.id} named {args.name}")
    return 0


def cmd_db_list(args) -> int:
    with _db(args) as db:
        models = db.models()
    if args.json:
        print_json({"models": [m.to_dict() for m in models]})
    else:
        for m in models:
            print(f"{m.id}\t{m.name or '-'}\t{m.graph.number_of_nodes()} vertices\t"
                  f"{m.graph.number_of_edges()} edges\t{m.source or ''}")
    return 0
