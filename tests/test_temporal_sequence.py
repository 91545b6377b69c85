"""render-sequence: frames of a two-handed construction and their truth (thesis 3.3.2)."""
import json

import pytest

from baufix_kb.jsonfiles import check_sequence
from baufix_kb.plans import parse_plan
from baufix_kb.temporal.construction import chain_ids, construction, poset_text
from baufix_kb.temporal.sequence import render_sequence
from ernest.cli import main
from cli_schemas import check_schema

FIG321 = ("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
          "ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1 (BOLT2) () (BOLT1) ()")


def replay(truth):
    """The table after every pick/place, computed from the actions alone."""
    table = {oid for oid, o in truth["objects"].items() if o["kind"] == "part"}
    out = [set(table)]
    for a in truth["actions"]:
        if a["action"] == "pick":
            table.discard(a["object"])
        elif a["action"] == "place":
            table.add(a["object"])
        else:
            continue
        out.append(set(table))
    return out


def test_construction_is_two_handed_and_gives_the_thesis_poset():
    c = construction([parse_plan(FIG321)])
    assert poset_text(c.objects["A1"].poset) == "BOLT1 ⊑ RING1 ⊑ BAR1 ⊑ {BOLT2 ⊑ CUBE1}"
    hands = [None, None]
    for s in c.steps:              # never more than one thing per hand
        if s.action == "pick":
            h = s.hand
            assert hands[h] is None
            hands[h] = s.object
        elif s.action == "connect":
            assert hands[0] is not None and hands[1] == s.object
            hands[1] = None
        else:
            assert hands[1] is None
            hands[0] = None
    assert sorted(chain_ids(c.objects["A1"].poset)) == sorted(
        f"A1.{n}" for n in ("BOLT1", "RING1", "BAR1", "BOLT2", "CUBE1"))


def test_frames_follow_the_actions_and_the_ring_is_hidden_at_the_end():
    seq = render_sequence([parse_plan(FIG321)], seed=5, difficulty="hidden", size=(400, 300))
    t = json.loads(json.dumps(seq.truth))
    check_sequence(t)
    assert len(seq.frames) == len(t["frames"]) == len(replay(t))
    for f, expect in zip(t["frames"], replay(t)):
        assert set(f["objects"]) == expect
        assert {p["object"] for p in f["parts"]} - {o for o in f["visible"] if o.startswith("L")} == expect
    assert t["hidden"] == {"object": "A1", "part": "RING1"}
    last = t["frames"][-1]
    names = {p["name"] for p in last["parts"] if p["object"] == "A1"}
    assert names == {"BOLT1", "BAR1", "BOLT2", "CUBE1"}
    # untouched objects stay where they were
    first = {p["object"]: p["polygon"] for p in t["frames"][0]["parts"]}
    second = {p["object"]: p["polygon"] for p in t["frames"][1]["parts"]}
    assert all(second[o] == first[o] for o in second if o in first)
    assert seq.frames[0].shape == (300, 400, 3)


def test_cli_writes_frames_and_truth(tmp_path, capsys):
    plan = tmp_path / "p.txt"
    plan.write_text(FIG321 + "\n")
    out = tmp_path / "seq"
    assert main(["render-sequence", str(plan), "--out", str(out), "--seed", "2", "--size", "320x240",
                 "--json"]) == 0
    summary = check_schema("render-sequence", json.loads(capsys.readouterr().out))
    truth = json.loads((out / "truth.json").read_text())
    assert len(summary["frames"]) == len(truth["frames"]) == 9
    assert all((out / f["file"]).exists() for f in truth["frames"])
    assert truth["hidden"] is None


@pytest.mark.parametrize("argv", [["render-sequence", "--out", "x"],
                                  ["render-sequence", "missing.txt", "--out", "x"]])
def test_bad_input_is_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_doctests():
    import doctest
    from baufix_kb.temporal import construction as C, sequence as S
    for mod in (C, S):
        assert doctest.testmod(mod).failed == 0, mod.__name__


def test_photo_renderer_tiny():
    pytest.importorskip("mitsuba")
    seq = render_sequence([parse_plan("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()")], seed=1,
                          size=(64, 48), renderer="photo", samples=1)
    t = json.loads(json.dumps(seq.truth))
    check_sequence(t)
    assert len(seq.frames) == 4 and seq.frames[0].shape == (48, 64, 3)
    for f, expect in zip(t["frames"], replay(t)):
        assert {p["object"] for p in f["parts"]} == expect      # the objects on the table, drawn
    assert {p["name"] for p in t["frames"][-1]["parts"]} == {"BOLT1", "CUBE1"}
