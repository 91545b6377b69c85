"""Action detection (Fig. 3.20), fusion with assembly detection (Fig. 3.21) and ``watch``."""
import json

import numpy as np
import pytest

from baufix_kb.mfg import plan_to_graph, same_assembly
from baufix_kb.plans import format_plan, parse_plan
from baufix_kb.temporal.actions import Observed, SceneModel, load_rules
from baufix_kb.temporal.fusion import fuse, plan_posets
from baufix_kb.temporal.sequence import render_sequence
from baufix_kb.vision.imageio import write_image
from ernest.cli import main
from cli_schemas import check_schema

FIG321 = ("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
          "ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1 (BOLT2) () (BOLT1) ()")


def test_fig_3_21_fusion_inserts_the_ring_detection_missed():
    # what cluster analysis found without the purple ring: BOLTb ⊑ CUBE and BOLTo ⊑ BAR ⊑ CUBE
    detected = parse_plan("ASSEMBLY(HighestLevel) BOLT1[blue] ASSEMBLY(ComplexNut) BOLT2[orange] "
                          "BAR1 (BOLT2,a) () () CUBE1[yellow] (BOLT2) () (BOLT1) ()")
    assert plan_posets(detected) == ["BOLT1 ⊑ CUBE1", "BOLT2 ⊑ BAR1 ⊑ CUBE1"]
    # what action detection derived: BOLTo ⊑ RING ⊑ BAR ⊑ {BOLTb ⊑ CUBE}
    names = {"o": ("BOLT", "orange"), "r": ("RING", "purple"), "b": ("BAR", "wood"),
             "B": ("BOLT", "blue"), "c": ("CUBE", "yellow")}
    fused, inserted, unresolved = fuse(detected, ["o", "r", "b", ["B", "c"]], names)
    assert [i["part"] for i in inserted] == ["RING1"] and not unresolved
    truth = plan_to_graph(parse_plan(FIG321))
    assert same_assembly(plan_to_graph(fused), truth)
    assert not same_assembly(plan_to_graph(detected), truth)
    # nothing missing: nothing changes
    again, inserted, _ = fuse(fused, ["o", "r", "b", ["B", "c"]], names)
    assert format_plan(again) == format_plan(fused) and inserted == []


def run(model, events):
    for kind, oid, items in events:
        if kind == "-":
            model.disappears(oid, 0)
        else:
            model.appears(Observed(oid, items), 0)
    return [h["action"] for h in model.hypotheses]


def table(model, parts):
    for oid, label in parts:
        model.table[oid] = Observed(oid, [(label, None)])


def test_connect_needs_a_bolt_part_and_a_misc_or_nut_part():
    m = SceneModel(load_rules())
    table(m, [("b1", "BAR"), ("b2", "BAR"), ("c", "CUBE")])
    # two bars in the hands: no mating features to join them; the cube's disappearance is
    # not a pick (no hand free) -- it can only have left the view
    assert run(m, [("-", "b1", None), ("-", "b2", None), ("-", "c", None)]) == ["pick", "pick", "remove"]
    m = SceneModel(load_rules())
    table(m, [("r", "RING"), ("o", "BOLT"), ("c", "CUBE")])
    acts = run(m, [("-", "r", None), ("-", "o", None), ("-", "c", None)])
    assert acts == ["pick", "pick", "connect", "pick"]
    # the bolt is the bolt-part although it was picked second
    assert m.hands[0].chain == ["o", "r"] or m.hands[1].chain == ["o", "r"]


def test_place_of_what_a_hand_holds_and_introduction_of_new_objects():
    m = SceneModel(load_rules())
    table(m, [("o", "BOLT"), ("c", "CUBE")])
    acts = run(m, [("-", "o", None), ("+", "n", [("RING", None)]), ("+", "o2", [("BOLT", None)])])
    assert acts == ["pick", "introduce", "place"]
    assert m.hands == [None, None] and set(m.table) == {"c", "n", "o2"}


def test_a_rule_file_with_an_unknown_condition_is_refused(tmp_path):
    from ernest.errors import InputError
    bad = tmp_path / "r.yaml"
    bad.write_text("format: ernest-action-rules\nversion: 1\nrules:\n"
                   "  - {action: pick, event: disappears, when: [{levitates: [h]}], effects: []}\n")
    with pytest.raises(InputError, match="unknown condition 'levitates'"):
        load_rules(bad)


@pytest.fixture(scope="module")
def fig321_sequence(tmp_path_factory):
    d = tmp_path_factory.mktemp("seq")
    seq = render_sequence([parse_plan(FIG321)], seed=4, difficulty="hidden")
    files = []
    for f, image in zip(seq.truth["frames"], seq.frames):
        write_image(str(d / f["file"]), image)
        files.append(str(d / f["file"]))
    (d / "truth.json").write_text(json.dumps(seq.truth))
    return d, files, seq


def test_watch_recovers_the_hidden_ring(fig321_sequence, tmp_path, capsys):
    d, files, seq = fig321_sequence
    out = tmp_path / "w"
    mem = tmp_path / "mem.sqlite"
    assert main(["watch", *files, "--kb", "baufix", "--out", str(out), "--truth",
                 str(d / "truth.json"), "--memory", str(mem), "--json"]) == 0
    result = check_schema("watch", json.loads(capsys.readouterr().out))
    acts = [h["action"] for f in result["frames"] for h in f["hypotheses"]]
    true = [a["action"] for a in seq.truth["actions"]]
    assert acts == true                      # every pick, connect and place hypothesised
    (a,) = result["assemblies"]
    assert a["action_poset_text"].startswith("BOLT[orange] ⊑ RING[purple] ⊑ BAR[wood] ⊑ {BOLT[blue] ⊑ CUBE")
    assert [i["label"] for i in a["fused"]["inserted"]] == ["RING"]
    assert result["evaluation"]["assemblies"] == [{"object": a["object"], "detected_exact": False,
                                                   "fused_exact": True}]
    assert (out / "annotated.png").exists() and (out / "watch.json").exists()
    from baufix_kb.mfg import graph_from_json
    g = graph_from_json(a["fused"]["mating_feature_graph"])
    assert same_assembly(g, plan_to_graph(parse_plan(FIG321)))
    # the memory learnt the fused plan: the last frame is recognised without a parse
    assert a["memory"]["hit"] is None and set(a["memory"]["entries"]) == {"clusters", "points", "plans", "graphs"}
    assert main(["memory", "recognize", files[-1], "--memory", str(mem), "--json"]) == 0
    recs = [r for r in check_schema("memory-recognize", json.loads(capsys.readouterr().out))["recognized"]
            if r["hit"]]
    assert len(recs) == 1 and recs[0]["hit"] == "clusters" and not recs[0]["analysed"]
    assert same_assembly(plan_to_graph(parse_plan(recs[0]["plan"])), plan_to_graph(parse_plan(FIG321)))


def one_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_bad_input(fig321_sequence, tmp_path, capsys):
    d, files, seq = fig321_sequence
    assert "at least one FRAME" in one_line(capsys, ["watch", "--kb", "baufix"])
    small = tmp_path / "small.png"
    write_image(str(small), np.zeros((100, 120, 3), np.uint8))
    assert "different sizes" in one_line(capsys, ["watch", files[0], str(small), "--kb", "baufix"])
    line = one_line(capsys, ["watch", *files[:3], "--kb", "baufix", "--truth", str(d / "truth.json")])
    assert "truth.json" in line and "frames" in line
    bad = tmp_path / "t.json"
    bad.write_text(json.dumps({"format": "ernest-baufix-truth"}))
    assert "t.json" in one_line(capsys, ["watch", *files, "--kb", "baufix", "--truth", str(bad)])


def test_doctests():
    import doctest
    from baufix_kb.temporal import actions, fusion, observe
    for mod in (actions, fusion, observe):
        assert doctest.testmod(mod).failed == 0, mod.__name__


def test_fusion_gives_each_chain_its_own_bolt_of_one_colour():
    detected = parse_plan("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
                          "ASSEMBLY(ComplexNut) BOLT2[orange] CUBE1[blue] (BOLT2) () (BOLT1) ()")
    names = {"o1": ("BOLT", "orange"), "r1": ("RING", "purple"), "b": ("BAR", "wood"),
             "o2": ("BOLT", "orange"), "r2": ("RING", "purple"), "c": ("CUBE", "blue")}
    fused, inserted, unresolved = fuse(detected, ["o1", "r1", "b", ["o2", "r2", "c"]], names)
    assert [(i["part"], i["bolt"]) for i in inserted] == [("RING2", "BOLT2")] and not unresolved
    truth = parse_plan("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
                       "ASSEMBLY(ComplexNut) BOLT2[orange] RING2 (BOLT2) CUBE1[blue] (BOLT2) () (BOLT1) ()")
    assert same_assembly(plan_to_graph(fused), plan_to_graph(truth))
