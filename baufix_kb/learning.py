"""Learning assembly grammars from examples (thesis 3.1.2, App. A.2).

From an example assembly (a plan), its AND/OR graph is read as a context-free grammar
``G_A`` -- composite nodes are variables ``A1, A2, ...``, objects are terminals, hyperlinks are
productions (3.1.2) -- and generalised in the four steps of the thesis:

1. **Functional layers** (:func:`functional_layers`): every right-hand-side occurrence of a
   symbol ``a`` gets a variable ``f(a)``; ``l -> r1 ... rn`` becomes ``l -> f(r1) ... f(rn)``
   and ``f(a) -> a`` is added.
2. **Functional significance** (:func:`functional_significance`): the mating features of the
   assembly have a function ``ϕ`` in Φ = {BP, MP, NP} and, in each (sub)assembly, a state
   (1: part of an attachment, 0: free). With ``prec(f(a))`` the left-hand side above ``f(a)``
   and ``succ(f(a)) = a``, Φ(f(a)) = {ϕ(f) | f ∈ Σ₁(prec(f(a))) ∩ Σ₀(succ(f(a)))}: the
   functions of the features that change state when ``a`` is put into its parent. The
   variable is renamed after that set: ``BOLT-PART`` ({BP}), ``MISC-PART`` ({MP}),
   ``NUT-PART`` ({NP}), ``MISC-NUT-PART`` ({MP, NP}, A.2), and generally the functions'
   names joined by ``-``.
3. **Extrapolation to object types** (:func:`object_types`): ``BOLT1`` becomes ``BOLT``.
4. **Recursion** (:func:`introduce_recursion`): every ``Ai`` becomes ``ASSEMBLY`` (the
   start symbol); a run ``b b ... b`` of one symbol on a right-hand side becomes one ``b``,
   and for every ``b -> d`` a production ``b -> d b`` is added.

The grammars of several examples are united (after step 3) before step 4
(:func:`learn_grammar`). Φ is evaluated per occurrence (``prec`` is the left-hand side of
the production the occurrence is in), which is the thesis' definition wherever a symbol has
one predecessor, and well defined where it has several.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

from ernest.errors import InputError
from ernest.andor import tree_counts
from ernest.grammar import Grammar, format_grammar, grammar_to_kb

from .andor import andor_graph
from .chains import FUNCTION_ORDER, Assembly, Subassembly, assembly_from_plan

__all__ = ["START", "FUNCTION_NAMES", "function_variable", "mating_features",
           "feature_states", "and_or_grammar", "functional_layers", "functional_significance",
           "object_types", "introduce_recursion", "unite", "learn_grammar",
           "learn_grammar_from_files", "write_grammar_kb", "sort_grammar", "significance",
           "structure_words"]

START = "ASSEMBLY"
#: Words naming the functions in variable names.
FUNCTION_NAMES = {"BP": "BOLT", "MP": "MISC", "NP": "NUT"}


def function_variable(functions: Iterable[str]) -> str:
    """The name of the variable for a set of functions (3.1.2, A.2).

    >>> function_variable({"NP"}), function_variable({"NP", "MP"})
    ('NUT-PART', 'MISC-NUT-PART')
    """
    fs = sorted(set(functions), key=lambda f: (FUNCTION_ORDER.index(f)
                                               if f in FUNCTION_ORDER else 99, f))
    if not fs:
        return "NO-PART"
    return "-".join(FUNCTION_NAMES.get(f, f) for f in fs) + "-PART"


# ----------------------------------------------------------------- mating features

def mating_features(assembly: Assembly) -> dict[tuple[str, int], tuple[str, str]]:
    """The set F_S of the assembly's mating features: ``(object, k) -> (object, ϕ)``.

    A bolt's thread is represented by as many features as objects it carries (3.1.2,
    footnote 4), every hole of a bar, ring, felly or socket is a misc feature (MP) and every
    threaded hole of a cube or rhomb-nut a nut feature (NP).
    """
    features = {}
    for o in assembly.objects:
        phi = assembly.function(o)
        n = len(assembly.chains.get(o, (o,))) - 1 if phi == "BP" else assembly.holes.get(o, 0)
        for k in range(1, n + 1):
            features[(o, k)] = (o, phi)
    return features


def feature_states(sub: Subassembly, assembly: Assembly) -> dict[tuple[str, int], int]:
    """σ_a for a (sub)assembly ``a``: each feature of its objects is 1 if it takes part in
    an attachment within ``a``, else 0."""
    states = {}
    on_bolt = {c[0]: c for c in sub.chains}
    attached = {(c[0], o) for c in sub.chains for o in c[1:]}
    for (o, k), (_o, phi) in mating_features(assembly).items():
        if o not in sub.objects:
            continue
        if phi == "BP":
            states[(o, k)] = int(k <= len(on_bolt.get(o, (o,))) - 1)
        else:
            bolt = next((b for (b, x), att in assembly.slots.items()
                         if x == o and att.hole == k), None)
            states[(o, k)] = int(bolt is not None and (bolt, o) in attached)
    return states


def significance(parent: Subassembly, child: Subassembly, assembly: Assembly) -> frozenset:
    """Φ(f(a)) = {ϕ(f) | f ∈ Σ₁(prec) ∩ Σ₀(succ)} for ``child`` put into ``parent``."""
    features = mating_features(assembly)
    sp, sc = feature_states(parent, assembly), feature_states(child, assembly)
    return frozenset(features[f][1] for f, s in sc.items() if s == 0 and sp.get(f) == 1)


# ----------------------------------------------------------------- the four steps

def and_or_grammar(assembly: Assembly) -> tuple[Grammar, dict[str, Subassembly]]:
    """The grammar G_A of an assembly's AND/OR graph (3.1.2, Fig. 3.4).

    Returns the grammar (variables ``A1`` for the whole assembly, then ``A2, ...`` in
    breadth-first order; terminals the object names) and the map from symbols to the
    subassemblies they stand for.

    Examples
    --------
    >>> from baufix_kb.chains import assembly_from_chains
    >>> g, _ = and_or_grammar(assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]]))
    >>> print(format_grammar(g))
    A1 -> BOLT1 BAR1 A2 | BOLT2 A3
    A2 -> BOLT2 CUBE1
    A3 -> BOLT1 BAR1 CUBE1
    """
    g = andor_graph(assembly)
    root = assembly.whole()
    alive = tree_counts(g, root)  # dead ends (no structure) contribute no productions
    names: dict[Subassembly, str] = {}
    queue = [root]
    names[root] = "A1"
    productions: dict[str, list[tuple[str, ...]]] = {}
    i = 0
    while i < len(queue):
        sub = queue[i]
        i += 1
        alts = []
        for h in sorted(g.successors(sub), key=lambda h: h.index):
            if not all(alive[s] for s in g.nodes[h]["successors"]):
                continue
            rhs = []
            for s in g.nodes[h]["successors"]:
                if s.elementary:
                    rhs.append(next(iter(s.objects)))
                else:
                    if s not in names:
                        names[s] = f"A{len(names) + 1}"
                        queue.append(s)
                    rhs.append(names[s])
            alts.append(tuple(rhs))
        productions[names[sub]] = alts
    symbols = {v: k for k, v in names.items()}
    for o in assembly.objects:
        symbols[o] = Subassembly(frozenset({o}))
    return Grammar("A1", {k: tuple(v) for k, v in productions.items() if v}), symbols


def functional_layers(grammar: Grammar) -> Grammar:
    """Step 1: ``l -> r1 ... rn`` becomes ``l -> f(r1) ... f(rn)``, and ``f(a) -> a`` is
    added for every symbol ``a`` on a right-hand side (3.1.2, Fig. 3.5).

    >>> from ernest.grammar import parse_grammar
    >>> g = functional_layers(parse_grammar("A1 -> BOLT2 A2\\nA2 -> BOLT1 CUBE1"))
    >>> print(format_grammar(g))
    A1 -> f(BOLT2) f(A2)
    A2 -> f(BOLT1) f(CUBE1)
    f(BOLT2) -> BOLT2
    f(A2) -> A2
    f(BOLT1) -> BOLT1
    f(CUBE1) -> CUBE1
    """
    productions: dict[str, list[tuple[str, ...]]] = {}
    layer: dict[str, list[tuple[str, ...]]] = {}
    for lhs, alts in grammar.productions.items():
        for rhs in alts:
            for a in rhs:
                layer.setdefault(f"f({a})", [(a,)])
            productions.setdefault(lhs, []).append(tuple(f"f({a})" for a in rhs))
    productions.update(layer)
    return Grammar(grammar.start, {k: tuple(v) for k, v in productions.items()})


def _layer_symbol(s: str) -> str | None:
    return s[2:-1] if s.startswith("f(") and s.endswith(")") else None


def functional_significance(grammar: Grammar, symbols: dict[str, Subassembly],
                            assembly: Assembly) -> Grammar:
    """Step 2: replace each ``f(a)`` by the name of Φ(f(a)) (``BOLT-PART``, ...).

    Φ is evaluated per occurrence, ``prec(f(a))`` being the left-hand side ``l`` of the
    production ``l -> ... f(a) ...``; if ``a`` has several predecessors giving different
    sets, each occurrence takes its own, and ``f(a) -> a`` is kept for each of them.
    """
    productions: dict[str, list[tuple[str, ...]]] = {}

    def add(lhs, rhs):
        bucket = productions.setdefault(lhs, [])
        if rhs not in bucket:
            bucket.append(rhs)
    for lhs, alts in grammar.productions.items():
        if _layer_symbol(lhs) is not None:
            continue
        for rhs in alts:
            new = []
            for s in rhs:
                a = _layer_symbol(s)
                if a is None:
                    new.append(s)
                    continue
                v = function_variable(significance(symbols[lhs], symbols[a], assembly))
                new.append(v)
                add(v, (a,))
            add(lhs, tuple(new))
    return Grammar(grammar.start, {k: tuple(v) for k, v in productions.items()})


def object_types(grammar: Grammar, assembly: Assembly) -> Grammar:
    """Step 3: terminals naming objects (``BOLT1``) become object types (``BOLT``)."""
    def t(s):
        return assembly.types.get(s, s) if s not in grammar.productions else s
    productions: dict[str, list[tuple[str, ...]]] = {}
    for lhs, alts in grammar.productions.items():
        for rhs in alts:
            new = tuple(t(s) for s in rhs)
            bucket = productions.setdefault(lhs, [])
            if new not in bucket:
                bucket.append(new)
    return Grammar(grammar.start, {k: tuple(v) for k, v in productions.items()})


def _assembly_variables(grammar: Grammar) -> Grammar:
    """Every assembly variable ``Ai`` becomes ``ASSEMBLY`` (first half of step 4)."""
    def r(s):
        return START if s[:1] == "A" and s[1:].isdigit() and s in grammar.productions else s
    productions: dict[str, list[tuple[str, ...]]] = {}
    for lhs, alts in grammar.productions.items():
        for rhs in alts:
            new = tuple(r(s) for s in rhs)
            bucket = productions.setdefault(r(lhs), [])
            if new not in bucket:
                bucket.append(new)
    return Grammar(START, {k: tuple(v) for k, v in productions.items()})


def unite(grammars: Sequence[Grammar]) -> Grammar:
    """The union of grammars with the same start symbol (their productions together)."""
    if not grammars:
        raise InputError("no grammars to unite")
    productions: dict[str, list[tuple[str, ...]]] = {}
    for g in grammars:
        for lhs, alts in g.productions.items():
            bucket = productions.setdefault(lhs, [])
            for rhs in alts:
                if rhs not in bucket:
                    bucket.append(rhs)
    return Grammar(grammars[0].start, {k: tuple(v) for k, v in productions.items()})


def introduce_recursion(grammar: Grammar) -> Grammar:
    """Step 4 (second half): a run ``b b ... b`` on a right-hand side becomes ``b``, and for
    every production ``b -> d`` of such a ``b`` a production ``b -> d b`` is added."""
    repeated: set[str] = set()
    productions: dict[str, list[tuple[str, ...]]] = {}
    for lhs, alts in grammar.productions.items():
        for rhs in alts:
            new: list[str] = []
            for s in rhs:
                if new and new[-1] == s and s in grammar.productions:
                    repeated.add(s)
                    continue
                new.append(s)
            bucket = productions.setdefault(lhs, [])
            if tuple(new) not in bucket:
                bucket.append(tuple(new))
    for b in sorted(repeated):
        for d in list(productions[b]):
            if len(d) == 1:
                rec = (*d, b)
                if rec not in productions[b]:
                    productions[b].append(rec)
    return Grammar(grammar.start, {k: tuple(v) for k, v in productions.items()})


def sort_grammar(grammar: Grammar) -> Grammar:
    """Canonical order: the start symbol, then the part variables by their functions
    (BOLT-, MISC-, NUT-, then composite ones); alternatives shortest first, then by name."""
    def key(v):
        if v == grammar.start:
            return (0, 0, v)
        fs = v[:-5].split("-") if v.endswith("-PART") else [v]
        order = {name: i for i, name in enumerate(FUNCTION_NAMES.values())}
        return (1, len(fs), tuple(order.get(f, 9) for f in fs), v)
    prods = {v: tuple(sorted(grammar.productions[v], key=lambda r: (len(r), r)))
             for v in sorted(grammar.productions, key=key)}
    return Grammar(grammar.start, prods)


def _typed_grammar(assembly: Assembly) -> Grammar:
    """Steps 1-3 and the assembly variable of step 4 for one example."""
    g, symbols = and_or_grammar(assembly)
    if not g.productions:
        raise InputError("the example has no composite structure to learn from")
    g = functional_layers(g)
    g = functional_significance(g, symbols, assembly)
    g = object_types(g, assembly)
    return _assembly_variables(g)


def learn_grammar(examples: Iterable[Assembly]) -> Grammar:
    """The assembly grammar learned from one or more example assemblies (3.1.2).

    Examples
    --------
    The assembly of Fig. 3.4 yields the grammar of Fig. 3.8:

    >>> from baufix_kb.chains import assembly_from_chains
    >>> a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]])
    >>> print(format_grammar(learn_grammar([a])))
    ASSEMBLY -> BOLT-PART NUT-PART | BOLT-PART MISC-PART NUT-PART
    BOLT-PART -> BOLT
    MISC-PART -> BAR
    NUT-PART -> ASSEMBLY | CUBE
    """
    grammars = [_typed_grammar(a) for a in examples]
    if not grammars:
        raise InputError("no example plans given")
    return sort_grammar(introduce_recursion(unite(grammars)))


def learn_grammar_from_files(paths: Sequence[str]) -> tuple[Grammar, str]:
    """Read example plans, learn their grammar; return it and its text (with a header)."""
    from .plans import read_plan
    assemblies = []
    for p in paths:
        try:
            assemblies.append(assembly_from_plan(read_plan(p)))
        except InputError as exc:
            if exc.file is None:
                exc.file = str(p)
            raise
    g = learn_grammar(assemblies)
    header = "# assembly grammar learned from " + ", ".join(Path(p).name for p in paths)
    return g, header + "\n" + format_grammar(g)


def write_grammar_kb(grammar: Grammar, path, name: str = "learned-assembly-grammar") -> None:
    """Write the grammar as an Ernest knowledge base (App. C.1) in YAML."""
    from ernest.kbload import dump_kb_dict
    try:
        Path(path).write_text(dump_kb_dict(grammar_to_kb(grammar, name=name)), encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=str(path)) from None


def structure_words(assembly: Assembly, limit: int | None = None) -> Iterable[list[str]]:
    """The words (object types, left to right) of the assembly's structures."""
    from .andor import iter_structures, structure_word
    g = andor_graph(assembly)
    for i, t in enumerate(iter_structures(g)):
        if limit is not None and i >= limit:
            return
        yield structure_word(t, assembly)

