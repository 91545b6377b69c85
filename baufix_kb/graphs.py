"""Reading a mating feature graph from a plan file or from graph JSON (for match, db, stereo)."""
from __future__ import annotations

import networkx as nx

from ernest.errors import InputError
from ernest.textfiles import loads_json, read_text

from .jsonfiles import check_graph
from .mfg import graph_from_json, plan_to_graph
from .plans import parse_plan

__all__ = ["read_graph"]


def read_graph(path) -> nx.DiGraph:
    """The mating feature graph in ``path``: node-link JSON (as ``ernest plan graph --json``
    prints it) if the file starts with ``{``, else an assembly sequence plan (docs/plans.md).

    Raises
    ------
    ernest.errors.InputError
        Naming the file: unreadable (or not a regular file, or too large), empty, a JSON
        graph that breaks ``graph.schema.json`` (with its JSON path), or a plan that does
        not parse.
    """
    name = str(path)
    text = read_text(path, "plan or graph file")
    if not text.strip():
        raise InputError("empty file (expected a plan or a graph in JSON)", file=name)
    if text.lstrip().startswith("{"):
        data = check_graph(loads_json(text, name), name)
        try:
            return graph_from_json(data)
        except InputError as exc:
            raise InputError(exc.message, file=name) from None
    return plan_to_graph(parse_plan(text, file=name))
