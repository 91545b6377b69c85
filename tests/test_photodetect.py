"""Detection on photographs (issue 11, part 4): corrected input from a photo's truth and
mask, the camera file, cube holes under perspective, plans the semantics accepts."""
import copy
import json

import numpy as np
import pytest

from baufix_kb import geometry as geo
from baufix_kb import photogeom, viewcam
from baufix_kb.detect import detect, read_scene, summarize
from baufix_kb.jsonfiles import check_regions
from baufix_kb.mfg import plan_to_graph, same_assembly
from baufix_kb.plans import parse_plan
from baufix_kb.vision.phototruth import photo_truth_regions
from ernest import load_kb
from ernest.cli import main
from ernest.errors import InputError


@pytest.fixture(scope="module")
def kb():
    return load_kb("baufix")


def camera(elevation=45.0, azimuth=30.0, distance=400.0):
    from baufix_kb.photo.camera import Camera
    return Camera(elevation_deg=elevation, azimuth_deg=azimuth, distance_mm=distance,
                  width=320, height=240)


# --------------------------------------------------------------------- corrected input
PLAN = ("ASSEMBLY(HighestLevel) BOLT1[red] BAR1 () (BOLT1,a) () "
        "CUBE1[yellow] (BOLT1) () () ()")


@pytest.fixture(scope="module")
def rendered():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo.random_scenes import build
    from baufix_kb.photo.render import render_photo
    scene = build([PLAN], seed=5, difficulty="a")
    return render_photo(scene, seed=5, size=(160, 120), samples=2, difficulty="a", jpeg=False)


def test_corrected_photo_input_gives_the_truth_graph(kb, rendered):
    _, mask, truth = rendered
    data = photo_truth_regions(truth, mask)
    s = summarize(data, detect(kb, data))
    graphs = [a["_graph"] for c in s["clusters"] for a in c["assemblies"]]
    gt = plan_to_graph(parse_plan(truth["assemblies"][0]["plan"]))
    assert any(same_assembly(g, gt) for g in graphs), [a["plan"] for c in s["clusters"]
                                                      for a in c["assemblies"]]


def test_photo_truth_regions_validate_and_carry_truth(rendered):
    _, mask, truth = rendered
    data = photo_truth_regions(truth, mask)
    check_regions(json.loads(json.dumps(data)))       # docs/schemas/regions.schema.json
    by = {p["id"]: p for p in truth["parts"]}
    assert {r["id"] for r in data["regions"]} == {p["id"] for p in truth["parts"] if p["visible_px"] >= 12}
    for r in data["regions"]:
        assert r["label"] == by[r["id"]]["label"] and r["color"] == by[r["id"]]["color"]
        assert r["area"] == by[r["id"]]["visible_px"]
        if r["label"] == "BAR":
            assert r["features"]["bar_holes"] == by[r["id"]]["holes"]
    # the three parts of one assembly touch in the image: one cluster
    assert sorted(len(c) for c in data["clusters"]) == [3]


def test_photo_truth_regions_refuse_a_mask_of_another_size():
    truth = {"image": {"width": 4, "height": 3}, "parts": []}
    with pytest.raises(InputError, match="mask"):
        photo_truth_regions(truth, np.zeros((5, 5), np.uint8))


# --------------------------------------------------------------------- geometry under perspective
def _bolt_region(P, head, tip, rid):
    h, t = viewcam.project(P, [head, tip])
    c = (h + t) / 2
    return {"id": rid, "label": "BOLT", "color": "red", "center": c.tolist(),
            "axis": [h.tolist(), t.tolist()], "area": 200.0,
            "features": {"head": h.tolist(), "tip": t.tolist(), "width": 8.0}}


@pytest.mark.parametrize("azimuth", [0.0, 30.0, 60.0, 135.0])
def test_cube_holes_of_two_bolts_at_right_angles_under_perspective(azimuth):
    # two bolts lying on the table axis height 13 mm, into a cube's faces at 90 degrees;
    # seen at 45 degrees the image angle between them is far from 90
    P = camera(azimuth=azimuth).P_mm()
    z = 13.0
    b1 = _bolt_region(P, [-40, 0, z], [-13, 0, z], 1)
    b2 = _bolt_region(P, [0, -40, z], [0, -13, z], 2)
    cube_c = viewcam.project(P, [[0, 0, z]])[0]
    cube = {"id": 3, "label": "CUBE", "color": "yellow", "center": cube_c.tolist(),
            "axis": [(cube_c - [10, 0]).tolist(), (cube_c + [10, 0]).tolist()], "area": 900.0,
            "adjacent": [1, 2]}
    data = {"regions": [b1, b2, cube]}
    photogeom.complete(data, P)
    k1 = geo.cube_side(cube, geo.bolt_line(b1))
    k2 = geo.cube_side(cube, geo.bolt_line(b2))
    assert (k1 - k2) % 4 in (1, 3)
    # and a bolt from the opposite side takes the opposite hole
    b3 = _bolt_region(P, [40, 0, z], [13, 0, z], 4)
    assert (geo.cube_side(cube, geo.bolt_line(b3)) - k1) % 4 == 2


def test_bar_holes_from_the_camera():
    P = camera(elevation=60.0, azimuth=200.0).P_mm()
    z = photogeom.BAR_AXIS_Z_MM
    ends = viewcam.project(P, [[-50, 10, z], [50, 10, z]])        # a bar of 5 holes
    bar = {"id": 1, "label": "BAR", "color": "wood", "center": ends.mean(axis=0).tolist(),
           "axis": ends.tolist(), "features": {"bar_holes": 3}}
    photogeom.complete({"regions": [bar]}, P)
    assert bar["features"]["bar_holes"] == 5
    want = viewcam.project(P, [[x, 10, z] for x in (-40, -20, 0, 20, 40)])
    assert np.allclose(bar["features"]["hole_positions"], want, atol=0.05)


def test_bolt_head_at_the_wider_end():
    poly = [[0, -9], [6, -9], [6, -3], [30, -3], [30, 3], [6, 3], [6, 9], [0, 9]]
    bolt = {"id": 1, "label": "BOLT", "center": [15, 0], "axis": [[30, 0], [0, 0]], "polygon": poly}
    head, tip = photogeom.bolt_ends(bolt)
    assert 0 <= head[0] <= 6 and abs(head[1]) < 1 and abs(tip[0] - 30) < 1.5 and abs(tip[1]) < 1


def test_bolt_in_an_assembly_points_to_its_neck():
    # a head 24 wide and 8 deep with a neck 6 wide sticking out 5 below: a "T"
    poly = [[0, 0], [24, 0], [24, 8], [15, 8], [15, 13], [9, 13], [9, 8], [0, 8]]
    bolt = {"id": 1, "label": "BOLT", "center": [12, 5], "axis": [[0, 4], [24, 4]], "polygon": poly}
    head, tip = photogeom.bolt_ends(bolt)
    assert tip[1] > head[1] + 4 and abs(tip[0] - 12) < 1.5


# --------------------------------------------------------------------- the camera file
P_GOOD = [[800, 0, 320, 96000], [0, -800, 240, 72000], [0, 0, 1, 300]]


def _regions_file(tmp_path):
    p = tmp_path / "r.json"
    p.write_text(json.dumps({"regions": [{"id": 1, "label": "BOLT", "center": [10, 10],
                                          "axis": [[0, 10], [20, 10]]}]}))
    return str(p)


def test_camera_file_is_read(tmp_path):
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps({"P_mm": P_GOOD}))
    scene = read_scene(_regions_file(tmp_path), camera=str(cam))
    assert scene.camera.shape == (3, 4) and scene.camera[2, 3] == 300
    # a truth file's camera object is accepted as well
    cam.write_text(json.dumps({"camera": {"P_mm": P_GOOD, "elevation_deg": 45}}))
    assert read_scene(_regions_file(tmp_path), camera=str(cam)).camera[0, 0] == 800


@pytest.mark.parametrize("content, message", [
    ("{", "not valid JSON"),
    ('{"focal_mm": 45}', "P_mm"),
    ('{"P_mm": [[1, 2, 3], [4, 5, 6], [7, 8, 9]]}', "3 rows of 4"),
    ('{"P_mm": [[1, 0, 0, 0], [2, 0, 0, 0], [3, 0, 0, 1]]}', "singular"),
    ('{"P_mm": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, true, 1]]}', "3 rows of 4"),
])
def test_bad_camera_file_is_one_line_exit_2(tmp_path, capsys, content, message):
    cam = tmp_path / "cam.json"
    cam.write_text(content)
    code = main(["analyze", _regions_file(tmp_path), "--kb", "baufix", "--camera", str(cam),
                 "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert str(cam) in err and message in err


def test_missing_camera_file(tmp_path):
    with pytest.raises(InputError, match="no such|not found|does not exist|cannot"):
        read_scene(_regions_file(tmp_path), camera=str(tmp_path / "nope.json"))


# --------------------------------------------------------------------- plans the semantics accepts
def test_a_rejected_labeling_gives_way_to_the_next(kb):
    from baufix_kb import detect as D
    data = {"regions": [
        {"id": 1, "label": "BOLT", "color": "red", "center": [20, 50], "axis": [[10, 50], [30, 50]],
         "area": 150, "features": {"head": [10, 50], "tip": [30, 50], "width": 10}},
        {"id": 2, "label": "CUBE", "color": "yellow", "center": [45, 50], "axis": [[32, 50], [58, 50]],
         "area": 676}], "adjacency": [[1, 2]]}
    det = D.detect(kb, data)[0]
    good = det["ranked"][0]
    by_id = {str(r["id"]): r for r in data["regions"]}
    # an interpretation whose tree S rejects (a plan naming a bolt twice) comes first
    bad = D.ClusterResult(good.cluster, {"2": "X"}, good.strategy, good.result,
                          [copy.copy(good.assemblies[0])],
                          1.0, 2, 2)
    orig = D._assembly_record

    def record(inst, regions, name):
        if inst is bad.assemblies[0]:
            raise InputError("BOLT1 appears twice in the plan; S is undefined")
        return orig(inst, regions, name)
    D._assembly_record = record
    try:
        cr, records, errors = D._feasible_interpretation({"index": 0, "ranked": [bad, good]}, by_id)
        assert cr is good and len(records) == 1 and errors == []
        cr, records, errors = D._feasible_interpretation({"index": 0, "ranked": [bad]}, by_id)
        assert records == [] and cr.assemblies == [] and cr.alpha == 0 and "S is undefined" in errors[0]
    finally:
        D._assembly_record = orig


def _square(c, half):
    return [[c[0] - half, c[1] - half], [c[0] + half, c[1] - half], [c[0] + half, c[1] + half],
            [c[0] - half, c[1] + half]]


def test_bolt_touching_a_bar_lies_square_to_it_on_the_table():
    # a bar on edge along world x; the bolt's head just in front of it (world -y side):
    # the estimated axis is the projection of world +y, pointing at the bar
    P = camera(elevation=50.0, azimuth=250.0).P_mm()
    z = photogeom.BAR_EDGE_Z_MM
    ends = viewcam.project(P, [[-50, 0, z], [50, 0, z]])
    bar = {"id": 2, "label": "BAR", "color": "wood", "center": ends.mean(axis=0).tolist(),
           "axis": ends.tolist(), "area": 2000.0, "adjacent": [1]}
    hc = viewcam.project(P, [[10, -12, z]])[0]
    bolt = {"id": 1, "label": "BOLT", "color": "red", "center": hc.tolist(),
            "axis": [(hc - [6, 0]).tolist(), (hc + [6, 0]).tolist()], "area": 100.0,
            "polygon": _square(hc, 6), "adjacent": [2]}
    photogeom.complete({"regions": [bolt, bar]}, P)
    f = bolt["features"]
    d = geo.unit(np.subtract(f["tip"], f["head"]))
    want = geo.unit(np.subtract(*viewcam.project(P, [[10, 0, z], [10, -12, z]])))
    assert float(np.dot(d, want)) > 0.99
    assert f["free_shaft"] is False


def test_bolt_touching_a_cube_points_at_its_centre():
    cube = {"id": 2, "label": "CUBE", "color": "red", "center": [60.0, 40.0],
            "axis": [[50, 40], [70, 40]], "area": 400.0, "polygon": _square([60, 40], 10),
            "adjacent": [1]}
    bolt = {"id": 1, "label": "BOLT", "color": "red", "center": [40.0, 20.0],
            "axis": [[34, 20], [46, 20]], "area": 144.0, "polygon": _square([40, 20], 6),
            "adjacent": [2]}
    photogeom.complete({"regions": [bolt, cube]})
    d = geo.unit(np.subtract(bolt["features"]["tip"], bolt["features"]["head"]))
    assert float(np.dot(d, geo.unit([1, 1]))) > 0.99


def test_complete_keeps_the_axis_of_corrected_flat_input():
    """Flat truth regions give a bolt's head and its true principal axis; a tip guessed
    from the neighbours turned bolts away from their objects (``ernest analyze`` on truth
    regions of 30 hard scenes: 17 assemblies instead of 28)."""
    import random as _random
    from baufix_kb import photogeom
    from baufix_kb.detect import detect, summarize
    from baufix_kb.mfg import plan_to_graph, same_assembly
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.plans import parse_plan
    from baufix_kb.vision import render_scene, truth_to_regions
    from ernest import load_kb
    kb = load_kb("knowledge_bases/baufix.yaml")
    found = 0
    for seed in range(600000, 600008):
        _image, truth = render_scene([random_planar_plan(_random.Random(seed).randint(1, 6), seed)],
                                     seed=seed, difficulty="hard")
        data = photogeom.complete(truth_to_regions(truth), None)
        assert all(r["features"].get("tip") is None for r in data["regions"] if r["label"] == "BOLT")
        g = plan_to_graph(parse_plan(truth["assemblies"][0]["plan"]))
        s = summarize(data, detect(kb, data))
        found += any(same_assembly(a["_graph"], g) for c in s["clusters"] for a in c["assemblies"])
    assert found >= 7
