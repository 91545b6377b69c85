"""ernest: Ernest semantic networks for knowledge-based pattern understanding.

The engine knows no domain: knowledge bases (YAML) name concepts, parts, modalities,
attributes, restrictions and judgments; domain modules supply the functions they name.

>>> import ernest
>>> ernest.parse_grammar("S -> a S | a").start
'S'
"""
from __future__ import annotations

import importlib
import time as _time
from typing import TYPE_CHECKING

#: when ernest was first imported: a command's time budget counts from here, so that
#: ``--max-seconds`` holds for the whole command, start-up included
STARTED = _time.monotonic()

# Public names and the submodule each lives in. They are imported on first use (PEP 562),
# so ``import ernest.cli`` and ``ernest --help`` do not pay for networkx, numpy and lark.
_EXPORTS = {
    "analysis": ["AnalysisResult", "Candidate", "Context", "Dataset", "Frame", "State", "analyze"],
    "api": ["read_primitives", "run_analysis_job"],
    "errors": ["ErnestError", "ExpressionError", "InputError", "KnowledgeBaseError", "UsageError"],
    "export": ["instance_tree_dot", "result_to_dict", "search_tree_dot", "write_dot"],
    "grammar": ["Grammar", "format_grammar", "grammar_to_kb", "knowledge_base_to_grammar",
                "parse_grammar"],
    "instances": ["Instance", "InstanceVisitor", "Primitive", "bracketed", "conjoin", "to_dict",
                  "to_text", "walk"],
    "kbload": ["load_kb", "loads_kb"],
    "model": ["Concept", "KnowledgeBase", "Modality", "PartLink", "Role"],
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .analysis import AnalysisResult, Candidate, Context, Dataset, Frame, State, analyze
    from .api import read_primitives, run_analysis_job
    from .errors import ErnestError, ExpressionError, InputError, KnowledgeBaseError, UsageError
    from .export import instance_tree_dot, result_to_dict, search_tree_dot, write_dot
    from .grammar import (Grammar, format_grammar, grammar_to_kb, knowledge_base_to_grammar,
                          parse_grammar)
    from .instances import (Instance, InstanceVisitor, Primitive, bracketed, conjoin, to_dict,
                            to_text, walk)
    from .kbload import load_kb, loads_kb
    from .model import Concept, KnowledgeBase, Modality, PartLink, Role


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'ernest' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))


__version__ = "0.1.0"

__all__ = [
    "AnalysisResult", "Candidate", "Concept", "Context", "Dataset", "ErnestError", "ExpressionError",
    "Frame", "Grammar", "InputError", "Instance", "InstanceVisitor", "KnowledgeBase",
    "KnowledgeBaseError", "Modality", "PartLink", "Primitive", "Role", "State", "UsageError",
    "analyze", "bracketed", "conjoin", "format_grammar", "grammar_to_kb", "instance_tree_dot",
    "knowledge_base_to_grammar", "load_kb", "loads_kb", "parse_grammar", "read_primitives",
    "result_to_dict", "run_analysis_job", "search_tree_dot", "to_dict", "to_text", "walk", "write_dot",
]
