"""ernest: Ernest semantic networks for knowledge-based pattern understanding.

The engine knows no domain: knowledge bases (YAML) name concepts, parts, modalities,
attributes, restrictions and judgments; domain modules supply the functions they name.

>>> import ernest
>>> ernest.parse_grammar("S -> a S | a").start
'S'
"""
import time as _time

#: when ernest was first imported: a command's time budget counts from here, so that
#: ``--max-seconds`` holds for the whole command, start-up included
STARTED = _time.monotonic()

from .analysis import AnalysisResult, Candidate, Context, Dataset, Frame, State, analyze
from .api import read_primitives, run_analysis_job
from .errors import ErnestError, ExpressionError, InputError, KnowledgeBaseError, UsageError
from .export import instance_tree_dot, result_to_dict, search_tree_dot, write_dot
from .grammar import Grammar, format_grammar, grammar_to_kb, knowledge_base_to_grammar, parse_grammar
from .instances import Instance, InstanceVisitor, Primitive, bracketed, conjoin, to_dict, to_text, walk
from .kbload import load_kb, loads_kb
from .model import Concept, KnowledgeBase, Modality, PartLink, Role

__version__ = "0.1.0"

__all__ = [
    "AnalysisResult", "Candidate", "Concept", "Context", "Dataset", "ErnestError", "ExpressionError",
    "Frame", "Grammar", "InputError", "Instance", "InstanceVisitor", "KnowledgeBase",
    "KnowledgeBaseError", "Modality", "PartLink", "Primitive", "Role", "State", "UsageError",
    "analyze", "bracketed", "conjoin", "format_grammar", "grammar_to_kb", "instance_tree_dot",
    "knowledge_base_to_grammar", "load_kb", "loads_kb", "parse_grammar", "read_primitives",
    "result_to_dict", "run_analysis_job", "search_tree_dot", "to_dict", "to_text", "walk", "write_dot",
]
