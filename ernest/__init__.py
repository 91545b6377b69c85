"""ernest: Ernest semantic networks for knowledge-based pattern understanding.

The engine knows no domain: knowledge bases (YAML) name concepts, parts, modalities,
attributes, restrictions and judgments; domain modules supply the functions they name.
"""
from .errors import ErnestError, ExpressionError, InputError, KnowledgeBaseError, UsageError

__version__ = "0.1.0"

__all__ = ["ErnestError", "ExpressionError", "InputError", "KnowledgeBaseError", "UsageError"]
