"""One exception hierarchy for everything a user can get wrong.

Every error carries, where known, the file, line and column it refers to and prints as
``file:line:col: message`` -- the form editors and compilers use, so the CLI can print it
as its one line on stderr.
"""
from __future__ import annotations


class ErnestError(Exception):
    """Base of all errors the user can cause (bad knowledge base, bad input, bad option).

    Parameters
    ----------
    message : str
        What is wrong, in words.
    file, line, column : optional
        Where it is wrong; ``line`` and ``column`` count from 1.

    Examples
    --------
    >>> str(ErnestError("undefined concept 'X'", file="kb.yaml", line=3, column=9))
    "kb.yaml:3:9: undefined concept 'X'"
    """

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 column: int | None = None):
        super().__init__(message)
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.column = column

    def location(self) -> str:
        parts = [p for p in (self.file, self.line, self.column) if p is not None]
        return ":".join(str(p) for p in parts)

    def __str__(self) -> str:
        where = self.location()
        return f"{where}: {self.message}" if where else self.message


class KnowledgeBaseError(ErnestError):
    """A knowledge base file is malformed or inconsistent."""


class ExpressionError(KnowledgeBaseError):
    """An expression in a knowledge base does not parse or cannot be evaluated."""


class InputError(ErnestError):
    """Data given to an analysis or a command is unreadable or malformed."""


class UsageError(ErnestError):
    """A command line option or argument is wrong."""
