"""The furniture domain (thesis 3.4.2): table scenes parsed by the generic engine."""
from __future__ import annotations

import json
import math
import os
import pathlib

import pytest
from hypothesis import given, settings, strategies as st

import ernest
import ernest.job
from ernest.cli import main
from ernest.errors import InputError
from ernest.grammar import knowledge_base_to_grammar
from ernest.instances import bracketed, walk
from furniture_kb.report import syntax_tree_text
from furniture_kb.scene import parse_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "furniture"


@pytest.fixture(scope="module")
def kb():
    return ernest.load_kb("furniture")


def types(kb):
    return kb.hooks["reader"].args["types"]


def analyse(kb, text):
    return ernest.analyze(kb, parse_scene(text, types(kb), "scene.yaml"))


def scenes(result):
    return [r for r in result.best.roots if r.concept == "TABLE-SCENE"]


def chain(inst):
    """The items attached along the left spine of a linear structure, bottom first."""
    out = []
    node = inst
    while node.primitive is None:
        out.append(node.parts[1][1].primitive.id)
        node = node.parts[0][1]
    out.append(node.primitive.id)
    return list(reversed(out))


def scene_yaml(items):
    return "items:\n" + "".join(
        f"  - {{id: {i}, type: {t}, position: [{x}, {y}, {z}], yaw: {yaw}}}\n"
        for i, t, x, y, z, yaw in items)


# ---------------------------------------------------------------------------------------
# the thesis example (Fig. 3.28)
# ---------------------------------------------------------------------------------------
def test_fig3_28_structure(kb):
    ds = ernest.job.read_input(kb, str(EXAMPLES / "fig3-28.yaml"))
    r = ernest.analyze(kb, ds)
    assert r.accepted
    [scene] = scenes(r)
    assert bracketed(scene) == "TABLE-SCENE(TABLE-SCENE(TABLE-SCENE(TABLE1 CHAIR1) CHAIR2) CHAIR1)"
    # the nearest chair ends on the lowest level; the chain is ordered by distance
    assert chain(scene) == ["table", "chair-right-front", "armchair-head", "chair-left-back"]
    distances = [n.attributes["distance"] for n in walk(scene) if n.primitive is None]
    assert distances == sorted(distances, reverse=True)           # top of the tree first
    assert "chair-on-table" not in scene.primitives                # Fig. 3.28(b)
    assert "chair-turned-away" not in scene.primitives
    # roles as in Fig. 3.28(c)
    assert [r for r, _ in scene.parts] == ["TABLE-PART", "CHAIR-PART"]
    text = syntax_tree_text(scene)
    assert text.splitlines()[:3] == ["TABLE-SCENE", "├── TABLE-PART", "│   └── TABLE-SCENE"]
    # all items in range were considered as further components, nearest first (3.4.2)
    t = r.tree
    first_role = min(n for n, d in t.nodes(data=True) if isinstance(n, int) and d["rule"] == "role")
    links = [t.nodes[c]["detail"].split()[0] for c in t.successors(first_role)
             if t.nodes[c]["rule"] == "link"]
    assert links == ["chair-right-front", "armchair-head", "chair-left-back"]
    # features used: one place of the table per chair, each chair's front once
    used = scene.attributes["used"]
    assert len(used) == 6 and len({tuple(u) for u in used}) == 6


def test_several_tables(kb):
    ds = ernest.job.read_input(kb, str(EXAMPLES / "several-tables.yaml"))
    r = ernest.analyze(kb, ds)
    found = scenes(r)
    assert [sorted(s.primitives) for s in found] == [
        sorted(["t1", "t2", "c1", "c2", "c3", "c4", "c5"]), sorted(["t3", "a1", "a2"])]
    big = found[0]
    two_tables = [n for n in walk(big) if n.concept == "TABLE-SCENE" and n.modality == 1]
    assert len(two_tables) == 1
    assert [role for role, _ in two_tables[0].parts] == ["TABLE-PART", "TABLE-PART#2"]
    # the lone table and the sofa are in no tree; nothing was hypothesised top-down
    assert [repr(x) for x in r.best.roots if x.concept != "TABLE-SCENE"] == []
    assert not any(d["rule"] == "expand" for _, d in r.tree.nodes(data=True))


def test_two_tables_make_table_part_table_part(kb):
    r = analyse(kb, (EXAMPLES / "two-tables.yaml").read_text())
    [scene] = scenes(r)
    assert bracketed(scene) == "TABLE-SCENE(TABLE1 TABLE1)"
    assert scene.modality == 1
    assert scene.attributes["link"]["a"] == ["t1", "right-front"]


# ---------------------------------------------------------------------------------------
# hand-made scenes
# ---------------------------------------------------------------------------------------
def test_chair_on_table_is_left_out(kb):
    r = analyse(kb, scene_yaml([("t", "table2", 0, 0, 0, 0), ("c", "chair1", 0, 0, 0.72, 0),
                                ("d", "chair1", 0.8, 0, 0, 180)]))
    [scene] = scenes(r)
    assert sorted(scene.primitives) == ["d", "t"]


def test_nearest_chair_lowest(kb):
    # chairs at the four places of a square table, at growing distances from the places
    items = [("t", "table2", 0, 0, 0, 0)]
    for k, (dx, dy, yaw, off) in enumerate([(1, 0, 180, 0.12), (0, 1, -90, 0.02),
                                            (-1, 0, 0, 0.2), (0, -1, 90, 0.07)]):
        r = 0.5 + 0.25 + off
        items.append((f"c{k}", "chair1", dx * r, dy * r, 0, yaw))
    r = analyse(kb, scene_yaml(items))
    [scene] = scenes(r)
    assert chain(scene) == ["t", "c1", "c3", "c0", "c2"]


def test_no_tables_is_not_accepted(kb):
    r = analyse(kb, scene_yaml([("c", "chair1", 0, 0, 0, 0), ("s", "sofa", 2, 0, 0, 0)]))
    assert not r.accepted and r.reason == "exhausted"


def test_table_alone_is_no_table_scene(kb):
    r = analyse(kb, scene_yaml([("t", "table1", 0, 0, 0, 0), ("c", "chair1", 3, 0, 0, 0)]))
    assert not r.accepted
    assert r.reason == "exhausted"
    assert {d["rule"] for _, d in r.tree.nodes(data=True)} == {"initial", "start", "drop"}


def greedy_oracle(kb, items, rng):
    """Independent greedy parse of one table with chairs (3.4.2): repeatedly take the
    chair whose front is nearest to a free place of the table, while within range."""
    t = types(kb)
    ds = parse_scene(scene_yaml(items), t)
    places = {n: f["at"] for n, f in ds.primitives[0].data["features"].items()}
    chairs = {p.id: p.data["features"]["front"]["at"] for p in ds.primitives[1:]}
    order, free = [], dict(places)
    while True:
        best = None
        for k, (cid, front) in enumerate(chairs.items()):
            for n, at in free.items():
                d = math.dist(front, at)
                if d <= rng and (best is None or d < best[0] - 1e-12):
                    best = (d, cid, n)
        if best is None:
            return order
        order.append(best[1])
        del chairs[best[1]]
        del free[best[2]]


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.6, 1.6), st.floats(-1.6, 1.6),
                          st.sampled_from([0, 90, 180, -90, 45])), min_size=1, max_size=6))
def test_one_table_matches_greedy_oracle(kb, chairs):
    items = [("t", "table1", 0, 0, 0, 0)] + [
        (f"c{k}", "chair1", round(x, 3), round(y, 3), 0, yaw) for k, (x, y, yaw) in enumerate(chairs)]
    expected = greedy_oracle(kb, items, kb.data["range"])
    r = analyse(kb, scene_yaml(items))
    if not expected:
        assert not r.accepted
        return
    [scene] = scenes(r)
    assert chain(scene) == ["t"] + expected


def test_grammar_is_the_thesis_cfg(kb):
    g = knowledge_base_to_grammar(kb)
    assert g.productions["TABLE-SCENE"] == (("TABLE-PART", "CHAIR-PART"), ("TABLE-PART", "TABLE-PART"))
    # the alternatives of TABLE-PART and CHAIR-PART are their specializations
    assert set(kb.specializations("TABLE-PART")) - {"TABLE-PART"} == {"TABLE-SCENE", "TABLE1", "TABLE2"}
    assert set(kb.specializations("CHAIR-PART")) - {"CHAIR-PART"} == {"CHAIR1", "CHAIR2"}


# ---------------------------------------------------------------------------------------
# the command line and bad input
# ---------------------------------------------------------------------------------------
def test_cli_analyze_writes_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(EXAMPLES / "fig3-28.yaml"), "--kb", "furniture",
                 "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    f = printed["furniture"]
    assert f["scenes"][0]["structure"] == "TABLE-SCENE(TABLE-SCENE(TABLE-SCENE(TABLE1 CHAIR1) CHAIR2) CHAIR1)"
    assert f["left_out"] == ["chair-on-table", "chair-turned-away", "rack"]
    for name in ("result.json", "structures.txt", "structures.json", "scene.png", "scene.svg",
                 "search_tree.dot"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "scene.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "structures.txt").read_text()
    assert "left out: chair-on-table, chair-turned-away, rack" in text
    data = json.loads((out / "structures.json").read_text())
    assert data["scenes"][0]["tree"]["concept"] == "TABLE-SCENE"


def test_cli_text_output_and_no_table_exit_1(tmp_path, capsys):
    scene = tmp_path / "s.json"
    scene.write_text(json.dumps({"items": [{"id": "c", "type": "chair1", "position": [0, 0]}]}))
    assert main(["analyze", str(scene), "--kb", "furniture", "--out", str(tmp_path / "o")]) == 1
    assert "no interpretation" in capsys.readouterr().out
    assert "no TABLE-SCENE found" in (tmp_path / "o" / "structures.txt").read_text()


@pytest.mark.parametrize("text, where, message", [
    ("", None, "empty scene file"),
    ("items: [\n", (2, 1), "YAML syntax error"),
    ("- 1\n", (1, 1), "mapping"),
    ("itemz: []\n", (1, 1), "unknown key 'itemz'"),
    ("items:\n  - {id: a, type: table1, position: [0, 0]}\n  - {id: b, type: desk, position: [1, 0]}\n",
     (3, 19), "unknown type 'desk'"),
    ("items:\n  - {id: a, type: table1}\n", (2, 5), "missing 'position'"),
    ("items:\n  - {id: a, type: table1, position: [0, x]}\n", (2, 37), "'position'"),
    ("items:\n  - {id: a, type: table1, position: [0, 0]}\n  - {id: a, type: chair1, position: [1, 0]}\n",
     (3, 10), "duplicate id 'a'"),
    ("items:\n  - {id: a, type: chair1, position: [0, 0], yaw: north}\n", (2, 50), "'yaw'"),
    ("items:\n  - {id: a, type: chair1, position: [.nan, 0]}\n", (2, 37), "'position'"),
    ("items:\n  - {id: a, type: chair1, position: [0, 0], yaw: .inf}\n", (2, 50), "'yaw'"),
    ("items: {a: 1}\n", (1, 8), "list 'items'"),
    ("items:\n  - 3\n", (2, 5), "expected a mapping"),
    ("items:\n  - {id: a, type: chair1, position: [0, 0], size: [1, 0, 1]}\n", (2, 51), "'size'"),
])
def test_malformed_scene_files_exit_2(tmp_path, capsys, text, where, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["analyze", str(path), "--kb", "furniture"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(path) in err
    if where is not None:
        assert f"{path}:{where[0]}:{where[1]}:" in err


def test_missing_scene_file_exit_2(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "none.yaml"), "--kb", "furniture"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_parse_scene_raises_input_error_with_line(kb):
    with pytest.raises(InputError) as exc:
        parse_scene("items:\n  - {id: a, type: stool, position: [0, 0]}\n", types(kb), "s.yaml")
    assert exc.value.file == "s.yaml" and exc.value.line == 2


def test_engine_has_no_furniture_words():
    words = ("TABLE", "CHAIR", "furniture", "SHELF", "ROOM-SCENE")
    for path in (ROOT / "ernest").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        for w in words:
            assert w not in text, f"{path.name} mentions {w}"


def test_doctests_of_furniture_kb():
    import doctest
    import importlib
    for name in ("", ".geometry", ".scene", ".drawing", ".report", ".functions"):
        module = importlib.import_module(f"furniture_kb{name}")
        failed, _ = doctest.testmod(module)
        assert failed == 0, name


@st.composite
def random_scenes(draw):
    """A few tables and chairs on a 4 m x 4 m floor, positions on a 5 cm grid."""
    n_tables = draw(st.integers(1, 3))
    n_chairs = draw(st.integers(0, 7))
    coord = st.integers(-40, 40).map(lambda v: v * 0.05)
    items = []
    for k in range(n_tables):
        items.append((f"t{k}", draw(st.sampled_from(["table1", "table2"])), draw(coord), draw(coord),
                      0, draw(st.sampled_from([0, 90, 30]))))
    for k in range(n_chairs):
        items.append((f"c{k}", draw(st.sampled_from(["chair1", "chair2"])), draw(coord), draw(coord),
                      0, draw(st.sampled_from([0, 90, 180, -90, 45]))))
    return items


@settings(max_examples=30, deadline=None)
@given(random_scenes())
def test_random_scenes_are_consistent_and_maximal(kb, items):
    """Invariants of the parse (3.4.2): every feature is used at most once, every joined
    pair is within range, and the result is maximal -- no item left out has a free feature
    in range of a free feature of a scene or of another item left out that it mates with."""
    ds = parse_scene(scene_yaml(items), types(kb))
    r = ernest.analyze(kb, ds)
    rng = kb.data["range"]
    prims = {p.id: p for p in ds.primitives}
    found = scenes(r) if r.accepted else []
    used = []
    for s in found:
        used += [tuple(u) for u in s.attributes["used"]]
        for n in walk(s):
            if n.attributes.get("link"):
                assert n.attributes["link"]["distance"] <= rng + 1e-9
    assert len(used) == len(set(used))
    used = set(used)
    in_scene = set().union(*(s.primitives for s in found)) if found else set()
    left = [pid for pid in prims if pid not in in_scene]
    mates = {("place", "front"), ("front", "place"), ("place", "place")}

    def free(pid):
        return [(n, f) for n, f in prims[pid].data["features"].items() if (pid, n) not in used]

    for pid in left:
        partners = [q for q in in_scene] + [q for q in left if q != pid and
                                            (prims[pid].concept.startswith("TABLE") or
                                             prims[q].concept.startswith("TABLE"))]
        for q in partners:
            for _, f in free(pid):
                for _, g in free(q):
                    if (f["kind"], g["kind"]) in mates:
                        assert math.dist(f["at"], g["at"]) > rng, (pid, q)
