"""The baufix JSON files -- regions.json, truth.json, mating feature graphs -- read and
checked against their JSON Schemas (``baufix_kb/schemas/``, published in ``docs/schemas/``).

Each ``check_*`` function validates the data against its schema and then checks what a
schema cannot say (unique ids, references to existing ids); the first problem is an
:class:`~ernest.errors.InputError` naming the file and the JSON path. Each ``read_*``
function reads the file first (regular files only, size-capped, nesting-limited:
:mod:`ernest.textfiles`).

Examples
--------
>>> check_regions({"regions": [{"id": 1, "label": "BOLT", "center": [1, 2],
...                             "axis": [[0, 0], [2, "4"]]}]}, "r.json")
Traceback (most recent call last):
...
ernest.errors.InputError: r.json: $.regions[0].axis[1][1]: expected a number, got a string
>>> check_graph({"directed": False, "nodes": [], "edges": []}, "g.json")
Traceback (most recent call last):
...
ernest.errors.InputError: g.json: $.directed: expected true, got false
"""
from __future__ import annotations

from ernest.errors import InputError
from ernest.inputschemas import json_path, load_schema, validate
from ernest.textfiles import read_json

__all__ = ["check_regions", "read_regions", "check_truth", "read_truth", "check_graph",
           "read_graph_json", "check_sequence", "read_sequence", "SCHEMAS"]

#: The schema file of each format (``baufix_kb/schemas/``).
SCHEMAS = {"regions": "regions.schema.json", "truth": "truth.schema.json",
           "graph": "graph.schema.json", "sequence": "sequence.schema.json"}


def _schema(kind: str) -> dict:
    return load_schema("baufix_kb", SCHEMAS[kind])


def _unique(items, key, where: str, file, what: str) -> dict:
    """``{str(id): index}``; an error for an id that appears twice (1 and "1" are the same)."""
    seen: dict[str, int] = {}
    for k, item in enumerate(items):
        ident = str(item[key])
        if ident in seen:
            raise InputError(f"{json_path([where, k, key])}: {what} id {item[key]!r} appears twice "
                             f"(first at {json_path([where, seen[ident], key])})", file)
        seen[ident] = k
    return seen


def check_regions(data, file=None) -> dict:
    """``data`` if it is a valid regions.json dict (schema ``regions.schema.json``, unique
    ids, adjacency and clusters naming existing regions)."""
    validate(data, _schema("regions"), file)
    ids = _unique(data["regions"], "id", "regions", file, "region")
    for k, r in enumerate(data["regions"]):
        for j, q in enumerate(r.get("adjacent") or ()):
            if str(q) not in ids:
                raise InputError(f"{json_path(['regions', k, 'adjacent', j])}: unknown region {q!r}", file)
    for k, pair in enumerate(data.get("adjacency") or ()):
        for j, q in enumerate(pair):
            if str(q) not in ids:
                raise InputError(f"{json_path(['adjacency', k, j])}: unknown region {q!r}", file)
    for k, cluster in enumerate(data.get("clusters") or ()):
        for j, q in enumerate(cluster):
            if str(q) not in ids:
                raise InputError(f"{json_path(['clusters', k, j])}: cluster names unknown region {q!r}", file)
    return data


def read_regions(path) -> dict:
    """The checked regions.json dict in ``path``."""
    return check_regions(read_json(path, "regions file"), str(path))


def check_truth(data, file=None) -> dict:
    """``data`` if it is a valid truth.json dict (schema ``truth.schema.json``, unique part ids)."""
    validate(data, _schema("truth"), file)
    _unique(data["parts"], "id", "parts", file, "part")
    return data


def read_truth(path) -> dict:
    """The checked truth.json dict in ``path``."""
    return check_truth(read_json(path, "truth file"), str(path))


def check_graph(data, file=None) -> dict:
    """``data`` if it is a directed simple mating feature graph in node-link JSON (schema
    ``graph.schema.json``, unique vertex ids, edges between existing vertices, no edge
    twice and none from a vertex to itself); returned with ``directed`` and ``multigraph``
    filled in (networkx would otherwise read a file without them as a multigraph)."""
    validate(data, _schema("graph"), file)
    ids = _unique(data["nodes"], "id", "nodes", file, "vertex")
    pairs: dict[tuple, int] = {}
    for k, e in enumerate(data["edges"]):
        for end in ("source", "target"):
            if str(e[end]) not in ids:
                raise InputError(f"{json_path(['edges', k, end])}: unknown vertex {e[end]!r}", file)
        pair = (str(e["source"]), str(e["target"]))
        if pair[0] == pair[1]:
            raise InputError(f"{json_path(['edges', k])}: edge from vertex {e['source']!r} to itself", file)
        if pair in pairs:
            raise InputError(f"{json_path(['edges', k])}: second edge {pair[0]} -> {pair[1]} "
                             f"(first at {json_path(['edges', pairs[pair]])}; multigraphs are not "
                             "mating feature graphs)", file)
        pairs[pair] = k
    return {**data, "directed": True, "multigraph": False}


def read_graph_json(path) -> dict:
    """The checked node-link graph dict in ``path``."""
    return check_graph(read_json(path, "graph file"), str(path))


def check_sequence(data, file=None) -> dict:
    """``data`` if it is a valid sequence truth.json dict (schema ``sequence.schema.json``;
    frames numbered 0, 1, ... in order; actions naming known objects)."""
    validate(data, _schema("sequence"), file)
    for k, f in enumerate(data["frames"]):
        if f["index"] != k:
            raise InputError(f"{json_path(['frames', k, 'index'])}: frame {f['index']} where {k} belongs", file)
    for k, a in enumerate(data["actions"]):
        if a["object"] not in data["objects"]:
            raise InputError(f"{json_path(['actions', k, 'object'])}: unknown object {a['object']!r}", file)
    return data


def read_sequence(path) -> dict:
    """The checked sequence truth.json dict in ``path``."""
    return check_sequence(read_json(path, "sequence truth file"), str(path))
