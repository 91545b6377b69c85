"""``ernest memory add|recognize|name|list|show --memory MEM.sqlite``: the visual memory of
thesis chapter 5 (``baufix_kb/temporal/memory.py``, ``docs/temporal.md``)."""
from __future__ import annotations

from ernest.cliutil import add_json, print_json
from ernest.errors import UsageError


def _open(args, create=True):
    from baufix_kb.temporal.memory import CALIBRATED, VisualMemory
    return VisualMemory(args.memory, create=create,
                        thresholds=CALIBRATED if getattr(args, "calibrated", False) else None)


def _clusters(path):
    """(data, [(cluster index, regions)]) of an image or regions.json."""
    from baufix_kb.detect import clusters_of, read_input
    data, _image = read_input(path)
    from baufix_kb import photogeom
    photogeom.complete(data, None)
    by_id = {str(r["id"]): r for r in data["regions"]}
    out = []
    for k, cluster in enumerate(clusters_of(data)):
        regs = [by_id[str(i)] for i in cluster]
        if sum(r["label"] == "BOLT" for r in regs) and len(regs) > 1:
            out.append((k, cluster, regs))
    return data, out


def _analyzer(kb, data, cluster):
    """A function that parses one cluster and gives its best plan (or None)."""
    def run():
        from baufix_kb.detect import detect, summarize
        sub = dict(data, clusters=[cluster])
        s = summarize(sub, detect(kb, sub), kb)
        recs = [a for c in s["clusters"] for a in c["assemblies"]]
        if not recs:
            return None
        return max(recs, key=lambda a: len(a["regions"]))["_plan"]
    return run


def _recognize_input(args, register: bool, force_analysis: bool) -> list:
    from ernest import load_kb
    kb = load_kb(args.kb)
    mem = _open(args)
    data, clusters = _clusters(args.input)
    out = []
    try:
        for k, cluster, regs in clusters:
            analyze = _analyzer(kb, data, cluster)
            if force_analysis:
                rec = _add(mem, regs, analyze, f"{args.input}#{k}")
            else:
                rec = mem.recognize(regs, analyze=analyze, register=register, source=f"{args.input}#{k}")
            out.append(_public(k, rec))
    finally:
        mem.close()
    return out


def _add(mem, regs, analyze, source):
    """Register a cluster with a full analysis, whatever the memory already holds."""
    return mem.add(regs, analyze(), source=source)


def _public(k, rec):
    from baufix_kb.temporal.memory import PREFIX
    return {"cluster": k, "hit": rec["hit"], "name": rec["name"], "plan": rec["plan"],
            "analysed": rec["analysed"],
            "entries": {d: f"{PREFIX[d]}{v}" for d, v in rec["entries"].items()},
            "steps": [{"dimension": d, "hit": None if h is None else f"{PREFIX[d]}{h}"}
                      for d, h in rec["steps"]]}


def _print(results, args, what):
    if args.json:
        print_json({"memory": args.memory, "input": args.input, what: results})
        return
    if not results:
        print(f"{args.input}: no cluster with an assembly")
    for r in results:
        found = f"hit in {r['hit']}" if r["hit"] else "new"
        name = f" {r['name']}" if r["name"] else ""
        print(f"cluster {r['cluster']}: {found}{name}; {' '.join(r['entries'].values())}"
              + (" (analysed)" if r["analysed"] else " (no parse)"))
        if r["plan"]:
            print(f"  {r['plan']}")


def _cmd_add(args) -> int:
    _print(_recognize_input(args, True, True), args, "added")
    return 0


def _cmd_recognize(args) -> int:
    _print(_recognize_input(args, not args.no_register, False), args, "recognized")
    return 0


def _cmd_name(args) -> int:
    from baufix_kb.temporal.memory import parse_id
    dim, row = parse_id(args.entry)
    mem = _open(args, create=False)
    try:
        if not mem.exists(dim, row):
            raise UsageError(f"no memory entry {args.entry}")
        nid = mem.name(row, dim, args.name)
    finally:
        mem.close()
    if args.json:
        print_json({"memory": args.memory, "entry": args.entry, "name": args.name, "id": nid})
    else:
        print(f"{args.entry}: named {args.name} ({nid})")
    return 0


def _cmd_list(args) -> int:
    mem = _open(args, create=False)
    try:
        entries = mem.entries()
    finally:
        mem.close()
    if args.json:
        print_json({"memory": args.memory, "dimensions": entries})
    else:
        for dim, rows in entries.items():
            print(f"{dim}: " + (" ".join(f"{r['id']}→{r['up']}" if r["up"] else r["id"] for r in rows) or "-"))
    return 0


def _cmd_show(args) -> int:
    from baufix_kb.temporal.memory import parse_id
    dim, row = parse_id(args.entry)
    mem = _open(args, create=False)
    try:
        data = mem.show(dim, row)
    finally:
        mem.close()
    if args.json:
        print_json({"memory": args.memory, **data})
    else:
        print(f"{data['id']} ({dim}): linked above {data['linked_above']}, below {data['linked_below']}")
        for k, v in data["data"].items():
            print(f"  {k}: {v}")
    return 0


def add_commands(cli) -> None:
    cli.group("memory", "The visual memory of thesis chapter 5 (one SQLite file).")
    def common(p, kb=False):
        p.add_argument("--memory", required=True, metavar="MEM.sqlite", help="the visual memory file")
        if kb:
            p.add_argument("--kb", default="baufix", help="KB for the analysis (default baufix)")
            p.add_argument("--calibrated", action="store_true",
                           help="compare interest points with the calibrated thresholds instead of "
                                "the thesis' (docs/temporal.md)")
        add_json(p)

    p = cli.command("add", "Analyse every assembly cluster of an image (or regions.json) and store "
                           "all levels in the visual memory.", group="memory")
    p.add_argument("input", metavar="IMAGE|REGIONS.json")
    common(p, kb=True)
    p.set_defaults(func=_cmd_add)

    p = cli.command("recognize", "Recognise the assembly clusters of an image by the procedure of "
                                 "thesis 5.1 (lowest dimension first; analysis only when needed).",
                    group="memory")
    p.add_argument("input", metavar="IMAGE|REGIONS.json")
    p.add_argument("--no-register", action="store_true", help="look up only; store nothing new")
    common(p, kb=True)
    p.set_defaults(func=_cmd_recognize)

    p = cli.command("name", "Name the assembly an entry belongs to (its mating feature graph).",
                    group="memory")
    p.add_argument("entry", metavar="ID", help="an entry id: c12, i3, s4 or g5")
    p.add_argument("name", metavar="NAME")
    common(p)
    p.set_defaults(func=_cmd_name)

    p = cli.command("list", "List the entries of every dimension and their links.", group="memory")
    common(p)
    p.set_defaults(func=_cmd_list)

    p = cli.command("show", "Show one entry with everything linked to it.", group="memory")
    p.add_argument("entry", metavar="ID")
    common(p)
    p.set_defaults(func=_cmd_show)
