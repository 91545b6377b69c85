"""The engine's own subcommands: ``kb``, ``parse-tokens``, ``analyze``."""
from __future__ import annotations

import json
import sys
from importlib import resources


def bundled_kbs() -> dict[str, str]:
    """Names and paths of the knowledge bases shipped in the ``knowledge_bases`` package."""
    try:
        root = resources.files("knowledge_bases")
    except ModuleNotFoundError:
        return {}
    return {p.name[:-5]: str(p) for p in sorted(root.iterdir(), key=lambda p: p.name)
            if p.name.endswith(".yaml")}


def _kb_list(args) -> int:
    kbs = bundled_kbs()
    if args.json:
        print(json.dumps(kbs, indent=2))
    else:
        for name, path in kbs.items():
            print(f"{name}\t{path}")
    return 0


def add_commands(cli) -> None:
    cli.group("kb", "Knowledge bases: list, check, schema, grammar conversion.")
    p = cli.command("list", "List the bundled knowledge bases (usable as --kb NAME).", group="kb")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_kb_list)
