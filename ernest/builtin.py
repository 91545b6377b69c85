"""Generic functions every knowledge base may name as ``ernest.<function>``.

They know rows and sets of primitives, never a domain.
"""
from __future__ import annotations

from .state import Candidate


def sequential(ctx):
    """Candidate hook for primitives in a row (tokens): the first primitive of the row that
    no instance explains yet -- the next token, for a top-down left-to-right analysis."""
    used = ctx.state.used
    for pid in ctx.order:
        if pid not in used:
            return [Candidate(pid)]
    return []


def all_primitives_used(ctx):
    """Goal condition: one finished tree of the goal concept explains every primitive."""
    s = ctx.state
    return (len(s.roots) == 1 and ctx.kb.is_a(s.roots[0].concept, ctx.kb.goal)
            and len(s.used) == len(ctx.primitives))


def all_primitives_examined(ctx):
    """Goal condition: every primitive was examined (used, or looked at and given up)."""
    s = ctx.state
    return len(s.used | s.examined) == len(ctx.primitives)


def unexamined_in_order(ctx):
    """Start hook: every primitive not examined yet, in input order."""
    s = ctx.state
    return [Candidate(pid) for pid in ctx.order if pid not in s.examined and pid not in s.used]


# they look at nothing but the primitives a state has used: the chart may share their work
sequential.context_free = True
unexamined_in_order.context_free = True

FUNCTIONS = {
    "sequential": sequential,
    "all_primitives_used": all_primitives_used,
    "all_primitives_examined": all_primitives_examined,
    "unexamined_in_order": unexamined_in_order,
}
