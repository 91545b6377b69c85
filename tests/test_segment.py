"""The recogniser: colour segmentation, shape classification, axes, holes, clusters."""
import json
import os
import struct
import zlib

import cv2
import numpy as np
import pytest

from baufix_kb.vision.evaluate import match, score
from baufix_kb.vision.plan_adapter import spec_from_file
from baufix_kb.vision.render import render_scene
from baufix_kb.vision.segment import bar_holes
from baufix_kb.vision.segmenter import segment_image
from baufix_kb.vision.truth import truth_to_regions
from ernest.cli import main

PLANS = os.path.join(os.path.dirname(__file__), "..", "examples", "baufix", "plans")
FIGS = ["fig3-1b-structure-1.txt", "fig3-14-structure-1.txt", "fig3-18b.txt", "fig4-4b.txt",
        "figB-6.txt"]
REGION_KEYS = {"id", "label", "color", "confidence", "alternatives", "polygon", "center",
               "area", "axis", "features", "adjacent", "cluster"}


def _scene(fig, seed, difficulty="easy", **kw):
    return render_scene([spec_from_file(os.path.join(PLANS, fig))], seed=seed,
                        difficulty=difficulty, **kw)


@pytest.mark.parametrize("fig", FIGS)
def test_every_visible_part_found_with_its_label_and_colour(fig):
    for seed, difficulty in ((11, "easy"), (12, "medium")):
        img, truth = _scene(fig, seed, difficulty)
        regions = segment_image(img)
        s = score(regions, truth)
        assert s["parts"] >= 3
        assert s["label_correct"] == s["parts"], s["confusion"]
        assert s["color_correct"] == s["parts"]
        # the assembly is one cluster, holding nothing of another assembly
        assert s["clusters_correct"] == s["assemblies"] == 1


def test_regions_json_shape():
    img, truth = _scene("fig4-4b.txt", 3)
    r = segment_image(img)
    assert r["image"] == {"width": 640, "height": 480}
    json.dumps(r)
    ids = [x["id"] for x in r["regions"]]
    assert ids == list(range(1, len(ids) + 1))
    for x in r["regions"]:
        assert REGION_KEYS <= set(x)
        assert 0 < x["confidence"] <= 1
        assert all(p < x["confidence"] + 1e-9 for _, p in x["alternatives"])
        assert len(x["axis"]) == 2
    # adjacency is symmetric with the per-region lists, clusters partition the object regions
    for a, b in r["adjacency"]:
        assert b in r["regions"][a - 1]["adjacent"] and a in r["regions"][b - 1]["adjacent"]
    objs = sorted(x["id"] for x in r["regions"] if x["label"] != "SHADOW")
    assert sorted(i for c in r["clusters"] for i in c) == objs


def test_bar_holes_and_bolt_heads_match_truth():
    img, truth = _scene("fig3-1b-structure-1.txt", 5)
    r = segment_image(img)
    m = match(r, truth)
    by = {x["id"]: x for x in r["regions"]}
    seen = set()
    for p in truth["parts"]:
        reg = by.get(m[p["id"]])
        if reg is None or p["visible_fraction"] < 0.95:
            continue
        if p["label"] == "BAR":
            seen.add("BAR")
            assert reg["features"]["bar_holes"] == p["holes"]
            est = np.asarray(reg["features"]["hole_positions"])
            true = np.asarray(p["features"]["holes"])
            if np.linalg.norm(est[0] - true[0]) > np.linalg.norm(est[0] - true[-1]):
                est = est[::-1]
            pitch = np.linalg.norm(true[1] - true[0])
            assert np.abs(est - true).max() < 0.3 * pitch
        if p["label"] == "BOLT":
            seen.add("BOLT")
            assert np.dot(reg["features"]["direction"], p["features"]["direction"]) > 0.9
            assert np.linalg.norm(np.subtract(reg["features"]["head"], p["features"]["head"])) < 10
    assert seen == {"BAR", "BOLT"}


def test_bar_holes_divide_the_axis_equally():
    h = bar_holes([[0, 0], [0, 70]], 7)
    assert h[0] == [0.0, 5.0] and h[-1] == [0.0, 65.0]
    assert np.allclose(np.diff(np.asarray(h)[:, 1]), 10.0)


def test_robust_to_strong_illumination_gradient_and_noise():
    img, truth = _scene("fig4-4b.txt", 21, "easy", loose=0)
    h, w = img.shape[:2]
    ramp = np.linspace(0.55, 1.25, w, dtype=np.float32)[None, :, None]
    rng = np.random.default_rng(0)
    dark = np.clip(img * ramp + rng.normal(0, 6, img.shape), 0, 255).astype(np.uint8)
    s = score(segment_image(dark), truth)
    assert s["label_correct"] == s["parts"]
    # a white-balance error (warm light) is taken out on the table's grey
    warm = np.clip(img * np.array([0.88, 1.0, 1.1], np.float32), 0, 255).astype(np.uint8)
    s = score(segment_image(warm), truth)
    assert s["label_correct"] == s["color_correct"] == s["parts"]


def test_cube_and_felly_alternatives():
    _, truth = render_scene([], seed=3, size=(640, 480), loose="CUBE:red,FELLY,CUBE:red,FELLY")
    img, _ = render_scene([], seed=3, size=(640, 480), loose="CUBE:red,FELLY,CUBE:red,FELLY")
    r = segment_image(img)
    found = sorted(x["label"] for x in r["regions"] if x["label"] != "SHADOW")
    assert found == ["CUBE", "CUBE", "FELLY", "FELLY"]
    # a red cube whose threaded hole is hidden, or a felly that is not clearly curved, keeps
    # the other reading (thesis 3.3.3, Fig. 3.25); a cube with its hole is sure
    from baufix_kb.vision.classify import classify_region
    feats = {x["label"]: x["features"] for x in r["regions"] if x["label"] in ("CUBE", "FELLY")}
    cube = dict(feats["CUBE"])
    assert classify_region("red", cube)[2] == []
    label, conf, alts = classify_region("red", {**cube, "holes": 0})
    assert label == "CUBE" and dict(alts).get("FELLY", 0) >= 0.15 and conf <= 0.85
    felly = dict(feats["FELLY"])
    assert classify_region("red", felly)[0] == "FELLY"
    label, conf, alts = classify_region("red", {**felly, "solidity": 0.9})
    assert label == "FELLY" and dict(alts).get("CUBE", 0) >= 0.15


def test_truth_to_regions_is_the_corrected_input():
    img, truth = _scene("fig3-14-structure-1.txt", 2, "medium")
    r = truth_to_regions(truth)
    visible = [p for p in truth["parts"] if p["polygon"]]
    assert [x["label"] for x in r["regions"]] == [p["label"] for p in sorted(visible, key=lambda p: p["id"])]
    assert all(REGION_KEYS <= set(x) for x in r["regions"])
    s = score(r, truth)
    assert s["label_accuracy"] == 1.0 and s["clusters_correct"] == 1
    # the same adjacency radius as the segmenter: the segmenter's clusters agree on the assembly
    seg = segment_image(img)
    assert score(seg, truth)["clusters_correct"] == 1


def test_segment_cli_and_debug(tmp_path, capsys):
    img, truth = _scene("fig3-18b.txt", 1)
    png = tmp_path / "scene.png"
    cv2.imwrite(str(png), img)
    out = tmp_path / "regions.json"
    assert main(["segment", str(png), "-o", str(out), "--debug", str(tmp_path / "dbg")]) == 0
    r = json.loads(out.read_text())
    assert {x["label"] for x in r["regions"]} >= {"BOLT", "BAR", "CUBE"}
    assert (tmp_path / "dbg" / "scene-regions.png").stat().st_size > 1000
    assert cv2.imread(str(tmp_path / "dbg" / "scene-classes.png")).shape == img.shape
    tj = tmp_path / "truth.json"
    tj.write_text(json.dumps(truth))
    assert main(["segment", "--from-truth", str(tj), "-o", str(tmp_path / "t.json")]) == 0
    assert json.loads((tmp_path / "t.json").read_text())["source"] == "truth"


def test_grayscale_and_rgba_are_converted(tmp_path, capsys):
    img, _ = _scene("fig3-18b.txt", 1)
    g = tmp_path / "g.png"
    cv2.imwrite(str(g), cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    assert main(["segment", str(g), "-o", str(tmp_path / "g.json")]) == 0
    a = tmp_path / "a.png"
    cv2.imwrite(str(a), cv2.cvtColor(img, cv2.COLOR_BGR2BGRA))
    assert main(["segment", str(a), "-o", str(tmp_path / "a.json")]) == 0
    ra = json.loads((tmp_path / "a.json").read_text())
    assert ra["regions"] == segment_image(img)["regions"]


def _png_header(w, h):
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", len(ihdr)) + chunk
            + struct.pack(">I", zlib.crc32(chunk)))


@pytest.mark.parametrize("name,content", [
    ("empty.png", b""),
    ("text.png", b"this is not an image\n"),
    ("huge.png", _png_header(100000, 100000) + b"\0" * 64 + b"IEND\xaeB`\x82"),
    ("truncated.png", None),
    ("truncated.jpg", None),
    ("missing.png", "missing"),
    ("tiny.png", "tiny"),
])
def test_segment_bad_input_one_line_exit_2(name, content, tmp_path, capsys):
    path = tmp_path / name
    if content is None:
        ok, buf = cv2.imencode(os.path.splitext(name)[1], np.full((60, 80, 3), 128, np.uint8))
        path.write_bytes(buf.tobytes()[: len(buf) // 2])
    elif content == "tiny":
        cv2.imwrite(str(path), np.zeros((3, 3, 3), np.uint8))
    elif content != "missing":
        path.write_bytes(content)
    assert main(["segment", str(path), "-o", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0]


def test_segment_bad_truth_file(tmp_path, capsys):
    bad = tmp_path / "t.json"
    bad.write_text("{ nope")
    assert main(["segment", "--from-truth", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and ":1:" in err[0]
    bad.write_text("[]")
    assert main(["segment", "--from-truth", str(bad)]) == 2
    capsys.readouterr()
    bad.write_text("{}")
    assert main(["segment", "--from-truth", str(bad)]) == 2


def test_doctests_of_the_vision_modules():
    import doctest
    import importlib
    for name in ("parts", "layout", "render", "segment", "classify", "truth", "evaluate",
                 "plan_adapter"):
        mod = importlib.import_module(f"baufix_kb.vision.{name}")
        res = doctest.testmod(mod)
        assert res.failed == 0 and res.attempted > 0, name


EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples", "baufix")


@pytest.mark.parametrize("stem", ["scene-01", "scenes/fig3-14", "scenes/fig3-18", "scenes/fig4-4",
                                  "scenes/figB-6", "scenes/hard-two-assemblies"])
def test_committed_examples_are_recognised(stem):
    from baufix_kb.vision.imageio import read_image
    img = read_image(os.path.join(EXAMPLES, stem + ".png"))
    with open(os.path.join(EXAMPLES, stem + ".truth.json")) as fh:
        truth = json.load(fh)
    s = score(segment_image(img), truth)
    assert s["label_correct"] == s["parts"] and s["color_correct"] == s["parts"], s["confusion"]
    assert s["clusters_complete"] == s["assemblies"]


def test_scene_01_is_reproducible():
    with open(os.path.join(EXAMPLES, "scene-01.truth.json")) as fh:
        truth = json.load(fh)
    from baufix_kb.vision.imageio import read_image
    image, again = render_scene([spec_from_file(os.path.join(PLANS, "fig3-1b-structure-1.txt"))],
                                seed=truth["seed"], difficulty=truth["difficulty"])
    assert np.array_equal(image, read_image(os.path.join(EXAMPLES, "scene-01.png")))
    for a in truth["assemblies"]:
        a.pop("file", None)
    assert again == truth


def test_cluster_measures_of_thesis_6_2():
    from baufix_kb.vision.evaluate import cluster_measures
    img, truth = _scene("fig4-4b.txt", 9, "easy", loose=0)
    seg = segment_image(img)
    (m,) = [c for c in cluster_measures(seg, truth) if c["P"] > 1]
    assert (m["P"], m["B"]) == (6, 3)            # Fig. 4.4: 3 bolts, a bar, 2 cubes
    assert 1.0 <= m["A"] <= 3.0 and 0.0 <= m["O"] < 0.05
    # the corrected input gives the same measures
    (t,) = [c for c in cluster_measures(truth_to_regions(truth), truth) if c["P"] > 1]
    assert (t["P"], t["B"]) == (6, 3) and t["O"] == 0.0


def test_cube_holes_where_the_bolt_line_meets_the_cube_border():
    """Thesis 3.3.1, Fig. 3.18(a): a bolt's line meets the cube's region border at the hole."""
    from baufix_kb.vision.segment import border_points
    img, truth = _scene("fig3-18b.txt", 4, "easy", loose=0)
    r = segment_image(img)
    m = match(r, truth)
    by = {x["id"]: x for x in r["regions"]}
    parts = {p["name"]: p for p in truth["parts"]}
    cube = by[m[parts["CUBE1"]["id"]]]
    checked = 0
    for bolt, slot in (("BOLT1", 0), ("BOLT2", 2)):
        reg = by[m[parts[bolt]["id"]]]
        pts = border_points(cube["polygon"], reg["features"]["head"], reg["features"]["direction"])
        assert len(pts) >= 2
        hole = np.asarray(parts["CUBE1"]["features"]["holes"][slot])
        assert np.linalg.norm(np.asarray(pts[0]) - hole) < 8
        checked += 1
    assert checked == 2


def test_foreign_colours_are_unknown_and_shadows_are_shadows():
    img, truth = _scene("fig4-4b.txt", 13, "easy", loose=0)
    pink = (200, 150, 255)
    cv2.rectangle(img, (10, 10), (50, 40), pink, -1)
    r = segment_image(img)
    unknown = [x for x in r["regions"] if x["label"] == "UNKNOWN"]
    assert len(unknown) == 1 and unknown[0]["color"] is None
    cx, cy = unknown[0]["center"]
    assert 25 <= cx <= 35 and 20 <= cy <= 30
    shadows = [x for x in r["regions"] if x["label"] == "SHADOW"]
    assert shadows and all(x["cluster"] is None for x in shadows)
    # shadows lie beside the parts, on the table: hardly inside any part's outline
    from baufix_kb.vision.evaluate import _raster
    parts = _raster([(p["id"], p["full_polygon"]) for p in truth["parts"]], 480, 640)
    for x in shadows:
        m = np.zeros((480, 640), np.uint8)
        cv2.fillPoly(m, [np.asarray(x["polygon"], np.int32)], 1)
        assert np.count_nonzero(parts[m > 0]) <= 0.5 * m.sum()


def test_a_bar_cut_in_two_by_an_occluder_is_one_bar_with_all_its_holes():
    from baufix_kb.vision import parts as P
    img = np.full((240, 320, 3), (122, 110, 98), np.uint8)
    wood, red = P.PALETTE["wood"], P.PALETTE["red"]
    dark = tuple(int(c * 0.22) for c in wood)
    # a 7-hole bar from x=20 to x=300 (pitch 40, width 24), rims, free holes drawn dark
    cv2.rectangle(img, (20 + 12, 108), (300 - 12, 132), dark, -1)
    cv2.circle(img, (32, 120), 12, dark, -1)
    cv2.circle(img, (288, 120), 12, dark, -1)
    cv2.rectangle(img, (32, 110), (288, 130), wood, -1)
    cv2.circle(img, (32, 120), 10, wood, -1)
    cv2.circle(img, (288, 120), 10, wood, -1)
    for k in range(7):
        if k != 3:
            cv2.circle(img, (40 + 40 * k, 120), 6, dark, -1)
    # a red bolt lying across the middle
    cv2.rectangle(img, (148, 60), (172, 200), (10, 10, 45), -1)
    cv2.rectangle(img, (150, 62), (170, 198), red, -1)
    r = segment_image(img)
    bars = [x for x in r["regions"] if x["label"] == "BAR"]
    assert len(bars) == 1
    assert bars[0]["features"]["bar_holes"] == 7
    xs = [p[0] for p in bars[0]["features"]["hole_positions"]]
    assert np.allclose(sorted(xs), [40 + 40 * k for k in range(7)], atol=6)
    assert any(x["label"] == "BOLT" for x in r["regions"])


def test_two_bars_end_to_end_stay_two():
    from baufix_kb.vision import parts as P
    img = np.full((480, 400, 3), (122, 110, 98), np.uint8)
    wood = P.PALETTE["wood"]
    dark = tuple(int(c * 0.22) for c in wood)

    def bar(x0, n):
        x1 = x0 + 40 * n
        cv2.rectangle(img, (x0 + 12, 88), (x1 - 12, 112), dark, -1)
        cv2.circle(img, (x0 + 12, 100), 12, dark, -1)
        cv2.circle(img, (x1 - 12, 100), 12, dark, -1)
        cv2.rectangle(img, (x0 + 12, 90), (x1 - 12, 110), wood, -1)
        cv2.circle(img, (x0 + 12, 100), 10, wood, -1)
        cv2.circle(img, (x1 - 12, 100), 10, wood, -1)
        for k in range(n):
            cv2.circle(img, (x0 + 20 + 40 * k, 100), 6, dark, -1)
    bar(40, 3)
    bar(162, 3)           # 2 px of table between the rounded ends
    r = segment_image(img)
    bars = [x for x in r["regions"] if x["label"] == "BAR"]
    assert [b["features"]["bar_holes"] for b in bars] == [3, 3]
    assert [bars[0]["id"], bars[1]["id"]] in r["adjacency"]


def test_bars_at_small_scale_broken_at_their_holes_are_put_together():
    # at ~1.2 px/mm only a pixel or two of wood is left beside a hole: the pieces of a bar
    # must be joined again to count its holes
    ok = total = 0
    for seed in range(3):
        img, truth = render_scene([], seed=seed, size=(320, 240), loose="5xBAR:7,3xBOLT")
        assert truth["scale"] < 1.3
        s = score(segment_image(img), truth)
        assert s["label_correct"] == s["parts"]
        ok += s["bar_holes_correct"]
        total += s["bars"]
    assert total == 15 and ok >= 12


def test_rings_found_at_small_scales():
    """Six assemblies in 640x480 draw at about 1.1 px/mm: a ring's face is a strip of one or
    two pixels between dark rims, too thin for the opening and the area and sliver limits
    made for the other parts -- purple, the colour only rings have, keeps its thin strips."""
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision.segment import SMALL_CLASSES, CLASS_NAMES
    assert [CLASS_NAMES[c] for c in SMALL_CLASSES] == ["purple"]
    found = total = 0
    for seed in (7, 8, 9):
        plans = [random_planar_plan(3, 7000 + seed * 10 + j) for j in range(6)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        assert truth["scale"] < 1.2
        data = segment_image(image)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        rings = [p for p in truth["parts"] if p["label"] == "RING" and p["visible_fraction"] > 0.9]
        total += len(rings)
        found += sum(m.get(p["id"]) is not None and by[m[p["id"]]]["label"] == "RING" for p in rings)
    assert total == 10 and found >= 4          # (before: 0 of 10)


def _found_parts(seeds, label):
    """(truth part, segmented region, truth region, truth) of every part of ``label`` found
    and labelled so, on 8 random 3-bolt assemblies per seed."""
    from baufix_kb.planar import random_planar_plan
    for seed in seeds:
        plans = [random_planar_plan(3, seed * 10 + j) for j in range(8)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        data, exact = segment_image(image), truth_to_regions(truth)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        tby = {r.get("truth_id", r["id"]): r for r in exact["regions"]}
        for p in truth["parts"]:
            r = by.get(m.get(p["id"]))
            if p["label"] == label and r is not None and r["label"] == label and p["id"] in tby:
                yield p, r, tby[p["id"]], truth


def _bolt_axis_errors(seeds) -> list:
    """Degrees between each segmented bolt's axis and its truth's, on 8 random 3-bolt
    assemblies per seed (bolts found and labelled BOLT only)."""
    from baufix_kb import geometry as geo
    errors = []
    for _, r, t, _ in _found_parts(seeds, "BOLT"):
        d, e = geo.bolt_line(r).direction, geo.bolt_line(t).direction
        errors.append(np.degrees(np.arccos(np.clip(np.dot(d, e), -1, 1))))
    return errors


def test_bolt_axes_turned_towards_the_object_on_the_thread():
    """Small bolts seen in an assembly are nearly round Ts whose minor axis is a guess; the
    contact with the object the neck enters fixes the axis (before: 9 of 48 bolts more than
    10 degrees off, median 5.2 degrees)."""
    errors = _bolt_axis_errors((20, 21))
    assert len(errors) >= 40
    assert np.median(errors) < 3.5 and sum(e > 10 for e in errors) <= 3


def test_bar_broken_at_its_holes_is_one_bar():
    """At about 1.7 px/mm a hole's dark rim cuts a bar across; the blurred rim looks like
    shadow, which between two long pieces counted as table -- the pieces stayed three bars
    of 3 holes instead of one of 7."""
    from baufix_kb.planar import random_planar_plan
    image, truth = render_scene([random_planar_plan(9, 3)], seed=3, difficulty="easy", loose=0)
    data = segment_image(image)
    bar = next(p for p in truth["parts"] if p["name"] == "BAR2")
    m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
    assert bar["holes"] == 7 and by[m[bar["id"]]]["features"]["bar_holes"] == 7


def test_adjacency_of_any_region_ids():
    """Pair codes used to be ``lo * 10**6 + hi``: an id of a million made a pair with 0
    (an internal error on a truth file with such ids, found by the fuzz run)."""
    from baufix_kb.vision.segment import adjacency
    lab = np.zeros((20, 30), np.int32)
    lab[5:15, 2:10] = 1
    lab[5:15, 11:20] = 1_000_000
    lab[5:15, 21:28] = 7
    assert adjacency(lab, radius=2) == [(1, 1_000_000), (7, 1_000_000)]


def _small_scale_parts(seeds, n=8):
    """Per kind: (truth parts at least 90 % visible, found with the right label -- bars also
    with the right number of holes) over scenes of ``n`` three-bolt assemblies in 640x480
    (about 1.0 px/mm)."""
    from collections import Counter
    from baufix_kb.geometry import holes_of
    from baufix_kb.planar import random_planar_plan
    total, right = Counter(), Counter()
    for seed in seeds:
        plans = [random_planar_plan(3, 7000 + seed * 10 + j) for j in range(n)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        assert truth["scale"] < 1.2
        data = segment_image(image)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        for p in truth["parts"]:
            if p["visible_fraction"] < 0.9:
                continue
            r = by.get(m.get(p["id"]))
            total[p["label"]] += 1
            right[p["label"]] += r is not None and r["label"] == p["label"] and (
                p["label"] != "BAR" or holes_of(r) == p["holes"])
    return total, right


def test_small_parts_and_bars_at_one_pixel_per_mm():
    """Eight assemblies in 640x480 draw at about 1.0 px/mm, where the renderer's dark
    outline (at least 2 px) is most of a small part. A rhomb-nut's face is a rhombus of
    20-40 pixels, below the area limit made for the other parts (before: 3 of 19 found);
    a ring's face is gone, its outline keeps its purple hue (before: 3 of 14); a bar broken
    at a hole leaves a gap of half to nearly a width between its pieces (before: 23 of 28
    bars with the right number of holes)."""
    total, right = _small_scale_parts((7, 8, 9))
    assert (total["RNUT"], total["RING"], total["BAR"]) == (19, 14, 28)
    assert right["RNUT"] >= 11 and right["RING"] >= 7 and right["BAR"] >= 26
    assert right["CUBE"] == total["CUBE"] and right["BOLT"] >= total["BOLT"] - 4


def test_small_faces_next_to_a_large_face_of_their_colour_are_dropped():
    """A few pixels of orange alone may be a rhomb-nut's face (at 1 px/mm); the same few
    pixels beside a large orange part are a piece of it (at 2.7 px/mm two spurious nuts
    between two large ones broke a parse)."""
    from baufix_kb.vision.segment import SMALL_FACE_CLASSES, drop_fragments
    c = SMALL_FACE_CLASSES[0]
    big = (c, (100, 100, 40, 20), np.ones((20, 40), bool))
    near = (c, (120, 123, 5, 4), np.ones((4, 5), bool))       # 3 px below the large face
    alone = (c, (300, 300, 5, 4), np.ones((4, 5), bool))
    other = (c + 1, (120, 123, 5, 4), np.ones((4, 5), bool))  # another colour: kept
    kept = drop_fragments([big, near, alone, other], (480, 640), 40, 5)
    assert [k[1] for k in kept] == [big[1], alone[1], other[1]]


def test_ring_found_as_its_outline():
    """At about 1 px/mm a ring (5 mm deep) is all outline: dark pixels of purple hue."""
    img = np.full((240, 320, 3), (122, 110, 98), np.uint8)
    cv2.ellipse(img, (100, 100), (10, 3), 30, 0, 360, (38, 15, 34), -1)
    r = segment_image(img)
    assert [(x["label"], x["color"]) for x in r["regions"]] == [("RING", "purple")]


def _rings_scene(two: bool, broken: bool):
    """Rings at about 1 px/mm: dark purple outlines with a strip of face (or two pieces)."""
    img = np.full((480, 640, 3), (122, 110, 98), np.uint8)
    ys = (100, 106) if two else (100,)
    for cy in ys:
        cv2.ellipse(img, (200, cy), (10, 3), 0, 0, 360, (38, 15, 34), -1)
    for cy in ys:
        if broken:
            cv2.rectangle(img, (193, cy - 1), (197, cy), (165, 60, 150), -1)
            cv2.rectangle(img, (203, cy - 1), (207, cy), (165, 60, 150), -1)
        else:
            cv2.rectangle(img, (194, cy - 1), (206, cy), (165, 60, 150), -1)
    return [(x["label"], round(x["center"][1])) for x in segment_image(img)["regions"]]


def test_rings_side_by_side_are_two_one_ring_in_pieces_is_one():
    """Two rings on one bolt touch with their outlines: one region of outline holding two
    strips of face, too stout for one ring, is split between them (before: one region);
    a ring whose face is seen in two pieces stays one ring (the pieces alone were two)."""
    assert _rings_scene(True, False) == [("RING", 100), ("RING", 106)]
    assert _rings_scene(False, True) == [("RING", 100)]


def test_round_bolt_axes_come_from_their_contact():
    """A bolt in an assembly seen as a nearly round blob (elongation below 1.3) has no
    axis of its own: its skew pointed the wrong way for 6 of 70 bolts on these scenes
    (more than 30 degrees off), and the contact with the object on its thread was then
    too far from the guess to turn it."""
    errors = _bolt_axis_errors((3, 13, 18))
    assert len(errors) >= 60
    assert sum(e > 30 for e in errors) <= 1


def test_bar_ends_beyond_the_last_hole_belong_to_the_bar():
    """At about 1 px/mm the hole nearest a bar's end cuts the end off: a piece of wood of
    a dozen pixels, below the area limit, was lost, the bar seen half a pitch short and its
    holes shifted by about half a pitch (before: 7 of 27 bars with every hole within a
    third of a pitch of the truth)."""
    from baufix_kb.geometry import holes_of
    from baufix_kb.planar import random_planar_plan
    n = good = 0
    for seed in (7, 8, 9):
        plans = [random_planar_plan(3, 7000 + seed * 10 + j) for j in range(8)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        data = segment_image(image)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        for p in truth["parts"]:
            r = by.get(m.get(p["id"]))
            if p["label"] != "BAR" or p["visible_fraction"] < 0.9 or r is None \
                    or r["label"] != "BAR" or holes_of(r) != p["holes"]:
                continue
            th, fh = np.array(p["features"]["holes"]), np.array(r["features"]["hole_positions"])
            pitch = np.linalg.norm(th[1] - th[0])
            err = min(np.linalg.norm(th - fh, axis=1).max(),
                      np.linalg.norm(th[::-1] - fh, axis=1).max()) / pitch
            n += 1
            good += err < 0.35
    assert n >= 25 and good >= 18


def test_cube_sides_counted_from_the_cube_outline_not_its_principal_axis():
    """A square's second moments are the same in every direction, so the principal axis of
    a cube region is any direction. Counted in quarter turns from an axis at 45 degrees to
    the sides, two bolts entering neighbouring faces (90 degrees apart) fell into the same
    hole; the sides of the outline fix the count (8 assemblies per image, seeds 0-19 of
    the probes: 127 -> 134 of 160 assemblies, 9- and 12-bolt assemblies 9 -> 13 of 16)."""
    from baufix_kb import geometry as geo
    cube = {"label": "CUBE", "polygon": [[0, 0], [20, 0], [20, 20], [0, 20]],
            "center": [10, 10], "axis": [[0, 0], [20, 20]], "features": {}}
    from_left = geo.Line((-30.0, 10.0), (1.0, 0.0))
    from_top = geo.Line((10.0, -30.0), (0.0, 1.0))
    from_right = geo.Line((50.0, 10.0), (-1.0, 0.0))
    a, b, c = (geo.cube_side(cube, line) for line in (from_left, from_top, from_right))
    assert len({a, b, c}) == 3
    assert (c - a) % 4 == 2 and (b - a) % 4 in (1, 3)
    turned = [[10 + 10 * np.cos(t), 10 + 10 * np.sin(t)] for t in np.radians([30, 120, 210, 300])]
    assert np.degrees(geo.side_angle(turned)) % 90 == pytest.approx(75, abs=1e-6)
    circle = [[np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 36, endpoint=False)]
    assert geo.side_angle(circle) is None


def test_size_gives_a_small_orange_bolt_the_rhomb_nut_as_alternative():
    """At about 1 px/mm a rhomb-nut's face can look like a bolt's T (and a bolt's like a
    rhombus); the image's own bolts, all with heads of one size, tell them apart: the
    labeling with the other reading is then tried too (8 assemblies per image, seeds 0-19
    of the probes: 134 -> 136 of 160); below half the typical size the rhomb-nut is read
    first. Loose bolts (their whole shaft seen) do not set the typical size."""
    import cv2
    from baufix_kb.vision.segment import size_alternatives

    def reg(label, colour, area, conf=0.95, alts=(), elongation=1.4):
        return {"label": label, "color": colour, "area": area, "confidence": conf,
                "alternatives": [list(a) for a in alts], "features": {"elongation": elongation}}
    raw = [reg("BOLT", c, 80) for c in ("red", "blue", "yellow", "green")]
    raw += [reg("BOLT", "orange", 45), reg("RNUT", "orange", 75), reg("RNUT", "orange", 36),
            reg("BOLT", "red", 35), reg("BOLT", "orange", 78)]
    nut = np.zeros((5, 9), np.uint8)
    cv2.fillConvexPoly(nut, np.array([[0, 2], [4, 0], [8, 2], [4, 4]], np.int32), 1)
    assert nut.sum() < 40
    small = dict(reg("BOLT", "orange", int(nut.sum())), _mask=nut.astype(bool), _bbox=(50, 60, 9, 5))
    raw += [small, reg("BOLT", "yellow", 900, elongation=6.0), reg("BOLT", "red", 900, elongation=6.0)]
    size_alternatives(raw)
    alts = [[a for a, _ in r["alternatives"]] for r in raw[4:9]]
    assert alts == [["RNUT"], ["BOLT"], [], [], []]
    assert raw[4]["confidence"] == pytest.approx(0.6)
    assert small["label"] == "RNUT" and small["alternatives"] == [["BOLT", 0.4]]
    assert small["confidence"] == pytest.approx(0.6) and np.allclose(small["center"], [54, 62], atol=1)
    few = [reg("BOLT", "red", 80), reg("BOLT", "orange", 30), reg("BOLT", "red", 900, elongation=6.0),
           reg("BOLT", "blue", 900, elongation=6.0)]
    size_alternatives(few)                  # fewer than three sure T-bolts: no scale
    assert few[1]["alternatives"] == [] and few[1]["label"] == "BOLT"
    # the shape's own alternative, too unlikely for the analysis to try (below half the
    # top label's), is raised to the size's (8/image seeds 300-339: 251 -> 253 of 320)
    low = [reg("BOLT", c, 80) for c in ("red", "blue", "yellow")]
    low += [reg("RNUT", "orange", 76, conf=0.91, alts=[("BOLT", 0.09)]),
            reg("RNUT", "orange", 78, conf=0.55, alts=[("BOLT", 0.45)])]
    size_alternatives(low)
    assert low[3]["alternatives"] == [["BOLT", 0.4]] and low[3]["confidence"] == pytest.approx(0.6)
    assert low[4]["alternatives"] == [["BOLT", 0.45]] and low[4]["confidence"] == pytest.approx(0.55)


def test_a_small_face_keeps_its_blurred_outline():
    """At 0.9 px/mm a rhomb-nut is a dozen orange pixels in as many of its outline blurred
    into wood's colour: together they are one orange face; with a bar's wood beside it
    (more colours) they are not, and the blurred outline counts as outline."""
    from baufix_kb.vision.segment import (BACKGROUND, CLASS_NAMES, COLOUR_CLASSES, DARK, OTHER,
                                          WOOD, _outlined, _small_face, components, rim_class)
    orange = 4 + COLOUR_CLASSES.index("orange")
    assert rim_class(orange) == WOOD and CLASS_NAMES[rim_class(4 + COLOUR_CLASSES.index("blue"))] == "shadow"
    assert rim_class(DARK) == DARK
    assert _small_face([orange, WOOD], [14, 16], 30, 40) == orange
    assert _small_face([orange, WOOD], [10, 20], 30, 40) is None       # too little orange
    assert _small_face([orange, WOOD], [30, 30], 60, 40) is None       # large: a bar and a bolt
    cls = np.full((40, 40), BACKGROUND, np.uint8)
    cls[14:26, 12:28] = DARK
    cls[17:23, 15:23] = WOOD
    cls[18:22, 16:22] = orange
    out = components(cls, 60)
    # (the 6 x 8 block without its four corners: the opening is a cross, segment.FG_OPEN)
    assert [(c, int(m.sum())) for c, _, m in out] == [(orange, 44)]
    cls[18:22, 16:22] = WOOD
    cls[19:21, 17:21] = orange                                           # 8 of 48: wood
    assert [c for c, _, _ in components(cls, 60)] == [WOOD]
    cls[14:26, 12:28] = WOOD                                             # its rim in wood's colour
    cls[18:22, 17:23] = orange
    comp = (orange, (17, 18, 6, 4), np.ones((4, 6), bool))
    assert _outlined(cls, comp)
    cls[14:26, 12:28] = OTHER
    cls[18:22, 17:23] = orange
    assert not _outlined(cls, comp)


def test_bolts_and_nuts_at_the_smallest_scale():
    """At 0.9 px/mm (eight assemblies in 640x480, the renderer's smallest scale) a bolt's
    face is 25-45 pixels and a rhomb-nut's 10-18, below the area limit of the larger parts
    (before: 27 of 48 bolts and 5 of 16 nuts); small faces count only with their dark
    outline around them, so slivers of larger parts make no regions."""
    from collections import Counter
    from baufix_kb.planar import random_planar_plan
    total, right, holes = Counter(), Counter(), 0
    for seed in (24, 25):
        plans = [random_planar_plan(3, seed * 10 + j) for j in range(8)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        assert truth["scale"] < 0.95
        data = segment_image(image)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        for p in truth["parts"]:
            if p["visible_fraction"] >= 0.9:
                r = by.get(m.get(p["id"]))
                total[p["label"]] += 1
                right[p["label"]] += r is not None and r["label"] == p["label"]
                if p["label"] == "BAR":
                    holes += r is not None and r["features"].get("bar_holes") == p["holes"]
    assert (total["BOLT"], total["RNUT"]) == (48, 16)
    # (before the blurred outline counted with the face: 43 and 7; 25 of 31 bars' holes)
    assert right["BOLT"] >= 45 and right["RNUT"] >= 10
    assert right["BAR"] == total["BAR"] and right["CUBE"] == total["CUBE"]
    # (29 with a square opening; the cross keeps thin wood between a bar's pieces: 27 here,
    # bars with a wrong count over the 640 diagnosis assemblies of 8 per image 22 -> 21)
    assert holes >= 27


def test_small_faces_without_an_outline_are_no_parts():
    """A few pixels of a kit colour on open table (a sliver, not a part drawn with its
    outline) make no region; the same pixels inside a dark outline are a rhomb-nut."""
    from baufix_kb.vision.segment import SMALL_FACE_CLASSES, _outlined, DARK, BACKGROUND
    cls = np.full((40, 40), BACKGROUND, np.uint8)
    c = SMALL_FACE_CLASSES[0]
    comp = (c, (15, 18, 8, 3), np.ones((3, 8), bool))
    cls[18:21, 15:23] = c
    assert not _outlined(cls, comp)
    cls[15:24, 12:26] = DARK
    cls[18:21, 15:23] = c
    assert _outlined(cls, comp)


def test_a_bolts_neck_is_its_narrow_end():
    """A T's neck end is narrower than its head end (:func:`_neck_ratio` below 1 towards the
    neck); on 8-per-image scenes the contact at the wide end (the head touching a
    neighbour) had turned bolts the wrong way (seeds 300-311, before: 12 of 275 bolts more
    than 20 degrees off, 5 more than 45)."""
    from baufix_kb.vision.segment import _neck_ratio
    t = np.zeros((12, 12), bool)
    t[8:11, 1:11] = True                     # head, below
    t[2:8, 5:8] = True                       # neck, up
    ys, xs = np.nonzero(t)
    pts = np.stack([xs, ys], axis=1).astype(float)
    c = pts.mean(axis=0)
    assert _neck_ratio(pts, c, np.array([0.0, -1.0])) < 0.5
    assert _neck_ratio(pts, c, np.array([0.0, 1.0])) > 2.0
    errors = _bolt_axis_errors(tuple(range(300, 312)))
    assert len(errors) >= 270
    assert sum(e > 20 for e in errors) <= 8 and sum(e > 45 for e in errors) <= 3


def test_a_region_that_may_be_a_bolt_carries_a_bolts_axis():
    """A rhomb-nut with the bolt as its alternative gets a head, tip and direction (the
    labeling that reads it as a bolt needs them; before, its principal axis -- along a
    T's head -- was taken), the same as if it were labelled a bolt; its own axis stays its
    principal axis."""
    import cv2
    from baufix_kb.vision.segment import region_entry
    m = np.zeros((12, 12), np.uint8)
    m[8:11, 1:11] = 1
    m[2:8, 5:8] = 1
    a = region_entry("RNUT", "orange", 0.6, [("BOLT", 0.4)], m.astype(bool), (20, 30, 12, 12),
                     bolt_alternative=True)
    b = region_entry("RNUT", "orange", 0.6, [("BOLT", 0.4)], m.astype(bool), (20, 30, 12, 12))
    assert "direction" in a["features"] and "direction" not in b["features"]
    assert a["axis"] == b["axis"]
    bolt = region_entry("BOLT", "orange", 0.6, [("RNUT", 0.4)], m.astype(bool), (20, 30, 12, 12))
    assert a["features"]["direction"] == bolt["features"]["direction"] and bolt["axis"] != a["axis"]


def test_outlined_faces_of_two_parts_are_no_fragments():
    """Two small faces of one colour, each within its own outline, lie at least two outlines
    (4 px) apart: both stay; a piece split off by a thin dark line (1 px) is a fragment."""
    from baufix_kb.vision.segment import DARK, FRAGMENT_RADIUS, SMALL_FACE_CLASSES, drop_fragments
    c = SMALL_FACE_CLASSES[0]
    cls = np.full((40, 60), DARK, np.uint8)
    big = (c, (10, 10, 12, 12), np.ones((12, 12), bool))
    near = (c, (26, 12, 5, 5), np.ones((5, 5), bool))       # 4 px from the big face
    touch = (c, (23, 20, 3, 2), np.ones((2, 3), bool))      # 1 px from it
    out = drop_fragments([big, near, touch], cls.shape, 40, FRAGMENT_RADIUS, cls)
    assert [o[1] for o in out] == [big[1], near[1]]


def test_a_bolt_enters_bars_and_cubes_square_on():
    """A bolt's direction comes from the object its neck enters where the object's shape
    fixes it: across a bar (towards the bar), through the middle of a cube's face, along a
    socket's axis, towards a round object's centre; a direction more than 45 degrees off the
    contact's is not taken."""
    from baufix_kb.vision.segment import entry_direction
    c = np.array([0.0, 0.0])
    bar = {"label": "BAR", "center": [0.0, 20.0], "axis": [[-30.0, 20.0], [30.0, 20.0]],
           "features": {"elongation": 6.0}}
    for u in ([0.5, 0.866], [-0.5, 0.866]):          # 30 degrees either side
        assert np.allclose(entry_direction(c, bar, np.array(u)), [0.0, 1.0])
    assert np.allclose(entry_direction(c, bar, np.array([0.866, 0.5])), [0.866, 0.5])  # 60 off
    # a cube turned by 10 degrees, to the right of the bolt: its face normal at 10 degrees
    a = np.radians(10)
    sq = [[20 + 8 * np.cos(a + k * np.pi / 2 + np.pi / 4) * np.sqrt(2),
           8 * np.sin(a + k * np.pi / 2 + np.pi / 4) * np.sqrt(2)] for k in range(4)]
    cube = {"label": "CUBE", "center": [20.0, 0.0], "polygon": sq, "features": {}}
    d = entry_direction(c, cube, np.array([0.94, -0.34]))
    assert np.allclose(d, [np.cos(a), np.sin(a)], atol=1e-6)
    sock = {"label": "SOCKET", "center": [0.0, -15.0], "axis": [[1.0, -22.0], [-1.0, -8.0]],
            "features": {"elongation": 2.0}}
    d = entry_direction(c, sock, np.array([0.3, -0.95]))
    assert np.allclose(d, np.array([-2.0, 14.0]) / np.hypot(2, 14) * -1)
    ring = {"label": "RING", "center": [10.0, 10.0], "axis": [[9.0, 9.0], [11.0, 11.0]],
            "features": {"elongation": 1.1}}                # no axis: towards the centre
    assert np.allclose(entry_direction(c, ring, np.array([0.94, 0.34])), [0.7071, 0.7071], atol=1e-4)
    assert np.allclose(entry_direction(c, {"label": "BOLT", "center": [5.0, 0.0]},
                                       np.array([0.0, 1.0])), [0.0, 1.0])


def test_bolt_axes_from_the_object_they_enter_at_the_smallest_scale():
    """At 0.9 px/mm a bolt is a T of 30 pixels whose axis is a few pixels' guess; the bar,
    cube, ring, rhomb-nut or socket its neck enters gives the direction (seeds 300-311,
    before: 41 of 281 bolts more than 10 degrees off, 114 more than 5, median 3.8)."""
    errors = _bolt_axis_errors(tuple(range(300, 312)))
    assert len(errors) >= 275
    assert sum(e > 10 for e in errors) <= 10 and sum(e > 5 for e in errors) <= 20
    assert float(np.median(errors)) < 1.0


def test_a_bar_cut_at_its_last_hole_gets_its_end_back():
    """At 0.9 px/mm a hole nearly cuts a bar, and of the end beyond the last hole a sliver
    of wood is left, too small to be a piece: the bar's axis reaches to it again, so its
    holes lie where the bolts pass (seeds 300-311, before: 26 of 120 bars an end more than
    8 mm short, 24 a hole more than 0.4 of the spacing off; after: 10 and 8). A sliver
    beyond open table or another part's colour is not the bar's."""
    from baufix_kb import geometry as geo
    from baufix_kb.vision.segment import (BACKGROUND, COLOUR_CLASSES, CUT_FOREIGN, DARK, WOOD,
                                          cut_end)
    cls = np.full((9, 40), BACKGROUND, np.uint8)
    cls[2:7, 0:20] = WOOD
    cls[3:6, 20:25] = DARK
    cls[3:6, 25:27] = WOOD
    taken = np.zeros(cls.shape, bool)
    taken[2:7, 0:20] = True
    end, d = np.array([19.0, 4.0]), np.array([1.0, 0.0])
    assert cut_end(cls, taken, end, d, 5.0) == 7.0
    cls[4, 21:23] = 4 + COLOUR_CLASSES.index("red")  # a part's colour in the gap (its outline)
    assert 2 > CUT_FOREIGN * 12 and cut_end(cls, taken, end, d, 5.0) == 0.0
    short, drift, bars = 0, 0, 0
    for p, r, t, truth in _found_parts(range(300, 312), "BAR"):
        t0, t1 = (np.asarray(q, float) for q in t["axis"])
        u = (t1 - t0) / np.linalg.norm(t1 - t0)
        e = sorted(float((np.asarray(q, float) - t0) @ u) for q in r["axis"])
        bars += 1
        short += max(e[0], np.linalg.norm(t1 - t0) - e[1]) / truth["scale"] > 8
        if geo.holes_of(r) == p["holes"]:
            hr, ht = geo.bar_holes(r), geo.bar_holes(t)
            if np.linalg.norm(hr[0] - ht[0]) > np.linalg.norm(hr[0] - ht[-1]):
                ht = ht[::-1]
            drift += max(np.linalg.norm(a - b) for a, b in zip(hr, ht)) > 0.4 * geo.hole_spacing(t)
    assert bars >= 110
    assert short <= 14 and drift <= 12


def test_only_small_bolts_take_their_direction_from_the_object_they_enter(monkeypatch):
    """At 0.9-1 px/mm (8 assemblies per image) a bolt's T of 22-81 px takes the entered
    object's direction; at 2-3 px/mm its own shape and contact give it (ENTRY_MAX_PX)."""
    import random
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import segment as S

    def directions(image):
        return [tuple(r["features"].get("direction") or ()) for r in segment_image(image)["regions"]
                if r["label"] == "BOLT"]
    small, _ = render_scene([random_planar_plan(3, 3000 + j) for j in range(8)], seed=300,
                            difficulty="easy", loose=0)
    large, _ = render_scene([random_planar_plan(random.Random(7).randint(2, 4), 7)], seed=7,
                            difficulty="easy", loose=0)
    default = {"small": directions(small), "large": directions(large)}
    monkeypatch.setattr(S, "MAX_ENTRY_SNAP", 0.0)        # the rule off
    off = {"small": directions(small), "large": directions(large)}
    monkeypatch.setattr(S, "MAX_ENTRY_SNAP", 45.0)
    monkeypatch.setattr(S, "ENTRY_MAX_PX", 10 ** 9)      # the rule for every size
    every = {"small": directions(small), "large": directions(large)}
    assert default["small"] == every["small"] != off["small"]
    assert default["large"] == off["large"] != every["large"]


def test_colour_table_is_the_nearest_prototype():
    """The colour look-up table (nearest prototype by a matrix product) against the direct
    weighted Lab distance to every prototype, on sampled colours."""
    from baufix_kb.vision import segment as S
    lut = S._build_lut()
    assert lut.shape == (32768,)
    levels = np.arange(32, dtype=np.float32) * 8 + 4
    rng = np.random.default_rng(3)
    idx = rng.choice(32768, 3000, replace=False)
    bgr = np.stack([levels[idx >> 10], levels[(idx >> 5) & 31], levels[idx & 31]], axis=-1)
    lab = cv2.cvtColor((bgr.reshape(-1, 1, 3) / 255.0).astype(np.float32),
                       cv2.COLOR_BGR2Lab).reshape(-1, 3)
    pl, classes = S.colour_prototypes()
    d = (((lab[:, None, :] - pl[None, :, :]) * S.LAB_WEIGHTS) ** 2).sum(-1)
    want = np.array(classes, np.uint8)[d.argmin(axis=1)]
    want[np.sqrt(d.min(axis=1)) > S.FAR] = S.OTHER
    want[bgr.max(axis=1) < 58] = S.DARK
    assert (lut[idx] == want).all()
    assert len(set(want.tolist())) >= 8  # the sample holds most classes
