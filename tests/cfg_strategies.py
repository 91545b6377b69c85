"""Hypothesis strategies for random epsilon-free grammars (shared by tests and benchmarks)."""
from __future__ import annotations

import random

from hypothesis import strategies as st

from ernest.grammar import Grammar

TERMINALS = ("a", "b", "c")


def random_grammar(rng: random.Random, n_nonterminals: int = 3, max_alts: int = 3,
                   max_len: int = 3, terminals=TERMINALS) -> Grammar:
    names = [f"N{i}" for i in range(n_nonterminals)]
    symbols = names + list(terminals)
    productions = {}
    for n in names:
        alts = []
        for _ in range(rng.randint(1, max_alts)):
            alts.append(tuple(rng.choice(symbols) for _ in range(rng.randint(1, max_len))))
        # at least one alternative of terminals only keeps most nonterminals productive
        if rng.random() < 0.7:
            alts.append(tuple(rng.choice(terminals) for _ in range(rng.randint(1, 2))))
        productions[n] = tuple(dict.fromkeys(alts))
    return Grammar(names[0], productions)


@st.composite
def grammars(draw):
    seed = draw(st.integers(0, 10 ** 9))
    n = draw(st.integers(1, 4))
    return random_grammar(random.Random(seed), n_nonterminals=n)


def token_strings(max_len: int = 8):
    return st.lists(st.sampled_from(TERMINALS), min_size=1, max_size=max_len)


def lark_accepts(grammar: Grammar, tokens) -> bool:
    """Oracle: lark's Earley parser on the grammar, tokens separated by spaces."""
    import lark
    lines = []
    for lhs, alts in grammar.productions.items():
        rule = lhs.lower()
        rhs = " | ".join(" ".join(s.lower() if s in grammar.productions else f'"{s}"' for s in alt)
                         for alt in alts)
        lines.append(f"{rule}: {rhs}")
    lines.append("%ignore \" \"")
    parser = lark.Lark("\n".join(lines), start=grammar.start.lower(), parser="earley",
                       lexer="dynamic")
    try:
        parser.parse(" ".join(tokens))
        return True
    except lark.exceptions.LarkError:
        return False


def sample_word(grammar: Grammar, rng: random.Random, max_len: int = 8, tries: int = 20):
    """A word of the grammar from a random derivation (None if none found quickly)."""
    for _ in range(tries):
        word, todo, steps = [], [grammar.start], 0
        while todo and len(word) + len(todo) <= max_len and steps < 200:
            sym = todo.pop(0)
            steps += 1
            if sym in grammar.productions:
                todo = list(rng.choice(grammar.productions[sym])) + todo
            else:
                word.append(sym)
        if not todo and word:
            return word
    return None


@st.composite
def grammar_and_word(draw):
    """A grammar and either a word of it (when one is found) or a random string."""
    seed = draw(st.integers(0, 10 ** 9))
    rng = random.Random(seed)
    g = random_grammar(rng, n_nonterminals=rng.randint(1, 4))
    word = sample_word(g, rng) if draw(st.booleans()) else None
    if word is None:
        word = draw(token_strings())
    return g, word


@st.composite
def long_case(draw):
    """A grammar, made ambiguous half of the time (``N0 -> N0 N0``), and a word of it of up
    to 40 tokens or a random string of 12 to 40 tokens (issue 12: the chart's cost)."""
    seed = draw(st.integers(0, 10 ** 9))
    rng = random.Random(seed)
    g = random_grammar(rng, n_nonterminals=rng.randint(2, 4))
    if draw(st.booleans()):
        prods = dict(g.productions)
        prods[g.start] = tuple(dict.fromkeys(prods[g.start] + ((g.start, g.start),)))
        g = Grammar(g.start, prods)
    word = None
    if draw(st.booleans()):
        for _ in range(60):
            w = sample_word(g, rng, 40, tries=1)
            if w and len(w) >= 12:
                word = w
                break
    if word is None:
        word = [rng.choice(TERMINALS) for _ in range(draw(st.integers(12, 40)))]
    return g, word
