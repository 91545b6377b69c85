"""AND/OR graphs: building them from a decomposition function, counting and enumerating trees.

An AND/OR graph (Homem de Mello and Sanderson; thesis 2.3 and 4.1) has *OR nodes* -- the
problems (here: composite objects) -- and *hyperlinks* joining an OR node to an ordered tuple
of successor OR nodes, one hyperlink per alternative way to split the problem. A *tree*
(a solution) contains the root, one hyperlink for each of its non-leaf nodes, and all
successors of each chosen hyperlink.

The graph is an ``nx.DiGraph`` with two kinds of vertices:

- OR vertices: the items themselves (any hashable value), with attribute ``kind="or"``;
- hyperlink vertices: ``Hyperlink(item, i)`` with ``kind="and"``; edges run
  ``item -> Hyperlink(item, i) -> successor``; the hyperlink vertex stores the ordered
  tuple of its successors as ``successors`` and each hyperlink-to-successor edge carries
  ``positions``, the places (0, 1, ...) of that successor in the tuple.

Items equal as values are one vertex, so shared subproblems are stored once (Fig. 4.2).
Counting is memoised over the DAG, so it takes time linear in the size of the graph even
when the number of trees is astronomically large; enumeration is lazy.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Hashable, Iterable, Iterator, Sequence

import networkx as nx

__all__ = ["Hyperlink", "Tree", "build_andor_graph", "hyperlinks", "count_trees",
           "tree_counts", "iter_trees", "iter_trees_from", "tree_leaves", "to_dot"]


@dataclass(frozen=True)
class Hyperlink:
    """The ``index``-th hyperlink leaving OR node ``parent``."""

    parent: Hashable
    index: int


@dataclass(frozen=True)
class Tree:
    """One tree of an AND/OR graph: an OR node, the hyperlink chosen there (``None`` at a
    leaf) and the subtrees of that hyperlink's successors, in order."""

    node: Hashable
    link: Hyperlink | None = None
    children: tuple["Tree", ...] = ()


def build_andor_graph(root: Hashable,
                      decompose: Callable[[Hashable], Iterable[Sequence[Hashable]]],
                      label: Callable[[Hashable], str] | None = None) -> nx.DiGraph:
    """The AND/OR graph of ``root`` under ``decompose`` (the procedure of Fig. 4.2).

    Parameters
    ----------
    root : hashable
        The item to decompose.
    decompose : callable
        ``decompose(item)`` returns ``None`` if ``item`` is a leaf (an elementary object),
        else its alternative decompositions, each a sequence of successor items. A
        non-leaf item without decompositions is a dead end: no tree passes through it.
    label : callable, optional
        ``label(item)`` is stored as the OR vertex's ``label`` attribute (for DOT export).

    Returns
    -------
    networkx.DiGraph
        With ``G.graph["root"] = root``; see the module docstring for the vertex kinds.

    Examples
    --------
    Ways to split a string into pieces of length one or two, as halves at each step:

    >>> def split(s):
    ...     return [(s[:i], s[i:]) for i in range(1, len(s))] if len(s) > 1 else None
    >>> g = build_andor_graph("abc", split)
    >>> count_trees(g)   # (a|bc -> b|c) and (ab|c -> a|b)
    2
    """
    g = nx.DiGraph(root=root)
    stack = [root]
    g.add_node(root, kind="or", label=label(root) if label else str(root))
    while stack:  # iterative depth-first expansion: deep graphs do not hit recursion limits
        item = stack.pop()
        attrs = g.nodes[item]
        if "leaf" in attrs:
            continue
        alternatives = decompose(item)
        attrs["leaf"] = alternatives is None
        for i, succ in enumerate(alternatives or ()):
            h = Hyperlink(item, i)
            succ = tuple(succ)
            g.add_node(h, kind="and", successors=succ)
            g.add_edge(item, h)
            for pos, s in enumerate(succ):
                if s not in g:
                    g.add_node(s, kind="or", label=label(s) if label else str(s))
                    stack.append(s)
                if g.has_edge(h, s):
                    g.edges[h, s]["positions"].append(pos)
                else:
                    g.add_edge(h, s, positions=[pos])
    return g


def hyperlinks(g: nx.DiGraph, node: Hashable) -> list[tuple[Hyperlink, tuple[Hashable, ...]]]:
    """The hyperlinks leaving ``node``, each with its ordered successors."""
    out = []
    for h in sorted(g.successors(node), key=lambda h: h.index):
        out.append((h, g.nodes[h]["successors"]))
    return out


def _successor_table(g: nx.DiGraph) -> dict:
    """OR node -> list of (hyperlink, successors), or None for a leaf."""
    table = {}
    for n, data in g.nodes(data=True):
        if data["kind"] == "or":
            table[n] = None if data.get("leaf") else hyperlinks(g, n)
    return table


def count_trees(g: nx.DiGraph, root: Hashable | None = None) -> int:
    """Number of trees of the AND/OR graph below ``root`` (default ``g.graph["root"]``).

    A leaf counts one; any other node counts the sum over its hyperlinks of the product of
    its successors' counts (zero for a dead end) (exact Python integers;
    thesis 4.1, "counting the trees in AND/OR graphs").

    Examples
    --------
    >>> g = build_andor_graph(3, lambda n: [(n - 1, n - 1), (n - 1,)] if n else None)
    >>> count_trees(g)  # c(0)=1, c(n)=c(n-1)**2 + c(n-1)
    42
    """
    root = g.graph["root"] if root is None else root
    return tree_counts(g, root)[root]


def tree_counts(g: nx.DiGraph, root: Hashable | None = None) -> dict:
    """The number of trees below every OR node reachable from ``root``, as a dict (one pass).

    Examples
    --------
    >>> g = build_andor_graph(2, lambda n: [(n - 1, n - 1), (n - 1,)] if n else None)
    >>> tree_counts(g)
    {0: 1, 1: 2, 2: 6}
    """
    root = g.graph["root"] if root is None else root
    table = _successor_table(g)
    memo: dict = {}
    stack = [(root, False)]
    while stack:  # iterative post-order: successors are counted before their parents
        n, ready = stack.pop()
        if n in memo:
            continue
        links = table[n]
        if links is None:
            memo[n] = 1
            continue
        if not ready:
            stack.append((n, True))
            stack.extend((s, False) for _h, succ in links for s in succ if s not in memo)
            continue
        total = 0
        for _h, succ in links:
            prod = 1
            for s in succ:
                prod *= memo[s]
                if not prod:
                    break
            total += prod
        memo[n] = total
    return memo


def iter_trees(g: nx.DiGraph, root: Hashable | None = None) -> Iterator[Tree]:
    """Yield the trees below ``root`` one at a time, never holding more than one.

    The order is deterministic: hyperlinks in index order, and for each the successors'
    trees as in nested loops with the last successor varying fastest. Hyperlinks leading to
    a dead end are skipped without being explored.

    Examples
    --------
    >>> g = build_andor_graph("abc", lambda s: [(s[:i], s[i:]) for i in range(1, len(s))] or None)
    >>> [[leaf for leaf in tree_leaves(t)] for t in iter_trees(g)]
    [['a', 'b', 'c'], ['a', 'b', 'c']]
    """
    root = g.graph["root"] if root is None else root
    table = _successor_table(g)
    return _enumerate(root, table.__getitem__)


def iter_trees_from(root: Hashable,
                    decompose: Callable[[Hashable], Iterable[Sequence[Hashable]] | None]
                    ) -> Iterator[Tree]:
    """The trees of ``build_andor_graph(root, decompose)``, in the same order and with the
    same hyperlinks, without building the graph: each item is decomposed when first reached
    (and remembered), so the first trees of a huge graph come at once.

    Examples
    --------
    >>> split = lambda s: [(s[:i], s[i:]) for i in range(1, len(s))] or None
    >>> t = next(iter_trees_from("x" * 200, split))   # about 10**116 trees; none built
    >>> t.link.index, t.children[0].node, len(list(tree_leaves(t)))
    (0, 'x', 200)
    """
    memo: dict = {}

    def links_of(item):
        if item not in memo:
            alternatives = decompose(item)
            memo[item] = None if alternatives is None else [
                (Hyperlink(item, i), tuple(succ)) for i, succ in enumerate(alternatives)]
        return memo[item]
    return _enumerate(root, links_of)


def _enumerate(root, links_of) -> Iterator[Tree]:
    alive: dict = {}

    def has_tree(node) -> bool:
        """Does any tree exist below node? Depth-first, stopping at the first one found
        (iterative, so deep graphs do not hit the recursion limit)."""
        if node in alive:
            return alive[node]
        stack = [[node, 0, 0]]  # item, hyperlink index, successor index
        while stack:
            frame = stack[-1]
            n, li, si = frame
            links = links_of(n)
            if links is None or li >= len(links):
                alive[n] = links is None
                stack.pop()
                continue
            succ = links[li][1]
            if si >= len(succ):
                alive[n] = True
                stack.pop()
                continue
            known = alive.get(succ[si])
            if known is None:
                stack.append([succ[si], 0, 0])
            elif known:
                frame[2] += 1
            else:
                frame[1], frame[2] = li + 1, 0
        return alive[node]

    def trees(node):
        links = links_of(node)
        if links is None:
            yield Tree(node)
            return
        for h, succ in links:
            if all(has_tree(s) for s in succ):
                for children in product(succ, 0):
                    yield Tree(node, h, children)

    def product(succ, i):  # lazy cartesian product of the successors' tree generators
        if i == len(succ):
            yield ()
            return
        for first in trees(succ[i]):
            for rest in product(succ, i + 1):
                yield (first,) + rest

    if has_tree(root):
        yield from trees(root)


def tree_leaves(tree: Tree) -> Iterator[Hashable]:
    """The leaves of a tree from left to right (the word of its derivation)."""
    stack = [tree]
    while stack:
        t = stack.pop()
        if not t.children:
            yield t.node
        else:
            stack.extend(reversed(t.children))


def to_digraph(g: nx.DiGraph, name: str = "andor"):
    """The graph as a :class:`graphviz.Digraph`: OR nodes as boxes with their labels (leaves
    as ellipses, on the bottom rank), hyperlinks as small points joined to their successors
    by edges labelled with the successor's position.

    >>> g = build_andor_graph("ab", lambda s: [(s[:1], s[1:])] if len(s) > 1 else None)
    >>> print(to_digraph(g).source.splitlines()[0])
    digraph andor {
    """
    import graphviz
    dot = graphviz.Digraph(name, graph_attr={"rankdir": "TB"}, node_attr={"fontname": "Helvetica"})
    ids = {}
    for n, data in g.nodes(data=True):
        ids[n] = f"n{len(ids)}"
        if data["kind"] == "or":
            shape = "ellipse" if data.get("leaf") else "box"
            dot.node(ids[n], _label(data.get("label", str(n))), shape=shape)
        else:
            dot.node(ids[n], "", shape="point", width="0.08")
    for u, v, data in g.edges(data=True):
        if "positions" in data:
            dot.edge(ids[u], ids[v], label=",".join(str(p + 1) for p in data["positions"]))
        else:
            dot.edge(ids[u], ids[v], arrowhead="none")
    leaves = [ids[n] for n, d in g.nodes(data=True) if d["kind"] == "or" and d.get("leaf")]
    if leaves:
        with dot.subgraph() as sink:
            sink.attr(rank="sink")
            for leaf in leaves:
                sink.node(leaf)
    return dot


def _label(text: str) -> str:
    """A label graphviz prints verbatim (backslashes doubled; newlines as line breaks)."""
    return str(text).replace("\\", "\\\\").replace("\n", "\\n")


def to_dot(g: nx.DiGraph, name: str = "andor") -> str:
    """The DOT source of :func:`to_digraph`."""
    return to_digraph(g, name).source
