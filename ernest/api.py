"""The Python front door: the same operations the CLI offers, for scripts and notebooks.

Examples
--------
>>> import ernest
>>> kb = ernest.loads_kb('''
... name: pair
... goal: P
... control: {candidates: ernest.sequential}
... concepts:
...   P: {parts: [x, y], ordered: true}
...   x: {primitive: true}
...   y: {primitive: true}
... ''')
>>> result = ernest.analyze(kb, ernest.Dataset.from_tokens(["x", "y"]))
>>> result.accepted, ernest.bracketed(result.best.root)
(True, 'P(x y)')
"""
from __future__ import annotations

import json
import os
from typing import Any

from .analysis import AnalysisResult, Candidate, Context, Dataset, analyze
from .errors import InputError
from .export import instance_tree_dot, result_to_dict, search_tree_dot, write_dot
from .instances import Instance, Primitive
from .kbload import load_kb, loads_kb
from .model import KnowledgeBase
from .yamlmarks import load_yaml

__all__ = ["load_kb", "loads_kb", "analyze", "Dataset", "Primitive", "Instance", "Candidate",
           "Context", "AnalysisResult", "read_primitives", "run_analysis_job"]


def read_primitives(path: str) -> Dataset:
    """The generic input format: a JSON or YAML file ``{"primitives": [{"id", "concept",
    ...data}], "meta": {...}}`` (documented in docs/kb-format.md)."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {getattr(exc, 'strerror', None) or exc}", path) from None
    data, marks = load_yaml(text, path)  # YAML is a superset of JSON
    if not isinstance(data, dict) or not isinstance(data.get("primitives"), list):
        raise InputError("expected a mapping with a list 'primitives'", path, 1, 1)
    prims = []
    for k, item in enumerate(data["primitives"]):
        if not isinstance(item, dict) or "id" not in item or "concept" not in item:
            raise marks.error(InputError, "each primitive needs 'id' and 'concept'", ("primitives", k))
        rest = {key: v for key, v in item.items() if key not in ("id", "concept")}
        prims.append(Primitive(str(item["id"]), str(item["concept"]), rest))
    ids = [p.id for p in prims]
    if len(set(ids)) != len(ids):
        raise InputError("primitive ids must be unique", path)
    return Dataset(prims, dict(data.get("meta") or {}), source=path)


def _call_hook(kb: KnowledgeBase, name: str, *args):
    """Call a KB-level hook with its ``args``; a reader or report function with a ``kb``
    parameter gets the KB as well."""
    import inspect
    comp = kb.hooks[name]
    extra = dict(comp.args)
    try:
        if name in ("reader", "report") and "kb" in inspect.signature(comp.function).parameters:
            extra["kb"] = kb
    except (TypeError, ValueError):  # builtins without a signature
        pass
    return comp.function(*args, **extra)


def run_analysis_job(kb: KnowledgeBase, input_path: str, out_dir: str | None,
                     as_json: bool = False, options: dict[str, Any] | None = None) -> int:
    """What ``ernest analyze`` does: read the input (the KB's ``reader`` hook, else
    :func:`read_primitives`), analyse, write the outputs (the KB's ``report`` hook, else
    ``result.json``, ``search_tree.dot``/``.svg``, ``instances.dot``), print a summary.
    A KB may take the whole job over with a ``job`` hook. Returns the exit status."""
    options = {k: v for k, v in (options or {}).items() if v is not None}
    if "job" in kb.hooks:
        return int(_call_hook(kb, "job", kb, input_path, out_dir, as_json, options))
    if not os.path.exists(input_path):
        raise InputError("no such file", input_path)
    dataset = _call_hook(kb, "reader", input_path) if "reader" in kb.hooks else read_primitives(input_path)
    result = analyze(kb, dataset, **options)
    summary = result_to_dict(result)
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)
        files = write_dot(search_tree_dot(result), os.path.join(out_dir, "search_tree.dot"))
        best = result.best
        files += write_dot(instance_tree_dot(best.roots if best else ()),
                           os.path.join(out_dir, "instances.dot"))
        if "report" in kb.hooks:
            summary.update(_call_hook(kb, "report", result, out_dir) or {})
        summary["files"] = files + [os.path.join(out_dir, "result.json")]
        with open(os.path.join(out_dir, "result.json"), "w", encoding="utf-8") as fh:
            json.dump(summary, fh, indent=2)
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        from .instances import to_text
        best = result.best
        status = "interpretation found" if result.accepted else "no interpretation"
        print(f"{kb.name}: {status} ({result.reason}, {result.stats['expanded']} nodes expanded)")
        for root in (best.roots if best else ()):
            print(to_text(root))
    return 0 if result.accepted else 1
