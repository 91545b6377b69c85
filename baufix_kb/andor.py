"""AND/OR graphs of bolted assemblies and their syntactic structures (thesis 2.3, 4.1).

The nodes of the AND/OR graph of an assembly are its subassemblies (shared when equal);
each hyperlink is the decomposition obtained by loosening one chain (Fig. 4.2). Its trees
are the syntactic structures of the assembly -- the assembly trees of sequence planning and
the words of the assembly's context-free language (3.1.2). They are counted by memoisation
over the graph (:func:`count_structures`) and enumerated lazily (:func:`iter_structures`),
each written as a high-level assembly sequence plan (:func:`structure_plan`, Fig. 3.18).
"""
from __future__ import annotations

from collections import Counter
from itertools import chain as _chain
from typing import Iterator

import networkx as nx

from ernest import andor as core
from ernest.errors import InputError

from .chains import (BOLT_TYPES, NUT_TYPES, Assembly, Decomposition, Subassembly, decompositions,
                     format_subassembly)

_flat = _chain.from_iterable

__all__ = ["andor_graph", "count_structures", "count_structures_within", "canonical_subassembly",
           "iter_structures", "structure_plan",
           "structure_word", "structure_decompositions", "structure_to_plan", "assembly_plan", "andor_dot", "ROLE_NAMES"]

#: The ``fnct`` of a complex part in a plan (4.2.3), by the functions it contributes.
ROLE_NAMES = {frozenset({"BP"}): "ComplexBolt", frozenset({"MP"}): "ComplexMisc",
              frozenset({"NP"}): "ComplexNut", frozenset({"MP", "NP"}): "ComplexNut",
              frozenset({"BP", "MP"}): "ComplexBolt"}


def andor_graph(assembly: Assembly) -> nx.DiGraph:
    """The AND/OR graph of ``assembly`` (the algorithm of Fig. 4.2).

    OR vertices are :class:`~baufix_kb.chains.Subassembly` values with a ``label``;
    hyperlink vertices (:class:`ernest.andor.Hyperlink`) carry ``bolt`` (the chain
    loosened) and ``functions`` (per successor, the set of BP/MP/NP it contributes).
    ``G.graph["assembly"]`` is the assembly.

    Examples
    --------
    The assembly of Fig. 3.4 and its AND/OR graph (Fig. 3.4(b)): three composite nodes.

    >>> from baufix_kb.chains import assembly_from_chains
    >>> a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]])
    >>> g = andor_graph(a)
    >>> sorted(d["label"] for n, d in g.nodes(data=True) if d["kind"] == "or" and g.out_degree(n))
    ['BOLT1 < BAR1 < CUBE1', 'BOLT1 < BAR1 < CUBE1, BOLT2 < CUBE1', 'BOLT2 < CUBE1']
    """
    cache: dict[Subassembly, list[Decomposition]] = {}

    def decompose(sub):
        if sub.elementary:
            return None
        ds = cache.setdefault(sub, decompositions(sub, assembly))
        return [d.parts for d in ds]

    g = core.build_andor_graph(assembly.whole(), decompose, label=format_subassembly)
    for sub, ds in cache.items():
        for i, d in enumerate(ds):
            h = core.Hyperlink(sub, i)
            g.nodes[h]["bolt"] = d.bolt
            g.nodes[h]["functions"] = d.functions
    g.graph["assembly"] = assembly
    return g


def count_structures(assembly: Assembly | nx.DiGraph) -> int:
    """The number of syntactic structures (AND/OR trees) of an assembly, exactly.

    Given an assembly, this counts by memoised recursion over its subassemblies encoded as
    bit masks and integer chains -- the same decompositions as
    :func:`~baufix_kb.chains.disassemble`, without building the graph. Subassemblies whose
    chains and order constraints are equal up to renaming the objects (nuts to nuts) share
    one memo entry (:func:`canonical_subassembly`) -- unless, after the first 8000
    subassemblies, under 1 in 8 found such a twin: then the keys are the subassemblies as
    they are (cheaper; the same counts). Given an AND/OR graph, it counts that graph's trees.

    For a budget (a lower bound when it ends) see :func:`count_structures_within`.

    Examples
    --------
    Fig. 3.4: two structures (the words ``BOLT2 BOLT1 BAR1 CUBE1`` and
    ``BOLT1 BAR1 BOLT2 CUBE1``).

    >>> from baufix_kb.chains import assembly_from_chains
    >>> count_structures(assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]]))
    2
    """
    if isinstance(assembly, nx.DiGraph):
        return core.count_trees(assembly)
    return _FastCounter(assembly).count()


def count_structures_within(assembly: Assembly, max_subassemblies: int | None = None
                            ) -> tuple[int, bool]:
    """``(count, exact)``: the number of structures, or, when counting would need more
    than ``max_subassemblies`` distinct subassemblies (a deterministic budget), a lower
    bound of it with ``exact`` False -- subassemblies not reached by then count as having
    no structure, so the sum is at most the true count.

    >>> from baufix_kb.generate import random_assembly
    >>> a = random_assembly(8, seed=3)
    >>> count_structures_within(a)[1], count_structures_within(a, 5)[1]
    (True, False)
    >>> count_structures_within(a, 5)[0] <= count_structures_within(a)[0]
    True
    """
    counter = _FastCounter(assembly, max_subassemblies)
    count = counter.count()
    return count, not counter.exhausted


def canonical_subassembly(chains, orders, is_nut) -> tuple:
    """A key of an integer-coded subassembly (chains and order constraints as tuples of
    object numbers, ``is_nut[o]``) that is equal for subassemblies equal up to renaming.

    Chains are sorted by a renaming-invariant signature (length, and per position whether
    the object is a nut and on how many chains it lies), ties by the chains themselves, and
    the objects renumbered by first occurrence. The key encodes the subassembly exactly, so
    equal keys always mean equal structure counts (sound); isomorphic subassemblies whose
    tied chains are ordered differently may get two keys, which costs only a memo entry.

    >>> nut = [False, True, False, True, False, False]
    >>> canonical_subassembly(((0, 1),), (), nut) == canonical_subassembly(((2, 3),), (), nut)
    True
    >>> canonical_subassembly(((0, 1),), (), nut) == canonical_subassembly(((4, 5),), (), nut)
    False
    """
    occ = Counter(_flat(chains))
    # the per-position signature as one int (nut first, then the occurrences): the same
    # order as the pairs (is_nut, occ), without building a tuple per object
    code = {o: k + 1024 if is_nut[o] else k for o, k in occ.items()}.__getitem__
    ordered = sorted([((len(c), tuple(map(code, c))), c) for c in chains])
    # objects numbered by first occurrence (a dict keeps its insertion order); order
    # constraints lie within the chains' objects
    objs = list(dict.fromkeys(_flat([c for _sig, c in ordered] + list(orders))))
    rename = {o: i for i, o in enumerate(objs)}.__getitem__
    return (tuple([tuple(map(rename, c)) for _sig, c in ordered]),
            tuple(sorted([tuple(map(rename, seq)) for seq in orders])),
            tuple([i for i, o in enumerate(objs) if is_nut[o]]))


_PROBE = 8000  # subassemblies counted before canonical keys may be given up (see below)


class _FastCounter:
    """Counting on integer-coded subassemblies: objects are bit positions, a subassembly is
    the tuple of its chains (tuples of ints, sorted -- by their bolts, as no two chains
    share one) plus its sorted order constraints; the memo is keyed by
    :func:`canonical_subassembly`."""

    def __init__(self, assembly: Assembly, max_subassemblies: int | None = None):
        names = assembly.objects
        index = {o: i for i, o in enumerate(names)}
        self.is_nut = [assembly.types[o] in NUT_TYPES for o in names]
        self.root = (tuple(sorted(tuple(index[o] for o in c)
                                  for c in assembly.chains.values() if len(c) > 1)), ())
        self.memo: dict = {}
        self.known: dict = {}   # subassembly as met -> its count (the memo, by canonical key)
        self.masks: dict = {}
        self.cuts: dict = {}    # chain -> (kept chain or None, its mask), see _cut
        self.budget = max_subassemblies
        self.exhausted = False
        # canonical keys cost about a third of decomposing a subassembly; on assemblies
        # where renaming rarely finds a twin they cost more than they save, so after
        # _PROBE subassemblies with under 1 in 8 found, plain keys are used (deterministic:
        # by counts, not time; a plain key, a pair, never equals a canonical one, a triple)
        self.canonical = True
        self.tried = self.shared = 0

    def mask(self, chain):
        m = self.masks.get(chain)
        if m is None:
            m = 0
            for o in chain:
                m |= 1 << o
            self.masks[chain] = m
        return m

    def _cut(self, c):
        """Loosening chain ``c``: ``None`` if it ends in no nut, else (the chain that stays,
        up to the nut before the last, or None; its mask, or 0)."""
        is_nut = self.is_nut
        if not is_nut[c[-1]]:
            cut = None
        else:
            j = 0
            for i in range(len(c) - 2, 0, -1):
                if is_nut[c[i]]:
                    j = i
                    break
            cut = (c[:j + 1], self.mask(c[:j + 1])) if j else (None, 0)
        self.cuts[c] = cut
        return cut

    def count(self) -> int:
        if not self.root[0]:
            return 1
        return self._count(self.root)

    def _count(self, sub) -> int:
        known = self.known
        value = known.get(sub)  # this very subassembly counted before: one lookup
        if value is not None:
            return value
        memo = self.memo
        if self.canonical:
            key = canonical_subassembly(sub[0], sub[1], self.is_nut)
            value = memo.get(key)
            if value is not None:
                self.shared += 1
                known[sub] = value
                return value
            self.tried += 1
            if self.tried == _PROBE and self.shared * 8 < self.tried:
                self.canonical = False
        else:
            key = sub
        if self.exhausted or (self.budget is not None and len(memo) >= self.budget):
            self.exhausted = True
            return 0  # beyond the budget: counted as nothing (a lower bound)
        total = 0
        count = self._count
        for parts in self._decompositions(*sub):
            prod = 1
            for p in parts:
                if p is not None:  # (elementary objects and lone chains are not parts here)
                    value = known.get(p)
                    prod *= value if value is not None else count(p)
                    if not prod:
                        break
            total += prod
        if not self.exhausted:  # a total cut by the budget is no exact memo entry
            memo[key] = known[sub] = total
        return total

    def _decompositions(self, chains, orders):
        """Each way to loosen one chain of the subassembly: the list of its parts in order
        (bolt part, misc parts, nut part), each ``(chains, orders)`` or ``None`` for an
        elementary object or a single chain without constraints (one structure)."""
        mask, masks, cuts = self.mask, self.masks, self.cuts
        cms = [masks.get(d) or mask(d) for d in chains]
        full = 0
        for m in cms:
            full |= m
        # a part's chains are those whose bolt (first object) it holds
        bolt_bits = [(1 << d[0], d) for d in chains]
        # the components (masks) of the chains before and after each one, once per
        # subassembly: those without chain x are then prefix[x] and suffix[x + 1] merged
        prefix, comps = [[]], []
        for m in cms:
            comps = _merged(comps, m)
            prefix.append(comps)
        suffix, comps = [[]], []
        for m in reversed(cms):
            comps = _merged(comps, m)
            suffix.append(comps)
        suffix.reverse()
        order_masks = [(seq, mask(seq)) for seq in orders]
        for x, c in enumerate(chains):
            cut = cuts[c] if c in cuts else self._cut(c)
            if cut is None:
                continue
            kept, kept_mask = cut
            comps = _merged(prefix[x], *suffix[x + 1], kept_mask)
            # the parts in their order along c: the bolt's, those of the loosened objects
            # as first met, the nut's (objects in no component are elementary parts); c
            # must run through them in this order (a later object in an earlier part fails)
            bolt_bit, nut_bit = 1 << c[0], 1 << c[-1]
            bolt, nut = bolt_bit, nut_bit  # (alone, if in no component)
            for cm in comps:
                if cm & bolt_bit:
                    bolt = cm
                if cm & nut_bit:
                    nut = cm
            if bolt == nut:
                continue
            ordered = [bolt]
            seen = cur = bolt
            seen |= nut
            ok = True
            for o in c[len(kept) if kept else 1:-1]:
                bit = 1 << o
                if cur & bit:
                    continue
                if seen & bit:
                    if nut & bit and cur != nut:
                        cur = nut  # from here on, only the nut's part
                        continue
                    ok = False
                    break
                if cur == nut:
                    ok = False
                    break
                cur = _component(comps, o)
                ordered.append(cur)
                seen |= cur
            # a component off the chain: not one bolt part, misc parts, nut part
            if not ok or seen != full:
                continue
            ordered.append(nut)
            # every order constraint must run through the parts in order too
            if orders and not _all_run_through(orders, ordered):
                continue
            parts = []
            c_mask = cms[x]
            mine_of = bolt_bits.copy()
            mine_of[x] = (1 << c[0], kept) if kept else (0, None)
            for m in ordered:
                if not m & (m - 1):
                    parts.append(None)  # an elementary object
                    continue
                mine = [d for bit, d in mine_of if m & bit]
                sub_orders = []
                rm = c_mask & m  # the objects of c in this part
                if rm & (rm - 1) and (m != bolt or rm != kept_mask):  # (kept implies its own)
                    _add_order(sub_orders, c, m, rm, mine, self.masks)
                for seq, sm in order_masks:
                    rm = sm & m
                    if rm == sm:
                        # whole in the part: no chain of it implies seq, as none of the
                        # parent's did (kept is a prefix of one of them)
                        sub_orders.append(seq)
                    elif rm & (rm - 1):
                        _add_order(sub_orders, seq, m, rm, mine, self.masks)
                if sub_orders:
                    parts.append((tuple(mine), tuple(sorted(set(sub_orders)))))
                elif len(mine) > 1:
                    parts.append((tuple(mine), ()))
                else:
                    parts.append(None)  # one chain alone: one structure
            yield parts


def _add_order(sub_orders: list, seq, m: int, rm: int, mine, masks) -> None:
    """Append ``seq`` restricted to the part of mask ``m`` (``rm``: those objects, two or
    more) unless a chain of the part holds them all in this order (the masks rule out most
    chains before the order is looked at)."""
    restricted = [o for o in seq if m >> o & 1]
    for d in mine:
        if not rm & ~masks[d] and _subsequence(restricted, d):
            return
    sub_orders.append(tuple(restricted))


def _merged(comps: list, *masks: int) -> list:
    """Pairwise disjoint component masks with parts of ``masks`` added, one after the other,
    each joined to every component it meets (``comps`` unchanged; a mask 0 adds nothing).

    >>> _merged([0b0011, 0b1100], 0b0110)
    [15]
    >>> _merged([0b0001], 0b0100, 0, 0b1000)
    [1, 4, 8]
    """
    for m in masks:
        if not m:
            continue
        rest = []
        for cm in comps:
            if cm & m:
                m |= cm
            else:
                rest.append(cm)
        rest.append(m)
        comps = rest
    return comps


def _component(comps: list, o: int) -> int:
    """The mask of the component holding object ``o`` (just its bit if none does)."""
    bit = 1 << o
    for cm in comps:
        if cm & bit:
            return cm
    return bit


def _all_run_through(seqs, ordered: list) -> bool:
    """Every object of each of ``seqs`` lies in one of the masks ``ordered``, in
    non-decreasing position along the sequence."""
    last = len(ordered) - 1
    first = ordered[0]
    for seq in seqs:
        r, m = 0, first
        for o in seq:
            bit = 1 << o
            while not m & bit:
                if r == last:
                    return False  # in an earlier part (or none)
                r += 1
                m = ordered[r]
    return True


def _subsequence(short, long) -> bool:
    it = iter(long)
    return all(x in it for x in short)


def iter_structures(assembly: Assembly | nx.DiGraph) -> Iterator[core.Tree]:
    """The syntactic structures one at a time: the trees of :func:`andor_graph`, in its
    order. Given an assembly, no graph is built: subassemblies are decomposed when first
    reached, so the first structures of a huge assembly come at once."""
    if isinstance(assembly, nx.DiGraph):
        return core.iter_trees(assembly)
    return core.iter_trees_from(assembly.whole(), _Decomposer(assembly))


class _Decomposer:
    """``decompose`` for :mod:`ernest.andor` with the decompositions remembered, so that a
    structure's hyperlinks can be looked up (bolt, functions) without a graph."""

    def __init__(self, assembly: Assembly):
        self.assembly = assembly
        self.cache: dict[Subassembly, list[Decomposition]] = {}

    def decompositions(self, sub: Subassembly) -> list[Decomposition]:
        ds = self.cache.get(sub)
        if ds is None:
            ds = self.cache[sub] = decompositions(sub, self.assembly)
        return ds

    def __call__(self, sub: Subassembly):
        if sub.elementary:
            return None
        return [d.parts for d in self.decompositions(sub)]


def _link_info(source, link: core.Hyperlink) -> tuple[str, tuple]:
    """(bolt, functions) of a hyperlink, from a graph or by decomposing again."""
    if isinstance(source, nx.DiGraph):
        h = source.nodes[link]
        return h["bolt"], h["functions"]
    d = source.decompositions(link.parent)[link.index]
    return d.bolt, d.functions


def _source(g_or_assembly):
    if isinstance(g_or_assembly, nx.DiGraph):
        return g_or_assembly, g_or_assembly.graph["assembly"]
    return _Decomposer(g_or_assembly), g_or_assembly


def structure_decompositions(g: nx.DiGraph | Assembly, tree: core.Tree):
    """Walk a structure: yield ``(subassembly, bolt, [(part, functions), ...])`` top-down."""
    source, _assembly = _source(g)
    stack = [tree]
    while stack:
        t = stack.pop()
        if t.link is None:
            continue
        bolt, functions = _link_info(source, t.link)
        yield t.node, bolt, [(c.node, f) for c, f in zip(t.children, functions)]
        stack.extend(reversed(t.children))


def structure_word(tree: core.Tree, assembly: Assembly, types: bool = True) -> list[str]:
    """The word of a structure: its leaves left to right, as object types or names."""
    leaves = [next(iter(s.objects)) for s in core.tree_leaves(tree)]
    return [assembly.types[o] for o in leaves] if types else leaves


def _object_text(obj: str, assembly: Assembly) -> str:
    t = assembly.types[obj]
    head = obj + (f"[{assembly.colors[obj]}]" if obj in assembly.colors else "")
    if t in BOLT_TYPES:
        return head
    holes = []
    for use in assembly.hole_usage(obj):
        if use is None:
            holes.append("()")
        elif t == "BAR":
            holes.append(f"({use[0]},{use[1] or 'a'})")
        else:
            holes.append(f"({use[0]})")
    return " ".join([head, *holes])


def structure_plan(tree: core.Tree, g: nx.DiGraph | Assembly, assembly: Assembly | None = None,
                   indent: str | None = None) -> str:
    """A structure written as a high-level assembly sequence plan (3.3.1, Fig. 3.18).

    Complex parts are ``ASSEMBLY(f)`` followed by their bolt part, misc parts and nut part
    with ``f`` one of ``HighestLevel``, ``ComplexBolt``, ``ComplexMisc``, ``ComplexNut``;
    objects with holes list their holes as ``()`` or ``(BOLTm)``, bar holes as
    ``(BOLTm,a)``/``(BOLTm,b)``. With ``indent=None`` the plan is one line, otherwise one
    object a line, nested parts indented by ``indent``.

    Examples
    --------
    >>> from baufix_kb.chains import assembly_from_chains
    >>> a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "CUBE1"]])
    >>> g = andor_graph(a)
    >>> for t in iter_structures(g):
    ...     print(structure_plan(t, g))
    ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () ASSEMBLY(ComplexNut) BOLT2 CUBE1 (BOLT1) (BOLT2) () ()
    ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 BAR1 (BOLT1,a) () () CUBE1 (BOLT1) (BOLT2) () ()
    """
    source, own = _source(g)
    assembly = assembly if assembly is not None else own
    lines: list[tuple[int, str]] = []

    def walk(t: core.Tree, role: str, depth: int):
        if t.link is None:
            lines.append((depth, _object_text(next(iter(t.node.objects)), assembly)))
            return
        lines.append((depth, f"ASSEMBLY({role})"))
        for child, f in zip(t.children, _link_info(source, t.link)[1]):
            walk(child, ROLE_NAMES.get(f, "ComplexMisc"), depth + 1)
    walk(tree, "HighestLevel", 0)
    if indent is None:
        return " ".join(text for _d, text in lines)
    return "\n".join(indent * d + text for d, text in lines)


def assembly_plan(assembly: Assembly, indent: str | None = None) -> str:
    """A plan of the assembly: its first syntactic structure written as a plan.

    Raises :class:`~ernest.errors.InputError` if the assembly has no structure (it cannot be
    put together one bolt part, misc part and nut part at a time).

    Examples
    --------
    >>> from baufix_kb.chains import assembly_from_chains
    >>> assembly_plan(assembly_from_chains([["BOLT1", "RING1", "RNUT1"]]))
    'ASSEMBLY(HighestLevel) BOLT1 RING1 (BOLT1) RNUT1 (BOLT1)'
    """
    for t in iter_structures(assembly):
        return structure_plan(t, assembly, indent=indent)
    raise InputError("the assembly has no syntactic structure, so no plan")


def structure_to_plan(tree: core.Tree, g: nx.DiGraph | Assembly):
    """A structure as a parsed :class:`baufix_kb.plans.Plan` (the text of
    :func:`structure_plan`, parsed back)."""
    from .plans import parse_plan
    return parse_plan(structure_plan(tree, g))


def andor_dot(assembly: Assembly | nx.DiGraph) -> str:
    """The AND/OR graph as Graphviz DOT (Fig. 2.2): subassemblies as boxes labelled by their
    chains, elementary objects as ellipses, hyperlinks as points."""
    g = assembly if isinstance(assembly, nx.DiGraph) else andor_graph(assembly)
    return core.to_dot(g)
