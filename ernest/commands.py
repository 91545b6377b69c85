"""The engine's own subcommands: ``kb ...``, ``parse-tokens``, ``analyze``."""
from __future__ import annotations

import json
import os
import sys

from . import api
from .errors import InputError, UsageError
from .export import instance_tree_dot, result_to_dict, search_tree_dot, write_dot
from .grammar import format_grammar, grammar_to_kb, knowledge_base_to_grammar, parse_grammar
from .instances import bracketed, to_text
from .textfiles import read_text
from .kbload import bundled_kbs, check_kb_file, dump_kb_dict, kb_schema, resolve_kb_path


def _read_text(path: str) -> str:
    return read_text(path, "grammar file")


def _write_text(path: str, text: str) -> None:
    """Write atomically: a crash never leaves a half-written file in place of a good one."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise InputError(f"cannot write: {exc.strerror or exc}", path) from None


def _kb_list(args) -> int:
    kbs = bundled_kbs()
    if args.json:
        print(json.dumps(kbs, indent=2))
    else:
        for name, path in kbs.items():
            print(f"{name}\t{path}")
    return 0


def _kb_check(args) -> int:
    path = resolve_kb_path(args.file)
    problems = check_kb_file(path, args.module or ())
    if args.json:
        print(json.dumps({"file": path, "ok": not problems,
                          "errors": [{"message": p.message, "file": p.file, "line": p.line,
                                      "column": p.column} for p in problems]}, indent=2))
    for p in problems:
        print(f"ernest: {p}", file=sys.stderr)
    if not problems and not args.json:
        kb = api.load_kb(path, modules=args.module or ())
        print(f"{path}: ok ({len(kb.concepts)} concepts, goal {kb.goal})")
    return 2 if problems else 0


def _kb_schema(args) -> int:
    print(json.dumps(kb_schema(), indent=2))
    return 0


def _kb_from_grammar(args) -> int:
    grammar = parse_grammar(_read_text(args.grammar), args.grammar)
    name = args.name or os.path.splitext(os.path.basename(args.grammar))[0]
    text = dump_kb_dict(grammar_to_kb(grammar, name=name))
    if args.output:
        _write_text(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def _kb_to_grammar(args) -> int:
    kb = api.load_kb(args.file, modules=args.module or ())
    print(format_grammar(knowledge_base_to_grammar(kb)))
    return 0


def _write_search_outputs(result, args, files: list) -> None:
    if getattr(args, "dot", None):
        files.extend(write_dot(search_tree_dot(result), args.dot))
    if getattr(args, "instances_dot", None):
        best = result.best
        files.extend(write_dot(instance_tree_dot(best.roots if best else ()), args.instances_dot))


def _parse_tokens(args) -> int:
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
        out = result_to_dict(result)
        out["tokens"] = tokens
        out["files"] = files
        out["accepted"] = accepted
        print(json.dumps(out, indent=2))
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


def _analyze(args) -> int:
    kb = api.load_kb(args.kb, modules=args.module or ())
    return api.run_analysis_job(kb, args.input, args.out, as_json=args.json,
                                options={"max_nodes": args.max_nodes, "max_seconds": args.max_seconds,
                                         "k_best": args.k_best, "strategy": args.strategy,
                                         "variant": getattr(args, "variant", None)})


def _add_budget(p, strategy: bool = False) -> None:
    p.add_argument("--max-nodes", type=int, default=None, help="node budget of the search")
    p.add_argument("--max-seconds", type=float, default=None, help="time budget of the search")
    p.add_argument("--k-best", type=int, default=None, help="number of solutions to find")
    p.add_argument("--module", action="append", metavar="MODULE",
                   help="extra domain module (dotted name or .py file) the KB may call")
    if strategy:
        p.add_argument("--strategy", default=None, choices=None, metavar="{top-down,bottom-up}",
                       help="the engine's search strategy (default: the KB's)")
        p.add_argument("--variant", default=None,
                       help="one of the KB's control variants (default: each, best result kept)")


def add_commands(cli) -> None:
    cli.group("kb", "Knowledge bases: list, check, schema, grammar conversion.")
    p = cli.command("list", "List the bundled knowledge bases (usable as --kb NAME).", group="kb")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_kb_list)

    p = cli.command("check", "Validate a knowledge base file; every error as file:line:col.", group="kb")
    p.add_argument("file", help="KB file or bundled KB name")
    p.add_argument("--module", action="append", metavar="MODULE", help="extra domain module")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_kb_check)

    p = cli.command("schema", "Print the JSON Schema of knowledge base files.", group="kb")
    p.set_defaults(func=_kb_schema)

    p = cli.command("from-grammar", "Make a knowledge base from a context-free grammar (App. C.1).",
                    group="kb")
    p.add_argument("grammar", help="grammar text file: 'LHS -> A B | C' per line")
    p.add_argument("-o", "--output", help="write the KB here (default: stdout)")
    p.add_argument("--name", help="name of the KB (default: the file's stem)")
    p.set_defaults(func=_kb_from_grammar)

    p = cli.command("to-grammar", "Print the context-free grammar of a knowledge base (App. C.1).",
                    group="kb")
    p.add_argument("file", help="KB file or bundled KB name")
    p.add_argument("--module", action="append", metavar="MODULE", help="extra domain module")
    p.set_defaults(func=_kb_to_grammar)

    p = cli.command("parse-tokens", "Interpret a row of tokens with a KB; exit 1 if not accepted.")
    p.add_argument("tokens", nargs="+", metavar="TOKEN")
    p.add_argument("--kb", required=True, help="KB file or bundled KB name")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--tree", action="store_true", help="print indented trees instead of brackets")
    p.add_argument("--dot", metavar="FILE.dot", help="write the search tree (and SVG) here")
    p.add_argument("--instances-dot", metavar="FILE.dot", help="write the instance tree here")
    _add_budget(p)
    p.set_defaults(func=_parse_tokens)

    p = cli.command("analyze", "Analyse an input (image, regions, scene, primitives) with a KB.")
    p.add_argument("input", help="input file; the KB's reader decides what it may be")
    p.add_argument("--kb", required=True, help="KB file or bundled KB name")
    p.add_argument("--out", default=None, help="output directory (results, search tree, pictures)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    _add_budget(p, strategy=True)
    p.set_defaults(func=_analyze)
