"""Reading a mating feature graph from a plan file or from graph JSON (for match, db, stereo)."""
from __future__ import annotations

import json

import networkx as nx

from ernest.errors import InputError
from ernest.textfiles import read_text

from .mfg import graph_from_json, plan_to_graph
from .plans import parse_plan

__all__ = ["read_graph"]


def read_graph(path) -> nx.DiGraph:
    """The mating feature graph in ``path``: node-link JSON (as ``ernest plan graph --json``
    prints it) if the file starts with ``{``, else an assembly sequence plan (docs/plans.md).

    Raises
    ------
    ernest.errors.InputError
        Naming the file: unreadable, empty, no JSON graph, or a plan that does not parse.
    """
    name = str(path)
    text = read_text(path, "plan or graph file")
    if not text.strip():
        raise InputError("empty file (expected a plan or a graph in JSON)", file=name)
    if text.lstrip().startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"not JSON: {exc.msg}", file=name, line=exc.lineno,
                             column=exc.colno) from None
        try:
            return graph_from_json(data)
        except InputError as exc:
            raise InputError(exc.message, file=name) from None
    return plan_to_graph(parse_plan(text, file=name))
