"""Baufix assembly detection through the engine (issue 6): thesis figures end to end."""
import json

import pytest

from baufix_kb.detect import analyze_cluster, clusters_of, detect, summarize
from baufix_kb.mfg import plan_to_graph, same_assembly
from baufix_kb.plans import parse_plan, read_plan
from baufix_kb.vision import render_scene, segment_image, truth_to_regions
from ernest import load_kb
from ernest.cli import main

PLANS = "examples/baufix/plans/"
FIGURES = ["fig3-18b", "fig3-19b", "fig4-4b", "fig3-14-structure-1", "figB-6", "fig6-1a",
           "fig3-21-with-ring", "fig3-25"]


@pytest.fixture(scope="module")
def kb():
    return load_kb("baufix")


isomorphic = same_assembly


def scene(name, seed=3):
    return render_scene([read_plan(PLANS + name + ".txt")], seed=seed, difficulty="easy")


def found_graphs(kb, data):
    s = summarize(data, detect(kb, data))
    return s, [a["_graph"] for c in s["clusters"] for a in c["assemblies"]]


@pytest.mark.parametrize("name", FIGURES)
def test_corrected_input_gives_the_ground_truth_graph(kb, name):
    image, truth = scene(name)
    s, graphs = found_graphs(kb, truth_to_regions(truth))
    gt = plan_to_graph(parse_plan(truth["assemblies"][0]["plan"]))
    assert any(isomorphic(g, gt) for g in graphs), [a["plan"] for c in s["clusters"] for a in c["assemblies"]]
    for c in s["clusters"]:
        for a in c["assemblies"]:
            parse_plan(a["plan"])  # every plan we print is a valid plan


@pytest.mark.parametrize("name", ["fig3-19b", "fig3-14-structure-1", "figB-6"])
def test_real_input_gives_the_ground_truth_graph(kb, name):
    image, truth = scene(name)
    s, graphs = found_graphs(kb, segment_image(image))
    gt = plan_to_graph(parse_plan(truth["assemblies"][0]["plan"]))
    assert any(isomorphic(g, gt) for g in graphs)


def test_nonlinear_assembly_is_found_whole(kb):
    image, truth = scene("fig3-14-structure-1")
    data = truth_to_regions(truth)
    s, _ = found_graphs(kb, data)
    biggest = max(s["clusters"], key=lambda c: c["size"])
    assert biggest["alpha"] == 1.0 and len(biggest["assemblies"]) == 1
    plan = parse_plan(biggest["assemblies"][0]["plan"])
    # two complex parts on the highest level: not a linear structure
    assert sum(1 for p in plan.root.parts if hasattr(p, "function")) == 2


# --- synthetic clusters for Fig. 6.1 -----------------------------------------------------
def box(cx, cy, w, h):
    return [[cx - w / 2, cy - h / 2], [cx + w / 2, cy - h / 2], [cx + w / 2, cy + h / 2], [cx - w / 2, cy + h / 2]]


def reg(rid, label, color, cx, cy, w, h, axis=None, **features):
    axis = axis or ([[cx - w / 2, cy], [cx + w / 2, cy]] if w >= h else [[cx, cy - h / 2], [cx, cy + h / 2]])
    return {"id": rid, "label": label, "color": color, "confidence": 1.0, "alternatives": [],
            "polygon": box(cx, cy, w, h), "center": [cx, cy], "area": w * h, "axis": axis,
            "features": {"width": min(w, h), "length": max(w, h), **features}}


def regions(*rs, pairs):
    return {"image": {"width": 640, "height": 480}, "regions": list(rs),
            "clusters": [[r["id"] for r in rs]], "adjacency": [list(p) for p in pairs]}


def test_fig_6_1a_green_bolt_takes_two_of_four_cubes(kb):
    bolt = reg(1, "BOLT", "green", 30, 100, 30, 14, axis=[[15, 100], [45, 100]], head=[15, 100])
    cubes = [reg(2 + k, "CUBE", c, 60 + 26 * k, 100, 26, 26) for k, c in enumerate(["yellow", "red", "blue", "green"])]
    data = regions(bolt, *cubes, pairs=[(1, 2), (2, 3), (3, 4), (4, 5)])
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert len(c["assemblies"]) == 1
    a = c["assemblies"][0]
    assert sorted(a["regions"]) == [1, 2, 3]
    assert c["alpha"] == pytest.approx((3 / 5) / 1)
    # with a longer (red) bolt all four cubes are taken
    bolt["color"] = "red"
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert sorted(c["assemblies"][0]["regions"]) == [1, 2, 3, 4, 5]
    bolt["color"] = "green"
    plan = parse_plan(a["plan"])
    assert [o.kind for o in plan.objects()] == ["BOLT", "CUBE", "CUBE"]


def test_fig_6_1b_bolt_pointing_away_is_not_connected(kb):
    # a red bolt -> bar -> cube assembly, and a blue bolt whose head touches the cube but
    # whose thread points away from it
    b1 = reg(1, "BOLT", "red", 30, 100, 30, 14, axis=[[15, 100], [45, 100]], head=[15, 100])
    bar = reg(2, "BAR", "wood", 55, 100, 12, 60, axis=[[55, 70], [55, 130]], bar_holes=3,
              hole_positions=[[55, 80], [55, 100], [55, 120]])
    cube = reg(3, "CUBE", "yellow", 74, 100, 26, 26)
    b2 = reg(4, "BOLT", "blue", 102, 100, 30, 14, axis=[[87, 100], [117, 100]], head=[87, 100])
    data = regions(b1, bar, cube, b2, pairs=[(1, 2), (2, 3), (3, 4)])
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert len(c["assemblies"]) == 1
    assert sorted(c["assemblies"][0]["regions"]) == [1, 2, 3]
    # and with the blue bolt turned round it is connected
    b2["features"]["head"] = [117, 100]
    b2["axis"] = [[117, 100], [87, 100]]
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert sorted(c["assemblies"][0]["regions"]) == [1, 2, 3, 4]


def test_fig_3_25_competing_labelings_rank_by_alpha(kb):
    image, truth = scene("fig3-25", seed=5)
    data = truth_to_regions(truth)
    cube = next(r for r in data["regions"] if r["label"] == "CUBE")
    cube["confidence"] = 0.6
    cube["alternatives"] = [["FELLY", 0.55]]
    s = summarize(data, detect(kb, data))
    c = next(c for c in s["clusters"] if cube["id"] in c["regions"])
    alphas = [round(x["alpha"], 4) for x in c["labelings"]]
    assert alphas == [1.0, 0.3125]
    assert c["labelings"][1]["changed"] == {str(cube["id"]): "FELLY"}


def test_cli_analyze_regions_json(tmp_path, capsys):
    image, truth = scene("fig3-18b")
    path = tmp_path / "regions.json"
    path.write_text(json.dumps(truth_to_regions(truth)))
    out = tmp_path / "out"
    assert main(["analyze", str(path), "--kb", "baufix", "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["assemblies"] >= 1
    for f in ("result.json", "plans.txt", "search_tree.dot", "annotated.png"):
        assert (out / f).exists()
    assert list(out.glob("mfg_*.dot"))
    assert json.loads((out / "result.json").read_text())["clusters"] == result["clusters"]
    text = (out / "search_tree.dot").read_text()
    assert "ASSEMBLY-ANCHOR" in text and "peripheries=2" in text


@pytest.mark.parametrize("content,words", [("", "not valid JSON"), ("{\"regions\": 3}", "regions"),
                                           ("[1, 2", "not valid JSON")])
def test_cli_bad_regions_file_exit_2(tmp_path, capsys, content, words):
    path = tmp_path / "bad.json"
    path.write_text(content)
    assert main(["analyze", str(path), "--kb", "baufix"]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and str(path) in err and "\n" not in err


def test_fig_3_23_unknown_region_on_the_line_is_hypothesised_a_bar(kb):
    # upper assembly bolt -> bar -> cube; lower bolt whose next object is an unknown wooden region
    b1 = reg(1, "BOLT", "red", 30, 100, 30, 14, axis=[[15, 100], [45, 100]], head=[15, 100])
    bar = reg(2, "BAR", "wood", 55, 100, 12, 60, axis=[[55, 70], [55, 130]], bar_holes=3,
              hole_positions=[[55, 80], [55, 100], [55, 120]])
    cube = reg(3, "CUBE", "yellow", 74, 100, 26, 26)
    b2 = reg(4, "BOLT", "blue", 30, 200, 30, 14, axis=[[15, 200], [45, 200]], head=[15, 200])
    unknown = reg(5, "UNKNOWN", "wood", 55, 200, 12, 60, axis=[[55, 170], [55, 230]], elongation=0.8)
    cube2 = reg(6, "CUBE", "red", 74, 200, 26, 26)
    data = regions(b1, bar, cube, b2, unknown, cube2, pairs=[(1, 2), (2, 3), (4, 5), (5, 6), (3, 6)])
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert sorted(c["assemblies"][0]["regions"]) == [1, 2, 3]
    hyp = {h["region"]: h for h in c["hypotheses"]}
    assert hyp[5]["hypotheses"][0] == "BAR"
    assert "line of bolt 4" in hyp[5]["reason"]


def test_fig_3_24_missing_bolt_is_expected_in_an_angular_range(kb):
    # a rhomb-nut, a bar and a felly in a row, no bolt visible
    rnut = reg(1, "RNUT", "orange", 40, 100, 10, 22)
    bar = reg(2, "BAR", "wood", 60, 100, 12, 60, axis=[[60, 70], [60, 130]], bar_holes=3,
              hole_positions=[[60, 80], [60, 100], [60, 120]])
    felly = reg(3, "FELLY", "red", 85, 100, 10, 40)
    data = regions(rnut, bar, felly, pairs=[(1, 2), (2, 3)])
    c = summarize(data, detect(kb, data), kb)["clusters"][0]
    assert c["assemblies"] == []
    exp = c["expectations"]
    assert exp and exp[0]["expects"] == "BOLT" and sorted(exp[0]["objects"]) == [1, 2, 3]
    lo, hi = exp[0]["angular_range_deg"]
    assert lo < 0.0 < hi  # the bolt is expected beyond the felly, along +x


def test_a2_misc_nut_part_one_assembly_gives_misc_and_nut_feature(kb):
    # X: BOLT1 (down) -> BAR1 hole 1 -> CUBE1; BOLT3 (from the right) -> CUBE2 -> CUBE1.
    # BOLT2 (down) goes through BAR1 hole 3 into CUBE2: both belong to X (Fig. A.6(c)).
    b1 = reg(1, "BOLT", "red", 54, 50, 14, 30, axis=[[54, 35], [54, 65]], head=[54, 35])
    bar = reg(2, "BAR", "wood", 74, 75, 60, 12, axis=[[44, 75], [104, 75]], bar_holes=3,
              hole_positions=[[54, 75], [74, 75], [94, 75]])
    c1 = reg(3, "CUBE", "yellow", 54, 100, 26, 26)
    c2 = reg(4, "CUBE", "red", 94, 100, 26, 26)
    b3 = reg(5, "BOLT", "blue", 125, 100, 30, 14, axis=[[140, 100], [110, 100]], head=[140, 100])
    b2 = reg(6, "BOLT", "yellow", 94, 50, 14, 30, axis=[[94, 35], [94, 65]], head=[94, 35])
    data = regions(b1, bar, c1, c2, b3, b2, pairs=[(1, 2), (2, 3), (3, 4), (4, 5), (6, 2), (2, 4)])
    # In 2-D, BOLT3 may as well end in CUBE2; the shipped KB tries that first (keep_first) and
    # explains the cluster without A.2. With roles first (the thesis' order) BOLT3 passes
    # through CUBE2, bar and CUBE2 are one found assembly, and BOLT2 makes it a MISC-NUT-PART.
    from dataclasses import replace
    roles_first = replace(kb, control=replace(kb.control, keep_first=False))
    c = summarize(data, detect(roles_first, data))["clusters"][0]
    assert c["alpha"] == 1.0 and len(c["assemblies"]) == 1
    a = c["assemblies"][0]
    assert "MISC-NUT-PART" in a["text_tree"]
    plan = parse_plan(a["plan"])
    bolts_in = {o.kind + (o.color or ""): sorted(s.bolt for s in o.slots if s.bolt) for o in plan.objects() if o.slots}
    # the bar holds two bolts, each cube two (BOLT3 passes through CUBE2 into CUBE1)
    assert sorted(len(v) for v in bolts_in.values()) == [2, 2, 2]


def test_linear_strategy_finds_linear_assemblies_only(kb):
    # Fig. 3.18: linear (one complex part per level) -- both strategies find it whole
    image, truth = scene("fig3-18b")
    data = truth_to_regions(truth)
    cluster = max(clusters_of(data), key=len)
    for strategy in ("linear", "discourse"):
        cr = analyze_cluster(kb, data, cluster, strategy)
        assert cr.alpha == 1.0, strategy
    linear = analyze_cluster(kb, data, cluster, "linear")
    rules = {d["rule"] for _, d in linear.result.tree.nodes(data=True)}
    assert "conjoin" not in rules and "role" in rules
    # Fig. 3.14 is nonlinear: the linear strategy cannot find it as one assembly (3.2.2)
    image, truth = scene("fig3-14-structure-1")
    data = truth_to_regions(truth)
    cluster = max(clusters_of(data), key=len)
    linear = analyze_cluster(kb, data, cluster, "linear")
    discourse = analyze_cluster(kb, data, cluster, "discourse")
    assert discourse.alpha == 1.0 and linear.alpha < 1.0
    assert analyze_cluster(kb, data, cluster, "best").strategy == "discourse"


@pytest.mark.parametrize("regions_json,words", [
    ('{"regions": [{"id": 1, "label": "BOLT", "center": [0, 0], "axis": "x"}]}', "regions[0].axis"),
    ('{"regions": [{"id": 1, "label": "FOO", "center": [0, 0], "axis": [[0, 0], [1, 0]]}]}', "'FOO'"),
    ('{"regions": [{"id": 1, "label": "BOLT", "center": [0, 0], "axis": [[0, 0], [1, 0]]}],'
     ' "clusters": [[2]]}', "unknown region 2"),
])
def test_cli_malformed_regions_exit_2(tmp_path, capsys, regions_json, words):
    path = tmp_path / "r.json"
    path.write_text(regions_json)
    assert main(["analyze", str(path), "--kb", "baufix"]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err


def test_a_loose_bolt_showing_its_whole_shaft_carries_nothing(kb):
    b1 = reg(1, "BOLT", "red", 30, 100, 30, 14, axis=[[15, 100], [45, 100]], head=[15, 100])
    bar = reg(2, "BAR", "wood", 55, 100, 12, 60, axis=[[55, 70], [55, 130]], bar_holes=3,
              hole_positions=[[55, 80], [55, 100], [55, 120]])
    cube = reg(3, "CUBE", "yellow", 74, 100, 26, 26)
    # a long loose bolt lying on the line, its tip touching the cube (length/width 4.3)
    loose = reg(4, "BOLT", "blue", 117, 100, 60, 14, axis=[[147, 100], [87, 100]], head=[147, 100])
    data = regions(b1, bar, cube, loose, pairs=[(1, 2), (2, 3), (3, 4)])
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert [sorted(a["regions"]) for a in c["assemblies"]] == [[1, 2, 3]]
    # the same bolt with only head and neck showing is screwed into the cube
    loose.update(reg(4, "BOLT", "blue", 102, 100, 30, 14, axis=[[117, 100], [87, 100]], head=[117, 100]))
    c = summarize(data, detect(kb, data))["clusters"][0]
    assert [sorted(a["regions"]) for a in c["assemblies"]] == [[1, 2, 3, 4]]


def test_a_line_crossing_a_bar_passes_its_nearest_hole():
    """A bar's estimated holes drift from the true ones (at 0.9 px/mm its face is its length
    less the outline, a spacing 15 % short), but a line crossing the bar passes one of its
    holes: a bar is on a bolt's line when its nearest hole is within half the spacing; a
    line beyond the bar's end is not."""
    from baufix_kb import geometry as geo
    bar = {"label": "BAR", "center": [50.0, 0.0], "axis": [[0.0, 0.0], [100.0, 0.0]],
           "area": 1000, "features": {"bar_holes": 5}}          # holes at 10, 30, .., 90
    bolt = {"label": "BOLT", "area": 40, "features": {"width": 4.0}}
    assert geo.hole_spacing(bar) == 20.0
    line = geo.Line((19.0, -20.0), (0.0, 1.0))                 # between holes 0 and 1
    point, hole = geo.reference_point(bar, line)
    assert hole == 0 and line.off(point) == 9.0
    assert line.off(point) <= geo.tolerance(bar, bolt, line.along(point))
    as_nut = dict(bar, label="RNUT")                           # the bolt's width alone: 4.6 px
    assert line.off(point) > geo.tolerance(as_nut, bolt, line.along(point))
    beyond = geo.Line((-12.0, -20.0), (0.0, 1.0))              # past the bar's end
    point, hole = geo.reference_point(bar, beyond)
    assert hole == 0 and beyond.off(point) > geo.tolerance(bar, bolt, beyond.along(point))
    other = {"label": "RNUT", "area": 100, "features": {}}
    assert geo.tolerance(other, bolt, 20.0) < 10.0              # the others keep theirs


def test_a_part_lying_across_the_bolt_line_does_not_cut_the_chain(kb, monkeypatch):
    """flat-hard-500058 of `ernest evaluate --seed 500000`: a loose green bolt lies over the
    assembly (orange bolt, felly, socket, green cube) where the felly meets the socket, so
    the socket touches nothing of the chain; it is reached across the loose bolt."""
    from baufix_kb import evaluation as ev, parsing
    (spec,) = [s for s in ev.generated_specs(59, seed=500000) if s.name == "flat-hard-500058"]
    scene = ev.make_scene(spec)
    data = ev.corrected_input(scene)
    want = plan_to_graph(parse_plan(scene.truth["assemblies"][0]["plan"]))

    def found():
        s = summarize(data, detect(kb, data))
        return any(same_assembly(a["_graph"], want) for c in s["clusters"] for a in c["assemblies"])
    assert found()
    monkeypatch.setattr(parsing, "BRIDGE", False)
    assert not found()
