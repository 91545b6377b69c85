"""The engine's own subcommands: ``kb ...``, ``parse-tokens``, ``analyze``.

Only :mod:`ernest.cliutil` is imported here at start-up; every handler imports what it
needs, so ``ernest --help`` loads no numpy, networkx, lark or jsonschema.
"""
from __future__ import annotations

import os
import sys

from .cliutil import (add_alias, add_json, add_max_seconds, add_module, add_out, bounded_int,
                      json_text, out_dir, print_json, time_limit, write_text)
from .errors import UsageError

#: Caps of the grammar conversions (``kb from-grammar``, ``kb to-grammar``): a grammar
#: bigger than this is refused with one line instead of being turned into a huge KB.
MAX_GRAMMAR_BYTES = 1 << 20
MAX_GRAMMAR_SYMBOLS = 100_000
#: Default time budget (seconds) of the grammar conversions.
GRAMMAR_SECONDS = 60.0


def _kb_list(args) -> int:
    from .kbload import bundled_kbs
    kbs = bundled_kbs()
    if args.json:
        print_json({"kbs": dict(kbs)})
    else:
        for name, path in kbs.items():
            print(f"{name}\t{path}")
    return 0


def _kb_check(args) -> int:
    from . import api
    from .kbload import check_kb_file, resolve_kb_path
    path = resolve_kb_path(args.file)
    problems = check_kb_file(path, args.module or ())
    for p in problems:
        print(f"ernest: {p}", file=sys.stderr)
    summary = {"file": path, "ok": not problems,
               "errors": [{"message": p.message, "file": p.file, "line": p.line,
                           "column": p.column} for p in problems]}
    if not problems:
        kb = api.load_kb(path, modules=args.module or ())
        summary.update(kb=kb.name, concepts=len(kb.concepts), goal=kb.goal)
    if args.json:
        print_json(summary)
    elif not problems:
        print(f"{path}: ok ({summary['concepts']} concepts, goal {summary['goal']})")
    return 2 if problems else 0


def _kb_schema(args) -> int:
    import json
    from .kbload import kb_schema
    # The result is a JSON Schema document itself; --json is accepted for uniformity.
    print(json.dumps(kb_schema(), indent=2))
    return 0


def _read_grammar(path: str):
    from .grammar import parse_grammar
    from .textfiles import read_text
    text = read_text(path, "grammar file")
    if len(text.encode("utf-8", "surrogatepass")) > MAX_GRAMMAR_BYTES:
        from .errors import InputError
        raise InputError(f"grammar too big (more than {MAX_GRAMMAR_BYTES} bytes)", path)
    grammar = parse_grammar(text, path)
    symbols = sum(len(rhs) + 1 for alts in grammar.productions.values() for rhs in alts)
    if symbols > MAX_GRAMMAR_SYMBOLS:
        from .errors import InputError
        raise InputError(f"grammar too big ({symbols} symbols; at most {MAX_GRAMMAR_SYMBOLS})",
                         path)
    return grammar


def _grammar_dict(grammar) -> dict:
    return {"start": grammar.start,
            "productions": {k: [list(r) for r in v] for k, v in grammar.productions.items()}}


def _kb_from_grammar(args) -> int:
    from .grammar import grammar_to_kb
    from .kbload import dump_kb_dict
    with time_limit(args.max_seconds, f"kb from-grammar {args.grammar}"):
        grammar = _read_grammar(args.grammar)
        name = args.name or os.path.splitext(os.path.basename(args.grammar))[0]
        kb = grammar_to_kb(grammar, name=name)
        text = dump_kb_dict(kb) if args.out or not args.json else None
    if args.out:
        write_text(args.out, text)
    if args.json:
        print_json({"grammar": args.grammar, "file": args.out, "name": name,
                    "concepts": len(kb["concepts"]), "kb": kb})
    elif not args.out:
        sys.stdout.write(text)
    return 0


def _kb_to_grammar(args) -> int:
    from . import api
    from .grammar import format_grammar, knowledge_base_to_grammar
    with time_limit(args.max_seconds, f"kb to-grammar {args.file}"):
        kb = api.load_kb(args.file, modules=args.module or ())
        grammar = knowledge_base_to_grammar(kb)
        text = format_grammar(grammar)
    if args.out:
        write_text(args.out, text + "\n")
    if args.json:
        print_json({"kb": kb.name, "file": args.out, **_grammar_dict(grammar)})
    elif not args.out:
        print(text)
    return 0


def _write_search_outputs(result, args, files: list) -> None:
    from .export import instance_tree_dot, result_to_dict, search_tree_dot, write_dot
    best = result.best
    roots = best.roots if best else ()
    if args.out:
        out_dir(args.out)
        files.extend(write_dot(search_tree_dot(result), os.path.join(args.out, "search_tree.dot")))
        files.extend(write_dot(instance_tree_dot(roots), os.path.join(args.out, "instances.dot")))
        path = os.path.join(args.out, "result.json")
        files.append(path)
        write_text(path, json_text({**result_to_dict(result), "files": files}) + "\n")
    if getattr(args, "dot", None):
        files.extend(write_dot(search_tree_dot(result), args.dot))
    if getattr(args, "instances_dot", None):
        files.extend(write_dot(instance_tree_dot(roots), args.instances_dot))


def _parse_tokens(args) -> int:
    from . import api
    from .export import result_to_dict
    from .instances import bracketed, to_text
    kb = api.load_kb(args.kb, modules=args.module or ())
    tokens = [t for tok in args.tokens for t in tok.split()]
    if not tokens:
        raise UsageError("no tokens given")
    result = api.analyze(kb, api.Dataset.from_tokens(tokens), max_nodes=args.max_nodes,
                         max_seconds=args.max_seconds, k_best=args.k_best)
    files: list[str] = []
    _write_search_outputs(result, args, files)
    everything = {f"t{i}" for i in range(len(tokens))}
    accepted = any(len(s.roots) == 1 and kb.is_a(s.roots[0].concept, kb.goal)
                   and s.roots[0].primitives == everything for s in result.solutions)
    if args.json:
        print_json({**result_to_dict(result), "tokens": tokens, "files": files,
                    "accepted": accepted})
    elif accepted:
        for k, sol in enumerate(result.solutions):
            if len(result.solutions) > 1:
                print(f"# solution {k + 1} (cost {sol.cost:g})")
            for root in sol.roots:
                print(to_text(root) if args.tree else bracketed(root))
    else:
        why = "search budget ended" if result.partial else "no interpretation"
        print(f"not accepted ({why})", file=sys.stderr)
    return 0 if accepted else 1


def _reader_options(args) -> dict:
    reader_options = {}
    for item in args.reader_option or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--reader-option: expected KEY=VALUE, not {item!r}")
        reader_options[key.strip()] = value
    if args.camera is not None:
        reader_options["camera"] = args.camera
    if getattr(args, "memory", None) is not None:
        reader_options["memory"] = args.memory
    return reader_options


def _batch_asked(args) -> bool:
    """Batch options, several inputs, a folder or a glob make ``analyze`` a batch."""
    from .batch import is_batch
    return (is_batch(args.input) or args.jobs is not None or args.resume
            or args.scheduler is not None or args.dask is not None)


def _analyze(args) -> int:
    from . import api
    if args.scheduler is not None and args.dask is not None:
        raise UsageError("--scheduler and --dask exclude each other")
    batch = _batch_asked(args)
    if (batch or args.html) and not args.out:
        raise UsageError("a batch and --html need --out DIR" if batch else "--html needs --out DIR")
    if args.html:
        try:
            import jinja2  # noqa: F401
        except ImportError:
            raise UsageError("--html needs Jinja2: pip install 'jinja2>=3.1'") from None
    if args.dask == "local":  # its workers' fork server imports while the KB loads
        from .batchrun import prestart_local_workers
        prestart_local_workers()
    kb = api.load_kb(args.kb, modules=args.module or ())
    reader_options = _reader_options(args)
    options = {"max_nodes": args.max_nodes, "max_seconds": args.max_seconds,
               "k_best": args.k_best, "strategy": args.strategy,
               "variant": getattr(args, "variant", None), "reader_options": reader_options or None}
    if batch:
        from .batchrun import BatchSettings, run_batch
        api.job_options(kb, options)  # a bad --strategy is one line, before any input runs
        jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
        threads = args.threads
        if threads is None:  # a remote cluster's workers keep their own setting
            threads = 0 if args.scheduler else max(1, (os.cpu_count() or 1) // jobs)
        settings = BatchSettings(kb=args.kb, inputs=list(args.input), out=args.out, jobs=jobs,
                                 threads=threads,
                                 resume=args.resume, html=args.html, json=args.json,
                                 scheduler=args.scheduler or args.dask, inputs_by=args.inputs_by,
                                 modules=tuple(args.module or ()),
                                 options={k: v for k, v in options.items() if v is not None})
        return run_batch(settings, kb)
    (input_path,) = args.input
    if args.threads:
        from .batch import limit_threads
        limit_threads(args.threads)
    if args.out:
        out_dir(args.out)
    if not args.json:
        status = api.run_analysis_job(kb, input_path, args.out, as_json=False, options=options)
        _single_html(kb, args)
        return status
    # The KB's job prints its JSON itself; pass it through the one JSON style (version key,
    # indentation) of every command.
    import contextlib
    import io
    import json
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = api.run_analysis_job(kb, input_path, args.out, as_json=True, options=options)
    text = buffer.getvalue()
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    if isinstance(data, dict):
        print_json(data)
    else:
        sys.stdout.write(text)
    _single_html(kb, args)
    return status


def _single_html(kb, args) -> None:
    """``--html`` with one input: report.html next to its result.json."""
    if not args.html:
        return
    import json
    from .htmlreport import write_input_report
    with open(os.path.join(args.out, "result.json"), encoding="utf-8") as fh:
        summary = json.load(fh)
    summary["files"] = [os.path.relpath(f, args.out) for f in summary.get("files", [])] + ["report.html"]
    write_input_report(kb, summary, args.out)


def _add_budget(p, strategy: bool = False) -> None:
    p.add_argument("--max-nodes", type=bounded_int(1), default=None, metavar="N",
                   help="node budget of the search")
    add_max_seconds(p, help="time budget of the search; the result is then flagged partial")
    p.add_argument("--k-best", type=bounded_int(1, 10_000), default=None, metavar="K",
                   help="number of solutions to find")
    add_module(p)
    if strategy:
        p.add_argument("--strategy", default=None, choices=None, metavar="{top-down,bottom-up}",
                       help="the engine's search strategy (default: the KB's)")
        p.add_argument("--variant", default=None,
                       help="one of the KB's control variants (default: each, best result kept)")


def _grammar_budget(p) -> None:
    add_max_seconds(p, default=GRAMMAR_SECONDS,
                    help=f"time budget in seconds (default {GRAMMAR_SECONDS:g}); when it ends "
                         "the command stops with exit 2")


def add_commands(cli) -> None:
    cli.group("kb", "Knowledge bases: list, check, schema, grammar conversion.")
    p = cli.command("list", "List the bundled knowledge bases (usable as --kb NAME).", group="kb")
    add_json(p)
    p.set_defaults(func=_kb_list)

    p = cli.command("check", "Validate a knowledge base file; every error as file:line:col.", group="kb")
    p.add_argument("file", help="KB file or bundled KB name")
    add_module(p)
    add_json(p)
    p.set_defaults(func=_kb_check)

    p = cli.command("schema", "Print the JSON Schema of knowledge base files.", group="kb")
    add_json(p, help="(the schema is JSON already)")
    p.set_defaults(func=_kb_schema)

    p = cli.command("from-grammar", "Make a knowledge base from a context-free grammar (App. C.1).",
                    group="kb")
    p.add_argument("grammar", help="grammar text file: 'LHS -> A B | C' per line")
    add_out(p, "write the KB here (default: stdout)", metavar="KB.yaml", aliases=("--output",))
    p.add_argument("--name", help="name of the KB (default: the file's stem)")
    add_json(p, help="print {grammar, file, name, concepts, kb} as JSON")
    _grammar_budget(p)
    p.set_defaults(func=_kb_from_grammar)

    p = cli.command("to-grammar", "Print the context-free grammar of a knowledge base (App. C.1).",
                    group="kb")
    p.add_argument("file", help="KB file or bundled KB name")
    add_out(p, "write the grammar here (default: stdout)", metavar="GRAMMAR.txt",
            aliases=("--output",))
    add_module(p)
    add_json(p, help="print {kb, file, start, productions} as JSON")
    _grammar_budget(p)
    p.set_defaults(func=_kb_to_grammar)

    p = cli.command("parse-tokens", "Interpret a row of tokens with a KB; exit 1 if not accepted.")
    p.add_argument("tokens", nargs="+", metavar="TOKEN")
    p.add_argument("--kb", required=True, help="KB file or bundled KB name")
    add_json(p)
    p.add_argument("--tree", action="store_true", help="print indented trees instead of brackets")
    add_out(p, "output directory: result.json, search_tree.dot/.svg, instances.dot/.svg",
            metavar="DIR")
    add_alias(p, "--dot", "dot", metavar="FILE.dot")
    add_alias(p, "--instances-dot", "instances_dot", metavar="FILE.dot")
    _add_budget(p)
    p.set_defaults(func=_parse_tokens)

    p = cli.command("analyze", "Analyse inputs (images, regions, scenes, primitives) with a KB; "
                               "several inputs, a folder or a glob make a batch (docs/batch.md).")
    p.add_argument("input", nargs="+", metavar="INPUT",
                   help="input file, folder or glob pattern; the KB's reader decides what a file may be")
    p.add_argument("--kb", required=True, help="KB file or bundled KB name")
    add_out(p, "output directory (results, search tree, pictures)", metavar="DIR")
    add_json(p, help="print the result as JSON on stdout")
    _add_budget(p, strategy=True)
    p.add_argument("--reader-option", action="append", metavar="KEY=VALUE",
                   help="an option of the KB's reader (repeatable)")
    p.add_argument("--camera", metavar="FILE",
                   help="camera calibration for image input (same as --reader-option camera=FILE)")
    p.add_argument("--memory", metavar="FILE",
                   help="a memory of earlier results for the KB's reader (same as --reader-option memory=FILE)")
    g = p.add_argument_group("batches (docs/batch.md, docs/scaling.md)")
    g.add_argument("--jobs", type=bounded_int(1, 1024), default=None, metavar="N",
                   help="worker processes, also of --dask local (default: the CPU count)")
    g.add_argument("--threads", type=bounded_int(1, 1024), default=None, metavar="N",
                   help="threads of each worker's image library (default: the CPU count / --jobs; "
                        "with --scheduler: the workers' own)")
    g.add_argument("--resume", action="store_true",
                   help="skip inputs whose result folder in --out is complete")
    g.add_argument("--html", action="store_true",
                   help="write report.html per input and index.html per batch")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on the Dask distributed cluster of this scheduler (extra 'dask')")
    g.add_argument("--dask", choices=("local",), default=None,
                   help="run on a Dask LocalCluster of --jobs workers on this machine")
    g.add_argument("--inputs-by", choices=("auto", "path", "value"), default="auto",
                   help="how inputs reach Dask workers (auto: by path when every worker sees "
                        "the files, else by value)")
    p.set_defaults(func=_analyze)
