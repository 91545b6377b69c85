"""AND/OR graphs, counting and enumerating syntactic structures (thesis 2.3, 4.1, Fig. 4.2)."""
import doctest
import itertools
import math
from pathlib import Path

import networkx as nx
import pytest

import baufix_kb.andor as andor_mod
import ernest.andor as core_mod
from baufix_kb.andor import (andor_dot, andor_graph, count_structures, iter_structures,
                             structure_plan, structure_to_plan, structure_word)
from baufix_kb.chains import assembly_from_chains, assembly_from_plan
from baufix_kb.generate import random_assemblies, random_assembly
from baufix_kb.plans import check_feasibility, format_plan, read_plan
from ernest.andor import (build_andor_graph, count_trees, iter_trees, iter_trees_from,
                          to_dot, tree_leaves)

PLANS = Path(__file__).resolve().parents[1] / "examples" / "baufix" / "plans"


def plan_assembly(name):
    return assembly_from_plan(read_plan(PLANS / name))


def test_doctests():
    for mod in (andor_mod, core_mod):
        assert doctest.testmod(mod).failed == 0


# ----------------------------------------------------------------- the generic core

def _brackets(word):
    """Binary bracketings of a word: the AND/OR graph of Catalan numbers."""
    if len(word) == 1:
        return None
    return [(word[:i], word[i:]) for i in range(1, len(word))]


def _catalan(n):
    from math import comb
    return comb(2 * n, n) // (n + 1)


@pytest.mark.parametrize("n", range(1, 9))
def test_core_counts_catalan_numbers(n):
    g = build_andor_graph("x" * n, _brackets)
    trees = list(iter_trees(g))
    assert count_trees(g) == len(trees) == _catalan(n - 1)
    assert len(set(trees)) == len(trees)  # all different
    assert all("".join(tree_leaves(t)) == "x" * n for t in trees)


def test_core_shares_equal_nodes_and_counts_huge_graphs_exactly():
    g = build_andor_graph("x" * 60, _brackets)
    assert g.number_of_nodes() - sum(1 for _n, k in g.nodes(data="kind") if k == "and") == 60
    assert count_trees(g) == _catalan(59)  # about 10**32: exact Python int


def test_core_dead_end_and_repeated_successors():
    def dec(n):
        if n == "leaf":
            return None
        if n == "dead":
            return []
        return [("leaf", "dead"), ("leaf", "leaf")]
    g = build_andor_graph("root", dec)
    assert count_trees(g) == 1
    [t] = iter_trees(g)
    assert [c.node for c in t.children] == ["leaf", "leaf"]
    assert "shape=point" in to_dot(g) and 'label="1,2"' in to_dot(g)


def test_core_skips_dead_hyperlinks_without_exploring_them():
    # the first hyperlink pairs a node with 10**16 trees with a dead end
    def dec(n):
        if n == "root":
            return [("x" * 40, "dead"), ("x", "x")]
        if n == "dead":
            return []
        return _brackets(n)
    assert len(list(iter_trees_from("root", dec))) == 1
    g = build_andor_graph("root", dec)
    assert count_trees(g) == 1 and len(list(iter_trees(g))) == 1


def test_core_enumeration_is_lazy():
    g = build_andor_graph("x" * 30, _brackets)
    first = list(itertools.islice(iter_trees(g), 3))
    assert len(first) == 3
    assert list(itertools.islice(iter_trees_from("x" * 30, _brackets), 3)) == first


# ----------------------------------------------------------------- thesis checks

@pytest.mark.parametrize("plan,count", [
    ("fig4-4b.txt", 5),            # Fig. 2.1 / 4.4: five trees in Fig. 2.2
    ("fig3-19b.txt", 5),           # Fig. 3.1(b) / 3.19: "five different hierarchical structures"
    ("fig3-18b.txt", 2),           # Fig. 3.4 / 3.18: L(G_A) has two words
    ("fig3-14-structure-1.txt", 2),
    ("fig6-1a.txt", 1),
])
def test_thesis_counts(plan, count):
    a = plan_assembly(plan)
    g = andor_graph(a)
    assert count_structures(a) == count_structures(g) == count
    assert len(list(iter_structures(g))) == count


def test_fig_3_4_and_or_graph_is_the_grammar_of_3_1_2():
    a = plan_assembly("fig3-18b.txt")
    g = andor_graph(a)
    words = sorted(" ".join(structure_word(t, a, types=False)) for t in iter_structures(g))
    assert words == ["BOLT1 BAR1 BOLT2 CUBE1", "BOLT2 BOLT1 BAR1 CUBE1"]
    composite = [n for n, d in g.nodes(data=True) if d["kind"] == "or" and not d["leaf"]]
    assert len(composite) == 3  # A1, A2, A3
    root_links = [h for h in g.successors(a.whole())]
    assert sorted(g.nodes[h]["bolt"] for h in root_links) == ["BOLT1", "BOLT2"]


@pytest.mark.parametrize("prefix", ["fig2-1-structure-", "fig3-1b-structure-", "fig3-4-structure-"])
def test_enumeration_gives_exactly_the_thesis_structures(prefix):
    files = sorted(PLANS.glob(prefix + "*.txt"))
    expected = {format_plan(read_plan(f)) for f in files}
    for f in files:
        a = assembly_from_plan(read_plan(f))
        g = andor_graph(a)
        assert {structure_plan(t, g) for t in iter_structures(g)} == expected


def test_one_plan_per_structure_all_feasible_and_chain_preserving():
    for f in sorted(PLANS.glob("*.txt")):
        a = assembly_from_plan(read_plan(f))
        g = andor_graph(a)
        plans = [structure_to_plan(t, g) for t in iter_structures(g)]
        assert len({format_plan(p) for p in plans}) == len(plans)
        for p in plans:
            assert check_feasibility(p) == [], (f, format_plan(p))
            b = assembly_from_plan(p)
            assert b.chains == a.chains and b.slots == a.slots and b.holes == a.holes


def test_indented_plan_parses_to_the_same():
    a = plan_assembly("fig3-19b.txt")
    g = andor_graph(a)
    t = next(iter_structures(g))
    text = structure_plan(t, g, indent="  ")
    assert len(text.splitlines()) > 5
    from baufix_kb.plans import parse_plan
    assert format_plan(parse_plan(text)) == structure_plan(t, g)


def test_dot_export():
    dot = andor_dot(plan_assembly("fig4-4b.txt"))
    assert dot.startswith("digraph")
    assert "BOLT1 < BAR1 < CUBE2, BOLT2 < BAR1 < CUBE1, BOLT3 < CUBE1" in dot
    g = andor_graph(plan_assembly("fig4-4b.txt"))
    hyper = sum(1 for _n, k in g.nodes(data="kind") if k == "and")
    assert dot.count("shape=point") == hyper


# ----------------------------------------------------------------- random assemblies

def _text_order_respects_chains(tree, a):
    names = structure_word(tree, a, types=False)
    return all([o for o in names if o in set(c)] == list(c) for c in a.chains.values())


@pytest.mark.parametrize("n", range(1, 7))
def test_counting_agrees_with_enumeration(n):
    for a in random_assemblies(n, 10, seed=7):
        g = andor_graph(a)
        trees = list(iter_structures(g))
        fast = count_structures(a)
        assert fast == count_trees(g) == len(trees)
        assert len(set(trees)) == len(trees)
        assert all(_text_order_respects_chains(t, a) for t in trees)
        assert all(sorted(structure_word(t, a, types=False)) == a.objects for t in trees)


def _brute_force_count(a):
    """Count structures straight from the definition, without sharing or memoising."""
    from baufix_kb.chains import decompositions

    def count(sub):
        if sub.elementary:
            return 1
        total = 0
        for d in decompositions(sub, a):
            prod = 1
            for p in d.parts:
                prod *= count(p)
            total += prod
        return total
    return count(a.whole())


def test_fast_counter_agrees_with_plain_recursion():
    for n in (3, 5, 7):
        for a in random_assemblies(n, 5, seed=3):
            assert count_structures(a) == _brute_force_count(a)


def test_twelve_bolts_count_exactly():
    a = random_assembly(12, seed=12)
    n = count_structures(a)
    # oracle: the plain recursion over decompositions, memoised per subassembly (not the
    # fast counter's bit masks); the number is pinned so a change of generator shows too
    from functools import lru_cache

    from baufix_kb.chains import decompositions

    @lru_cache(maxsize=None)
    def plain(sub):
        if sub.elementary:
            return 1
        total = 0
        for d in decompositions(sub, a):
            prod = 1
            for p in d.parts:
                prod *= plain(p)
            total += prod
        return total
    assert n == plain(a.whole()) == 24_248_664


def test_every_enumerated_plan_gives_an_isomorphic_mating_feature_graph():
    mfg = pytest.importorskip("baufix_kb.mfg")
    cases = [assembly_from_plan(read_plan(f)) for f in sorted(PLANS.glob("*.txt"))]
    cases += list(random_assemblies(4, 3, seed=5)) + list(random_assemblies(5, 2, seed=5))
    cases += [assembly_from_chains(c) for c in (
        [["BOLT1", "BAR1", "BAR2", "CUBE1"], ["BOLT2", "BAR1", "BAR2", "CUBE2"]],
        [["BOLT1", "BAR1", "BAR2", "RNUT1"], ["BOLT2", "BAR1", "CUBE1"], ["BOLT3", "BAR2", "CUBE1"]],
        [["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "BAR1", "CUBE2"], ["BOLT3", "BAR2", "CUBE1"],
         ["BOLT4", "BAR2", "CUBE2"]])]
    for a in cases:
        g = andor_graph(a)
        graphs = [mfg.plan_to_graph(structure_to_plan(t, g)) for t in iter_structures(g)]
        first = graphs[0]
        for other in graphs[1:]:
            assert mfg.is_isomorphic(first, other)
            # vertices are named after the objects, so the graphs are even equal
            assert dict(other.nodes(data="feature")) == dict(first.nodes(data="feature"))
            assert set(other.edges(data="relation")) == set(first.edges(data="relation"))


# ----------------------------------------------------------------- command line

from ernest.cli import main  # noqa: E402


def test_cli_count(capsys):
    assert main(["plan", "count", str(PLANS / "fig4-4b.txt")]) == 0
    assert capsys.readouterr().out == "5\n"
    assert main(["plan", "count", "--json", str(PLANS / "fig3-18b.txt")]) == 0
    assert '"structures": 2' in capsys.readouterr().out


def test_cli_structures(capsys):
    assert main(["plan", "structures", str(PLANS / "fig3-19b.txt")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 5 and all(l.startswith("ASSEMBLY(HighestLevel)") for l in lines)
    assert main(["plan", "structures", "--limit", "2", str(PLANS / "fig3-19b.txt")]) == 0
    assert capsys.readouterr().out.splitlines() == lines[:2]
    assert main(["plan", "structures", "--json", "--limit", "1", str(PLANS / "fig3-18b.txt")]) == 0
    assert '"word": ["BOLT", "BAR", "BOLT", "CUBE"]' in capsys.readouterr().out


def test_cli_structures_output_feeds_count(tmp_path, capsys):
    assert main(["plan", "structures", str(PLANS / "fig4-4b.txt")]) == 0
    for i, line in enumerate(capsys.readouterr().out.splitlines()):
        f = tmp_path / f"s{i}.txt"
        f.write_text(line + "\n")
        assert main(["plan", "count", str(f)]) == 0
        assert capsys.readouterr().out == "5\n"


def test_cli_andor_dot(tmp_path, capsys):
    out = tmp_path / "g.dot"
    assert main(["plan", "andor", str(PLANS / "fig4-4b.txt"), "--dot", str(out)]) == 0
    assert "5 structures" in capsys.readouterr().out
    assert out.read_text().startswith("digraph")


@pytest.mark.parametrize("content,where", [
    (None, "no such file"), ("", "empty"), ("ASSEMBLY(HighestLevel) BOLT1 BAR1 () () ()", ":1:"),
    ("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () RNUT1 ()", "not in a nut"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, content, where):
    f = tmp_path / "bad.txt"
    if content is not None:
        f.write_text(content)
    for cmd in (["plan", "count"], ["plan", "structures"], ["plan", "andor"]):
        assert main([*cmd, str(f)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "bad.txt" in err[0] and where in err[0]


def test_cli_bad_limit(capsys):
    assert main(["plan", "structures", "--limit", "-1", str(PLANS / "fig4-4b.txt")]) == 2


# ----------------------------------------------------------------- brute-force oracle

def _ordered_partitions(items):
    """All ordered partitions of a tuple into two or more nonempty blocks."""
    items = tuple(items)
    n = len(items)

    def rec(rest):
        if not rest:
            yield ()
            return
        rest = tuple(rest)
        for mask in range(1, 1 << len(rest)):
            block = frozenset(x for i, x in enumerate(rest) if mask >> i & 1)
            others = [x for x in rest if x not in block]
            for tail in rec(others):
                yield (block,) + tail
    for p in rec(items):
        if len(p) >= 2 and sum(len(b) for b in p) == n:
            yield p


def _components(objs, chains):
    comp = {o: {o} for o in objs}
    for c in chains:
        merged = set().union(*(comp[o] for o in c))
        for o in merged:
            comp[o] = merged
    return {frozenset(s) for s in comp.values()}


def _valid_split(objs, blocks, a):
    """Is (bolt part, misc parts..., nut part) a loosening of one chain of `objs` (4.1)?"""
    nut_types = ("CUBE", "RNUT")
    chains = {b: tuple(o for o in a.chains[b] if o in objs) for b in a.bolts if b in objs}
    for b in blocks[0]:
        if a.types[b] != "BOLT":
            continue
        c = chains[b]
        if len(c) < 2 or a.types[c[-1]] not in nut_types or c[-1] not in blocks[-1]:
            continue
        j = max([i for i in range(1, len(c) - 1) if a.types[c[i]] in nut_types], default=0)
        rest = [d for k, d in chains.items() if k != b and len(d) > 1]
        if j:
            rest.append(c[:j + 1])
        if _components(objs, rest) == set(blocks):
            return True
    return False


def _brute_force_structures(a):
    """Every plan tree over the objects whose every node is a loosening, and whose text
    order is the order of every chain -- enumerated from scratch."""
    from functools import lru_cache

    @lru_cache(maxsize=None)
    def trees(objs):
        if len(objs) == 1:
            return [next(iter(objs))]
        out = []
        for blocks in _ordered_partitions(sorted(objs)):
            if not _valid_split(objs, blocks, a):
                continue
            for kids in itertools.product(*(trees(b) for b in blocks)):
                out.append(kids)
        return out

    def leaves(t):
        return [t] if isinstance(t, str) else [x for k in t for x in leaves(k)]
    good = []
    for t in trees(frozenset(a.types)):
        order = leaves(t)
        if all([o for o in order if o in set(c)] == list(c) for c in a.chains.values()):
            good.append(t)
    return good


def test_counting_agrees_with_brute_force_over_all_plan_trees():
    cases = [plan_assembly(f.name) for f in sorted(PLANS.glob("*.txt"))
             if len(plan_assembly(f.name).types) <= 6]
    assert len(cases) >= 5
    for seed in range(40):
        a = random_assembly(2 + seed % 2, seed)
        if len(a.types) <= 6:
            cases.append(a)
    assert len(cases) >= 20
    for a in cases:
        assert count_structures(a) == len(_brute_force_structures(a)), a.chains


@pytest.mark.parametrize("chains,expected", [
    # two bolts through the same two bars, each into its own cube
    ([["BOLT1", "BAR1", "BAR2", "CUBE1"], ["BOLT2", "BAR1", "BAR2", "CUBE2"]], None),
    # bars released together keep their order on BOLT1: only one way to build the rest
    ([["BOLT1", "BAR1", "BAR2", "RNUT1"], ["BOLT2", "BAR1", "CUBE1"], ["BOLT3", "BAR2", "CUBE1"]],
     None),
    # two bolts meeting two bars in opposite orders: no plan respects both chains
    ([["BOLT1", "BAR1", "BAR2", "RNUT1"], ["BOLT2", "BAR2", "BAR1", "RNUT2"]], 0),
])
def test_cyclic_assemblies_against_brute_force(chains, expected):
    a = assembly_from_chains(chains)
    brute = len(_brute_force_structures(a))
    assert count_structures(a) == count_trees(andor_graph(a)) == brute
    if expected is not None:
        assert brute == expected
    g = andor_graph(a)
    assert all(_text_order_respects_chains(t, a) for t in iter_structures(g))


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 5), st.integers(0, 10 ** 6))
def test_property_structures_are_plans_of_the_same_assembly(n, seed):
    a = random_assembly(n, seed)
    g = andor_graph(a)
    count = 0
    for t in iter_structures(g):
        count += 1
        if count <= 20:
            p = structure_to_plan(t, g)
            assert check_feasibility(p) == []
            assert assembly_from_plan(p).chains == a.chains
    assert count == count_structures(a) >= 1


def test_cli_random_plans_feed_the_other_commands(tmp_path, capsys):
    assert main(["plan", "random", "--bolts", "4", "--count", "3", "--seed", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3
    assert main(["plan", "random", "--bolts", "4", "--count", "3", "--seed", "2"]) == 0
    assert capsys.readouterr().out.splitlines() == lines  # deterministic
    f = tmp_path / "r.txt"
    f.write_text(lines[0] + "\n")
    assert main(["plan", "check", str(f)]) == 0
    assert main(["plan", "count", str(f)]) == 0
    n = int(capsys.readouterr().out.split()[-1])
    assert main(["plan", "structures", str(f)]) == 0
    structures = capsys.readouterr().out.splitlines()
    assert len(structures) == n
    graphs = []
    for i, line in enumerate(structures[:6]):
        s = tmp_path / f"s{i}.txt"
        s.write_text(line)
        assert main(["plan", "graph", "--json", str(s)]) == 0
        import json
        data = json.loads(capsys.readouterr().out)
        graphs.append((sorted(json.dumps(v, sort_keys=True) for v in data["nodes"]),
                       sorted(json.dumps(e, sort_keys=True) for e in data["edges"])))
    assert all(g == graphs[0] for g in graphs)
    assert main(["plan", "random", "--bolts", "0"]) == 2
    assert main(["plan", "random", "--bolts", "2", "--json"]) == 0
    assert '"structures": 2' in capsys.readouterr().out


def test_lazy_enumeration_equals_graph_enumeration():
    for n in (3, 4, 5):
        for a in random_assemblies(n, 4, seed=21):
            g = andor_graph(a)
            lazy = list(iter_structures(a))
            assert lazy == list(iter_structures(g))
            assert [structure_plan(t, a) for t in lazy] == [structure_plan(t, g) for t in lazy]


def test_first_structures_of_a_huge_assembly_without_the_graph():
    a = random_assembly(14, seed=3)
    first = list(itertools.islice(iter_structures(a), 3))
    assert len(first) == 3 and count_structures(a) > 10 ** 7
    for t in first:
        assert assembly_from_plan(structure_to_plan(t, a)).chains == a.chains


def test_cli_structures_exit_1_when_there_is_none(tmp_path, capsys):
    # two spacers side by side between two bars, each held by one bolt only: the plan
    # parses, but no sequence puts it together bolt part, misc parts, nut part at a time
    f = tmp_path / "spacers.txt"
    f.write_text("ASSEMBLY(HighestLevel) BOLT4 ASSEMBLY(ComplexMisc) BOLT6 "
                 "BAR1 (BOLT4,a) (BOLT6,a) () BAR3 (BOLT4,a) () () BAR4 (BOLT6,a) () () "
                 "BAR2 (BOLT4,a) (BOLT6,a) () CUBE3 (BOLT6) () () () CUBE2 (BOLT4) () () ()\n")
    assert main(["plan", "count", str(f)]) == 0
    assert capsys.readouterr().out == "0\n"
    assert main(["plan", "structures", str(f)]) == 1
    captured = capsys.readouterr()
    assert captured.out == "" and "no syntactic structure" in captured.err


def _plain_memo_count(a):
    """The counter without canonical forms: memoised per subassembly as it is (oracle)."""
    from baufix_kb.chains import decompositions
    memo = {}

    def count(sub):
        if sub.elementary:
            return 1
        if sub not in memo:
            memo[sub] = sum(math.prod(count(p) for p in d.parts)
                            for d in decompositions(sub, a))
        return memo[sub]
    return count(a.whole())


def test_canonical_memo_keeps_counts_and_shares_work():
    from baufix_kb.andor import _FastCounter
    shared = 0
    for n in (4, 6, 8, 9):
        for a in random_assemblies(n, 6, seed=11):
            fc = _FastCounter(a)
            assert fc.count() == _plain_memo_count(a)
            shared += len(fc.known) - len(fc.memo)  # raw subassemblies sharing a key
    assert shared > 0


def test_canonical_key_is_invariant_under_renaming():
    """Renumbering the objects (nuts to nuts) of a subassembly keeps its key; the key
    determines the subassembly up to renaming (a different nut pattern differs)."""
    import random
    from baufix_kb.andor import _FastCounter, canonical_subassembly
    rng = random.Random(5)
    for a in random_assemblies(6, 8, seed=2):
        fc = _FastCounter(a)
        chains, orders = fc.root
        objs = sorted({o for c in chains for o in c})
        nuts = [o for o in objs if fc.is_nut[o]]
        others = [o for o in objs if not fc.is_nut[o]]
        perm = dict(zip(nuts, rng.sample(nuts, len(nuts))))
        perm.update(zip(others, rng.sample(others, len(others))))
        renamed = tuple(sorted(tuple(perm[o] for o in c) for c in chains))
        key = canonical_subassembly(chains, orders, fc.is_nut)
        again = canonical_subassembly(renamed, orders, fc.is_nut)
        occ = {}
        for c in chains:
            for o in c:
                occ[o] = occ.get(o, 0) + 1
        sigs = [(len(c), tuple((fc.is_nut[o], occ[o]) for o in c)) for c in chains]
        if len(set(sigs)) == len(sigs):  # no ties: the key is canonical
            assert again == key
        assert len(again[0]) == len(key[0]) and len(again[2]) == len(key[2])
        flipped = [not x for x in fc.is_nut]
        assert canonical_subassembly(chains, orders, flipped) != key


def test_counting_budget_gives_a_lower_bound():
    from baufix_kb.andor import count_structures_within
    a = random_assembly(10, seed=4)
    exact, done = count_structures_within(a)
    assert done and exact == count_structures(a)
    previous = 0
    for budget in (1, 10, 50, 200, 10 ** 6):
        n, ok = count_structures_within(a, budget)
        assert n <= exact and n >= previous  # more budget, no smaller bound
        previous = n
        assert ok == (n == exact) or (ok is False and n <= exact)
    assert count_structures_within(a, 1) == (0, False)
    assert count_structures_within(a, 10 ** 6) == (exact, True)


def test_plan_random_buildable_gives_plans_that_render_draws(tmp_path, capsys):
    """Seed 4242 draws, among six 3-bolt plans, one with two cubes on neighbouring bar holes
    on the same side (they would interpenetrate); --buildable draws again instead."""
    assert main(["plan", "random", "--bolts", "3", "--count", "6", "--seed", "4242"]) == 0
    combinatorial = capsys.readouterr().out.splitlines()
    assert main(["plan", "random", "--bolts", "3", "--count", "6", "--seed", "4242",
                 "--buildable"]) == 0
    buildable = capsys.readouterr().out.splitlines()
    assert len(buildable) == 6 and buildable != combinatorial
    refused = 0
    for k, plan in enumerate(combinatorial + buildable):
        f = tmp_path / f"p{k}.txt"
        f.write_text(plan + "\n")
        status = main(["render", str(f), "-o", str(tmp_path / f"p{k}.png")])
        err = capsys.readouterr().err
        if k >= 6:
            assert status == 0, err
        elif status:
            refused += 1
            assert status == 2 and "cannot be built in 3-D" in err and "would" in err
    assert refused >= 1


@pytest.mark.parametrize("probe", [8000, 20])
@pytest.mark.parametrize("cyclic", [False, True])
def test_fast_counter_agrees_with_plain_memo_on_random_assemblies(cyclic, probe, monkeypatch):
    """The optimised counter (masks, bolt bits, order checks fused) against the plain
    memoised recursion over :func:`baufix_kb.chains.decompositions`, on acyclic and on
    cyclic assemblies (bolts through further bars, so order constraints arise); with a
    short probe the counter gives up canonical keys early (plain keys from then on)."""
    import baufix_kb.andor as andor
    from baufix_kb.andor import _FastCounter
    monkeypatch.setattr(andor, "_PROBE", probe)
    with_orders = 0
    for n in (6, 8, 10):
        for seed in range(3):
            a = random_assembly(n, seed=100 * n + seed, p_extra_bar=0.6 if cyclic else 0.0)
            fc = _FastCounter(a)
            assert fc.count() == _plain_memo_count(a), (n, seed, a.chains)
            with_orders += any(orders for _chains, orders in fc.known)
    assert (with_orders > 0) == cyclic  # the cyclic ones did exercise order constraints
