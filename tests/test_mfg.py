"""Mating feature graphs = the semantics S of plans (thesis 4.2.2, 4.2.3, Appendix D)."""
from __future__ import annotations

import doctest
import json
import shutil
import subprocess
from pathlib import Path

import networkx as nx
import pytest
from hypothesis import given, settings, strategies as st

from baufix_kb import mfg
from baufix_kb.mfg import (chain_subgraph, edge_match, graph_from_json, graph_to_dot,
                           graph_to_json, is_isomorphic, node_match, object_of, objects,
                           plan_to_graph)
from baufix_kb.plans import Assembly, Part, Plan, Slot, format_plan, parse_plan, read_plan
from ernest.cli import main
from ernest.errors import InputError

PLANS = Path(__file__).resolve().parent.parent / "examples" / "baufix" / "plans"
FIG_4_4 = PLANS / "fig4-4b.txt"
FAMILIES = {
    "fig2-1": 5,     # Fig. 2.2: five trees
    "fig3-1b": 5,    # 3.1.1: five hierarchical structures
    "fig3-4": 2,     # L(G_A) has two words
    "fig3-14": 2,
}


def graph(name, **kw):
    return plan_to_graph(read_plan(PLANS / name), **kw)


def test_doctests():
    assert doctest.testmod(mfg).failed == 0


def test_fig_4_4_graph():
    G = graph("fig4-4b.txt")
    assert G.number_of_nodes() == 13
    parts = objects(G)
    assert len(parts) == 6
    assert sorted(sorted(p) for p in parts) == sorted([
        ["BOLT3"], ["BOLT2"], ["BOLT1"], ["BAR1.1", "BAR1.2", "BAR1.3", "BAR1.4", "BAR1.5"],
        ["CUBE2", "CUBE2.1"], ["CUBE1", "CUBE1.1", "CUBE1.3"]])
    for p in parts:
        assert len({object_of(v) for v in p}) == 1
    labels = {v: (a["feature"], a["object"]) for v, a in G.nodes(data=True)}
    assert labels["BOLT1"] == ("HEAD", "BOLT") and labels["CUBE1"] == ("CENTER", "CUBE")
    assert labels["CUBE1.3"] == ("HOLE", "CUBE") and labels["BAR1.5"] == ("HOLE", "BAR")
    assert all(G.nodes[f"BAR1.{j}"]["holes"] == 5 and G.nodes[f"BAR1.{j}"]["color"] == "wood"
               for j in range(1, 6))
    # the relations read off the thesis text of Fig. 4.4(c)
    rel = {(u, v): r for u, v, r in G.edges(data="relation")}
    chain = {e for e, r in rel.items() if r == "CHAIN"}
    assert chain == {("BOLT1", "BAR1.2"), ("BAR1.2", "CUBE2.1"), ("BOLT2", "BAR1.4"),
                     ("BAR1.4", "CUBE1.1"), ("BOLT3", "CUBE1.3")}
    angles = {e: r for e, r in rel.items() if r in ("0", "90", "180")}
    assert angles == {("BOLT1", "BOLT2"): "0", ("BOLT2", "BOLT1"): "0",
                      ("BOLT2", "BOLT3"): "180", ("BOLT3", "BOLT2"): "180"}
    adj = {e for e, r in rel.items() if r == "ADJ"}
    assert len(adj) == 2 * 4 + 2 * 1 + 2 * 2
    assert all((v, u) in adj for u, v in adj)
    assert set(rel.values()) <= set(mfg.RELATIONS)


def test_all_cube_holes_option():
    G = graph("fig4-4b.txt", all_cube_holes=True)
    assert G.number_of_nodes() == 13 + 3 + 2
    assert len(objects(G)) == 6
    assert {v for v in G if object_of(v) == "CUBE2"} == {"CUBE2", "CUBE2.1", "CUBE2.2",
                                                         "CUBE2.3", "CUBE2.4"}
    assert G.edges["CUBE2.4", "CUBE2"]["relation"] == "ADJ"


def _chain_oracle(plan, G):
    """Independent of S: the ⊑ path from each bolt head visits the features of plan.chain."""
    C = chain_subgraph(G)
    for b in plan.bolts():
        want = [b.name] + [o.name if o.kind not in ("BAR", "CUBE") else f"{o.name}.{j}"
                           for o, j in plan.chain(b.name)]
        got = [b.name]
        while b.name in C and C.out_degree(got[-1]) == 1:
            got.append(next(iter(C.successors(got[-1]))))
        assert got == want


@pytest.mark.parametrize("path", sorted(PLANS.glob("*.txt")), ids=lambda p: p.name)
def test_graphs_of_all_examples(path):
    plan = read_plan(path)
    G = plan_to_graph(plan)
    _chain_oracle(plan, G)
    # every object of the plan is one ADJ component
    assert sorted(sorted({object_of(v) for v in c}) for c in objects(G)) == \
        sorted([o.name] for o in plan.objects())
    for v, a in G.nodes(data=True):
        assert a["feature"] in mfg.FEATURES and a["object"] == object_of(v).rstrip("0123456789")


@pytest.mark.parametrize("family, n", FAMILIES.items())
def test_alternative_structures_give_isomorphic_graphs(family, n):
    files = sorted(PLANS.glob(f"{family}-structure-*.txt"))
    assert len(files) == n
    plans = [read_plan(f) for f in files]
    texts = {format_plan(p) for p in plans}
    assert len(texts) == n                          # really different syntactic structures
    graphs = [plan_to_graph(p) for p in plans]
    for G in graphs[1:]:
        assert is_isomorphic(graphs[0], G)
        # S does not depend on the structure at all: same vertex ids give the same graph
        assert nx.utils.graphs_equal(graphs[0], G)


def test_printed_plans_agree_with_their_structures():
    def strip(G):
        for _, a in G.nodes(data=True):
            if a["object"] in ("BOLT", "CUBE"):
                a.pop("color", None)
        return G
    assert is_isomorphic(graph("fig4-4b.txt"), strip(graph("fig2-1-structure-3.txt")))
    assert is_isomorphic(graph("fig3-19b.txt"), strip(graph("fig3-1b-structure-4.txt")))
    assert is_isomorphic(graph("fig3-18b.txt"), graph("fig3-4-structure-2.txt"))


def test_different_assemblies_are_not_isomorphic():
    with_ring, without = graph("fig3-21-with-ring.txt"), graph("fig3-21-without-ring.txt")
    assert not is_isomorphic(with_ring, without)
    # ... but the graph without the ring is the one with it minus the ring (4.3.1)
    G = with_ring.copy()
    pred = next(G.predecessors("RING1"))
    succ = next(v for v in G.successors("RING1"))
    G.remove_node("RING1")
    G.add_edge(pred, succ, relation="CHAIN")
    assert is_isomorphic(G, without)
    base = read_plan(FIG_4_4)
    flipped = parse_plan(format_plan(base).replace("(BOLT2,a)", "(BOLT2,b)"))
    assert not is_isomorphic(plan_to_graph(base), plan_to_graph(flipped))
    assert plan_to_graph(flipped).edges["BOLT1", "BOLT2"]["relation"] == "180"
    moved = parse_plan(format_plan(base).replace("(BOLT2) () (BOLT3) ()", "(BOLT2) (BOLT3) () ()"))
    assert plan_to_graph(moved).edges["BOLT2", "BOLT3"]["relation"] == "90"
    assert not is_isomorphic(plan_to_graph(base), plan_to_graph(moved))
    coloured = graph("fig2-1-structure-5.txt")
    assert not is_isomorphic(plan_to_graph(base), coloured)


# ------------------------------------------------- variants of one assembly (generated)

def _map_parts(node, f):
    if isinstance(node, Assembly):
        return Assembly(node.function, _map_parts(node.bolt, f),
                        tuple(_map_parts(m, f) for m in node.misc), _map_parts(node.nut, f))
    return f(node)


@st.composite
def variants(draw, plan):
    """The same assembly written differently: objects renumbered, bars turned round or upside
    down, cubes rotated or mirrored (their holes are counted clockwise, 3.3.1)."""
    kinds = {o.kind for o in plan.objects()}
    renumber = {}
    for k in sorted(kinds):
        nums = sorted(o.number for o in plan.objects() if o.kind == k)
        new = draw(st.permutations([n + 10 for n in nums]))
        renumber.update({f"{k}{a}": f"{k}{b}" for a, b in zip(nums, new)})
    ops = {}
    for o in plan.objects():
        if o.kind == "BAR":
            ops[o.name] = (draw(st.booleans()), draw(st.booleans()))
        elif o.kind == "CUBE":
            ops[o.name] = (draw(st.integers(0, 3)), draw(st.booleans()))

    def rename_slot(s):
        return Slot(None if s.bolt is None else renumber[s.bolt], s.side, s.xy)

    def f(part):
        slots = [rename_slot(s) for s in part.slots]
        if part.kind == "BAR":
            reverse, flip = ops[part.name]
            if reverse:
                slots.reverse()
            if flip:
                slots = [Slot(s.bolt, {"a": "b", "b": "a"}.get(s.side), s.xy) for s in slots]
        elif part.kind == "CUBE":
            k, mirror = ops[part.name]
            slots = slots[k:] + slots[:k]
            if mirror:
                slots.reverse()
        name = renumber[part.name]
        return Part(part.kind, int(name[len(part.kind):]), tuple(slots), part.color, part.xy)
    return Plan(_map_parts(plan.root, f))


ISO_CASES = ["fig2-1-structure-1.txt", "fig3-1b-structure-2.txt", "figB-6.txt",
             "fig3-14-structure-2.txt", "fig3-21-with-ring.txt"]


@pytest.mark.parametrize("name", ISO_CASES)
def test_variants_of_one_assembly_give_isomorphic_graphs(name):
    plan = read_plan(PLANS / name)
    G = plan_to_graph(plan)

    @settings(max_examples=15, deadline=None)
    @given(variants(plan))
    def check(variant):
        again = parse_plan(format_plan(variant))
        assert again == variant
        H = plan_to_graph(again)
        assert is_isomorphic(G, H)
        assert is_isomorphic(plan_to_graph(plan, all_cube_holes=True),
                             plan_to_graph(again, all_cube_holes=True))
    check()


def test_node_and_edge_match_ignore_coordinates():
    a = {"feature": "HOLE", "object": "BAR", "holes": 5, "color": "wood", "xy": (1.0, 2.0)}
    assert node_match(a, {**a, "xy": (9.0, 9.0)})
    assert not node_match(a, {**a, "holes": 3})
    assert not node_match(a, {**a, "color": "red"})
    assert edge_match({"relation": "ADJ"}, {"relation": "ADJ"})
    assert not edge_match({"relation": "0"}, {"relation": "180"})


# ------------------------------------------------------------- coordinates, errors, IO

def test_coordinates_become_vertex_attributes():
    p = parse_plan("ASSEMBLY(HighestLevel) BOLT1[red](10,20) RING1 (BOLT1)(11,21) "
                   "BAR1 () (BOLT1,a)(12,22) () CUBE1[blue](50,60) (BOLT1)(13,23) () () ()")
    G = plan_to_graph(p)
    assert G.nodes["BOLT1"]["xy"] == (10.0, 20.0)
    assert G.nodes["RING1"]["xy"] == (11.0, 21.0) and G.nodes["RING1"]["color"] == "purple"
    assert G.nodes["BAR1.2"]["xy"] == (12.0, 22.0) and "xy" not in G.nodes["BAR1.1"]
    assert G.nodes["CUBE1"]["xy"] == (50.0, 60.0) and G.nodes["CUBE1.1"]["xy"] == (13.0, 23.0)
    assert G.nodes["CUBE1.1"]["color"] == "blue"
    H = graph_from_json(json.loads(json.dumps(graph_to_json(G))))
    assert nx.utils.graphs_equal(G, H)
    assert graph_to_json(G) == nx.node_link_data(H, edges="edges") | {
        "nodes": graph_to_json(H)["nodes"]}


@pytest.mark.parametrize("path", sorted(PLANS.glob("*.txt"))[:6], ids=lambda p: p.name)
def test_json_round_trip(path):
    G = plan_to_graph(read_plan(path))
    text = json.dumps(graph_to_json(G))
    assert nx.utils.graphs_equal(graph_from_json(text), G)
    assert graph_to_json(G) == nx.node_link_data(G, edges="edges")


def test_graph_from_json_rejects_garbage():
    with pytest.raises(InputError):
        graph_from_json("{not json")
    with pytest.raises(InputError):
        graph_from_json({"nodes": [{"x": 1}]})


@pytest.mark.parametrize("text, line, column, words", [
    ("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () (BOLT7) ()", 1, 47, "BOLT7"),
    ("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () (BOLT2,a) "
     "ASSEMBLY(ComplexNut) BOLT2 CUBE1 (BOLT1) () (BOLT2) ()", 1, 48, "not (yet)"),
    ("ASSEMBLY(HighestLevel) BOLT1 RING1 (BOLT1) RING1 (BOLT1) CUBE1 (BOLT1) () () ()", 1, 44,
     "twice"),
])
def test_semantics_undefined(text, line, column, words):
    with pytest.raises(InputError) as info:
        plan_to_graph(Plan(parse_plan(text).root, file="x.txt"))
    assert (info.value.file, info.value.line, info.value.column) == ("x.txt", line, column)
    assert words in info.value.message


def test_dot_has_the_thesis_look():
    text = graph_to_dot(graph("fig2-1-structure-5.txt"))
    assert text == graph_to_dot(graph("fig2-1-structure-5.txt"))      # deterministic
    assert text.count("label=\"BOLT, HEAD\"") == 3
    assert text.count("5HBAR, HOLE") == 5 and "CUBE, CENTER" in text
    assert "⊑" in text and "0°" in text and "180°" in text and "ADJ" in text
    assert "#d62728" in text and "#ffd700" in text and "#deb887" in text   # red, yellow, wood
    if shutil.which("dot"):
        out = subprocess.run(["dot", "-Tsvg"], input=text.encode(), capture_output=True,
                             timeout=60)
        assert out.returncode == 0 and b"<svg" in out.stdout


# ----------------------------------------------------------------------------- CLI

def test_cli_graph_json(capsys):
    assert main(["plan", "graph", str(FIG_4_4), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data.pop("version") == 1
    assert data == nx.node_link_data(plan_to_graph(read_plan(FIG_4_4)), edges="edges")
    assert len(data["nodes"]) == 13


def test_cli_graph_text_and_dot(capsys, tmp_path):
    out = tmp_path / "g.dot"
    assert main(["plan", "graph", str(FIG_4_4), "--dot", str(out)]) == 0
    assert out.read_text() == graph_to_dot(plan_to_graph(read_plan(FIG_4_4)))
    assert main(["plan", "graph", str(FIG_4_4)]) == 0
    assert capsys.readouterr().out.startswith("13 vertices, 23 edges, 6 objects")
    assert main(["plan", "graph", str(FIG_4_4), "--all-cube-holes", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["nodes"]) == 18
    assert main(["plan", "graph", str(FIG_4_4), "--dot", str(tmp_path / "no" / "g.dot")]) == 2


def test_cli_check_and_format(capsys, tmp_path):
    assert main(["plan", "check", str(FIG_4_4)]) == 0
    assert "feasible" in capsys.readouterr().out
    bad = tmp_path / "bad.txt"
    bad.write_text("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () ()\n")
    assert main(["plan", "check", str(bad)]) == 1
    assert "has 3 slots" in capsys.readouterr().out
    assert main(["plan", "check", str(bad), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["feasible"] is False and len(data["problems"]) == 1
    assert main(["plan", "format", str(PLANS / "fig3-18b.txt")]) == 0
    assert capsys.readouterr().out == format_plan(read_plan(PLANS / "fig3-18b.txt")) + "\n"


def test_cli_bad_input_exit_2(capsys, tmp_path):
    broken = tmp_path / "broken.txt"
    broken.write_text("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,x)")
    for cmd in ("graph", "check", "format"):
        assert main(["plan", cmd, str(broken)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"ernest: {broken}:1:42: ") and err.count("\n") == 1
    assert main(["plan", "graph", str(tmp_path / "missing.txt")]) == 2
    assert "no such file" in capsys.readouterr().err
