"""Context-free grammars as text, and their equivalence with Ernest knowledge bases (App. C.1).

Grammar text: one production group per line, ``LHS -> A B | C``; ``#`` starts a comment.
A symbol that appears on some left-hand side is a nonterminal, every other symbol a
terminal; the first left-hand side is the start symbol. Several lines may share a
left-hand side; their alternatives are appended in order.

The mapping of App. C.1: every symbol becomes a concept; terminals are primitive concepts
(no parts); each alternative ``n -> a1 ... am`` becomes an ordered modality of ``C(n)``
whose parts are ``C(a1) ... C(am)`` (the adjacency string ``C(a1)·...·C(am)``); the start
symbol becomes the goal (root) concept.

Examples
--------
>>> g = parse_grammar("S -> NP VP\\nNP -> det n | n\\nVP -> v NP")
>>> g.start, g.nonterminals, g.terminals
('S', ('S', 'NP', 'VP'), ('det', 'n', 'v'))
>>> print(format_grammar(g))
S -> NP VP
NP -> det n | n
VP -> v NP
>>> kb_dict_to_grammar(grammar_to_kb(g)) == g
True
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from .errors import InputError, KnowledgeBaseError

_SYMBOL = re.compile(r"[^\s|#]+")


@dataclass(frozen=True)
class Grammar:
    """A context-free grammar ``G = (N, T, P, S)``.

    ``productions`` maps each nonterminal (in order of first appearance) to its
    alternatives, each a tuple of symbols.
    """

    start: str
    productions: dict[str, tuple[tuple[str, ...], ...]] = field(hash=False)

    @property
    def nonterminals(self) -> tuple[str, ...]:
        return tuple(self.productions)

    @property
    def terminals(self) -> tuple[str, ...]:
        seen: dict[str, None] = {}
        for alternatives in self.productions.values():
            for rhs in alternatives:
                for sym in rhs:
                    if sym not in self.productions:
                        seen.setdefault(sym, None)
        return tuple(sorted(seen))

    def __eq__(self, other) -> bool:
        return (isinstance(other, Grammar) and self.start == other.start
                and self.productions == other.productions)


def parse_grammar(text: str, file: str | None = None) -> Grammar:
    """Parse grammar text (see the module docstring); errors name line and column."""
    productions: dict[str, list[tuple[str, ...]]] = {}
    start = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0]
        if not line.strip():
            continue
        if "->" not in line:
            col = len(line) - len(line.lstrip()) + 1
            raise InputError("expected 'LHS -> alternatives'", file, lineno, col)
        lhs_text, rhs_text = line.split("->", 1)
        lhs = lhs_text.split()
        if len(lhs) != 1:
            raise InputError("the left-hand side must be exactly one symbol", file, lineno, 1)
        name = lhs[0]
        if not _SYMBOL.fullmatch(name):
            raise InputError(f"bad symbol {name!r}", file, lineno, line.index(name) + 1)
        if start is None:
            start = name
        offset = len(lhs_text) + 2
        for alt in rhs_text.split("|"):
            symbols = tuple(alt.split())
            if not symbols:
                raise InputError("empty alternative (epsilon productions are not supported)",
                                 file, lineno, offset + 1)
            productions.setdefault(name, []).append(symbols)
            offset += len(alt) + 1
    if start is None:
        raise InputError("the grammar has no productions", file)
    return Grammar(start, {k: tuple(v) for k, v in productions.items()})


def format_grammar(grammar: Grammar) -> str:
    """Canonical text: one line per nonterminal, in order of first appearance."""
    return "\n".join(f"{lhs} -> " + " | ".join(" ".join(rhs) for rhs in alts)
                     for lhs, alts in grammar.productions.items())


def _roles(rhs: tuple[str, ...]) -> list[str]:
    """Role names for the parts of one alternative: the symbol, numbered when repeated."""
    counts: dict[str, int] = {}
    roles = []
    for sym in rhs:
        counts[sym] = counts.get(sym, 0) + 1
        roles.append(sym if counts[sym] == 1 else f"{sym}#{counts[sym]}")
    return roles


def grammar_to_kb(grammar: Grammar, name: str = "grammar") -> dict:
    """The knowledge base of App. C.1 (G ⇒ KBR) as a YAML-ready dict.

    The KB is analysed top-down from its goal with the engine's sequential candidate
    function, so ``ernest parse-tokens`` accepts exactly the words of the grammar.
    """
    concepts: dict[str, dict] = {}
    for lhs, alternatives in grammar.productions.items():
        concepts[lhs] = {"modalities": [
            {"ordered": True,
             "parts": [{"role": role, "concept": sym} for role, sym in zip(_roles(rhs), rhs)]}
            for rhs in alternatives]}
    for t in grammar.terminals:
        concepts[t] = {"primitive": True}
    return {
        "name": name,
        "description": "Generated from a context-free grammar (App. C.1).",
        "goal": grammar.start,
        "control": {"strategy": "top-down", "candidates": "ernest.sequential",
                    "goal_condition": "ernest.all_primitives_used"},
        "concepts": concepts,
    }


def kb_dict_to_grammar(kb: dict) -> Grammar:
    """KBR ⇒ G of App. C.1 for a KB given as a plain dict (parts links only)."""
    concepts = kb.get("concepts") or {}
    goal = kb.get("goal")
    if goal not in concepts:
        raise KnowledgeBaseError(f"goal concept {goal!r} is not defined")
    order = [goal] + [c for c in concepts if c != goal]
    productions: dict[str, tuple[tuple[str, ...], ...]] = {}
    for cname in order:
        mods = concepts[cname].get("modalities") or []
        alts = []
        for mod in mods:
            parts = mod.get("parts") or []
            alts.append(tuple(p if isinstance(p, str) else p["concept"] for p in parts))
        if alts:
            productions[cname] = tuple(alts)
    return Grammar(goal, productions)


def knowledge_base_to_grammar(kb) -> Grammar:
    """KBR ⇒ G for a loaded :class:`ernest.model.KnowledgeBase`."""
    order = [kb.goal] + [c for c in kb.concepts if c != kb.goal]
    productions = {}
    for cname in order:
        concept = kb.concepts[cname]
        alts = tuple(tuple(p.concept for p in m.parts) for m in concept.modalities)
        if alts:
            productions[cname] = alts
    return Grammar(kb.goal, productions)
