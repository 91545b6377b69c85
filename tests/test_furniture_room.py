"""The room model of Fig. 3.26 through the same engine and the same domain functions."""
from __future__ import annotations

import json
import pathlib

import pytest

import ernest
import ernest.job
from ernest.cli import main
from ernest.grammar import knowledge_base_to_grammar
from ernest.instances import bracketed, walk
from furniture_kb.scene import parse_scene

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples" / "furniture"


@pytest.fixture(scope="module")
def kb():
    return ernest.load_kb("room")


def analyse(kb, text):
    return ernest.analyze(kb, parse_scene(text, kb.hooks["reader"].args["types"], "room.yaml"))


def sub(inst, concept):
    """The topmost instances of ``concept`` below ``inst``."""
    out, stack = [], [inst]
    while stack:
        node = stack.pop()
        if node.concept == concept:
            out.append(node)
            continue
        stack.extend(i for _, i in node.parts)
    return out


def test_room_example(kb):
    ds = ernest.job.read_input(kb, str(EXAMPLES / "room.yaml"))
    r = ernest.analyze(kb, ds)
    assert r.accepted
    [room] = r.best.roots
    assert room.concept == "ROOM-SCENE"
    # a room scene with furniture is the space providing part of the next one
    assert [c for c, _ in [(i.concept, i) for _, i in room.parts]] == ["ROOM-SCENE", "TABLE-SCENE"]
    [table] = sub(room, "TABLE-SCENE")
    assert bracketed(table) == "TABLE-SCENE(TABLE-SCENE(TABLE-SCENE(TABLE1 CHAIR1) CHAIR2) CHAIR1)"
    [shelves] = sub(room, "SHELF-SCENE")
    carried = sub(shelves, "CARRIED-PART")
    assert sorted(sorted(c.primitives) for c in carried) == [
        ["book-1", "book-2", "book-3", "shelf-low"], ["book-4", "book-5", "shelf-mid"]]
    # left out: the empty shelf (Fig. 3.26: a carried part carries something), the book on
    # the table and the lamp
    assert set(ds.primitives[i].id for i in range(len(ds.primitives))) - room.primitives == {
        "shelf-top", "book-on-table", "lamp"}
    # scenes sharing the rack and the room were conjoined (X△Y, 3.2.2)
    conjoins = [d for _, d in r.tree.nodes(data=True) if d["rule"] == "conjoin"]
    assert len(conjoins) == 2
    # every feature is used at most once
    used = [tuple(u) for u in room.attributes["used"]]
    assert len(used) == len(set(used)) == 2 * sum(1 for n in walk(room) if n.attributes.get("link"))


def test_room_grammar_is_fig_3_26(kb):
    g = knowledge_base_to_grammar(kb)
    assert g.productions["ROOM-SCENE"] == (("SPACE-PROVIDING-PART", "SPACE-CONSUMING-PART"),)
    assert g.productions["SHELF-SCENE"] == (("CARRIER-PART", "CARRIED-PART"),)
    assert g.productions["CARRIED-PART"] == (("C-SPC-PROV-PRT", "C-SPC-CONS-PRT"),)
    spec = {c: set(kb.specializations(c)) - {c} for c in
            ("SPACE-PROVIDING-PART", "SPACE-CONSUMING-PART", "CARRIER-PART", "C-SPC-PROV-PRT")}
    assert spec == {"SPACE-PROVIDING-PART": {"ROOM", "ROOM-SCENE"},
                    "SPACE-CONSUMING-PART": {"TABLE-SCENE", "SHELF-SCENE"},
                    "CARRIER-PART": {"RACK", "SHELF-SCENE"},
                    "C-SPC-PROV-PRT": {"SHELF", "CARRIED-PART"}}


SCENE = """items:
  - {id: room, type: room, position: [0, 0]}
  - {id: t, type: table2, position: [0, 0]}
  - {id: c, type: chair1, position: [0.75, 0], yaw: 180}
"""


def test_table_scene_in_a_room(kb):
    r = analyse(kb, SCENE)
    [room] = r.best.roots
    assert bracketed(room) == "ROOM-SCENE(ROOM TABLE-SCENE(TABLE2 CHAIR1))"


def test_no_room_no_room_scene(kb):
    r = analyse(kb, SCENE.replace("  - {id: room, type: room, position: [0, 0]}\n", ""))
    assert not r.accepted


def test_scene_outside_the_room_is_left_out(kb):
    r = analyse(kb, SCENE + "  - {id: t2, type: table2, position: [9, 0]}\n"
                            "  - {id: c2, type: chair1, position: [9.75, 0], yaw: 180}\n")
    [room] = r.best.roots
    assert sorted(room.primitives) == ["c", "room", "t"]


def test_cli_room(tmp_path, capsys):
    assert main(["analyze", str(EXAMPLES / "room.yaml"), "--kb", "room", "--out", str(tmp_path),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["furniture"]["left_out"] == ["shelf-top", "book-on-table", "lamp"]
    assert (tmp_path / "scene.png").stat().st_size > 0
    assert "C-SPC-PROV-PRT" in (tmp_path / "structures.txt").read_text()


def test_both_kbs_bundled_and_valid(capsys):
    assert main(["kb", "list", "--json"]) == 0
    kbs = json.loads(capsys.readouterr().out)["kbs"]
    assert {"furniture", "room"} <= set(kbs)
    for name in ("furniture", "room"):
        assert main(["kb", "check", name]) == 0
    assert "ok" in capsys.readouterr().out
