"""Region formation on photographs: fragments of one part joined where the network sees no
boundary, the geometry of oblique views left to photogeom, photo-01 end to end."""
import json
import os

import numpy as np
import pytest

from baufix_kb import photogeom
from baufix_kb.vision import photoseg
from baufix_kb.vision.photoseg import CLASSES, COLOURS, EDGE, regions_from_probabilities

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLES = os.path.join(HERE, "..", "examples", "baufix")


def _probs(h, w):
    cp = np.zeros((len(CLASSES), h, w), np.float32)
    cp[0] = 1.0
    kp = np.full((len(COLOURS), h, w), 0.01, np.float32)
    return cp, kp


def _paint(cp, kp, sl, label, colour, p=0.6, second=None):
    cp[:, sl[0], sl[1]] = (1 - p) / (len(CLASSES) - 1)
    cp[CLASSES.index(label), sl[0], sl[1]] = p
    if second:
        cp[CLASSES.index(second), sl[0], sl[1]] = 1 - p - 0.02
        cp[0, sl[0], sl[1]] = 0.02
    if colour:
        kp[:, sl[0], sl[1]] = 0.01
        kp[COLOURS.index(colour), sl[0], sl[1]] = 1.0


def _head(edge_p=None, right_colour="red"):
    """A red bolt head read two thirds BOLT, one third CUBE (photo-01's failure)."""
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 30)), "BOLT", "red", second="CUBE")
    _paint(cp, kp, (slice(10, 40), slice(30, 40)), "CUBE", right_colour, second="BOLT")
    if edge_p is not None:               # the net sees a boundary between the two
        cp[:, 10:40, 29:31] = (1 - edge_p) / (len(CLASSES) - 1)
        cp[EDGE, 10:40, 29:31] = edge_p
    return cp, kp


def test_fragments_of_one_part_with_no_boundary_between_are_one_region():
    cp, kp = _head()
    r = regions_from_probabilities(cp, kp, (120, 160))
    (reg,) = r["regions"]
    assert (reg["label"], reg["color"]) == ("BOLT", "red")
    assert reg["alternatives"][0][0] == "CUBE" and reg["confidence"] < 0.6
    assert abs(reg["area"] - 60 * 60) < 130
    # turned off: two regions, as before
    assert len(regions_from_probabilities(cp, kp, (120, 160), boundary_edge=0)["regions"]) == 2


def test_fragments_stay_apart_where_the_net_sees_an_edge_or_the_colours_differ():
    cp, kp = _head(edge_p=0.7)
    assert len(regions_from_probabilities(cp, kp, (120, 160))["regions"]) == 2
    cp, kp = _head(right_colour="blue")
    r = regions_from_probabilities(cp, kp, (120, 160))
    assert sorted((x["label"], x["color"]) for x in r["regions"]) == [("BOLT", "red"), ("CUBE", "blue")]


def test_a_region_below_the_least_area_is_left_out():
    cp, kp = _probs(120, 160)                        # a 640x480 image: 4x4 pixels a cell
    _paint(cp, kp, (slice(20, 60), slice(20, 60)), "CUBE", "red", p=0.9)
    # an edge blob read as a bolt (_edge_slivers): 12x12 px, below the least region area
    _paint(cp, kp, (slice(80, 83), slice(130, 133)), "EDGE", "green", p=0.6, second="BOLT")
    colours = lambda r: sorted(x["color"] for x in r["regions"])
    assert colours(regions_from_probabilities(cp, kp, (480, 640))) == ["red"]
    assert photoseg.MIN_REGION_AREA == 150
    old = photoseg.MIN_REGION_AREA
    try:
        photoseg.MIN_REGION_AREA = 0                  # only the instances' own floor
        assert colours(regions_from_probabilities(cp, kp, (480, 640))) == ["green", "red"]
    finally:
        photoseg.MIN_REGION_AREA = old


def test_photo_bolts_get_head_and_tip_from_their_neighbours_not_the_flat_view():
    # a bolt head seen side-on (taller than wide) left of a cube, an edge between them
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 18)), "BOLT", "red", p=0.9)
    _paint(cp, kp, (slice(10, 40), slice(20, 50)), "CUBE", "yellow", p=0.9)
    cp[:, 10:40, 18:20] = 0.01
    cp[EDGE, 10:40, 18:20] = 0.92
    r = regions_from_probabilities(cp, kp, (120, 160))
    assert r["source"] == photogeom.PHOTO_SOURCE
    bolt = next(x for x in r["regions"] if x["label"] == "BOLT")
    assert "head" not in bolt["features"] and "tip" not in bolt["features"]
    photogeom.complete(r)
    f = bolt["features"]
    assert f["tip"][0] > f["head"][0] + 5 and abs(f["tip"][1] - f["head"][1]) < 3   # towards the cube
    assert f["free_shaft"] is False                # a head alone shows no shaft


def test_shaft_shows_without_a_camera_only_for_photo_regions():
    long_bolt = {"id": 1, "label": "BOLT", "center": [20, 6], "axis": [[0, 6], [40, 6]],
                 "polygon": [[0, 0], [40, 0], [40, 12], [0, 12]],
                 "features": {"head": [2, 6], "tip": [40, 6]}, "adjacent": []}
    data = {"source": photogeom.PHOTO_SOURCE, "regions": [json.loads(json.dumps(long_bolt))]}
    photogeom.complete(data)
    assert data["regions"][0]["features"]["free_shaft"] is True
    data = {"regions": [json.loads(json.dumps(long_bolt))]}        # a flat drawing: the KB's ratio
    photogeom.complete(data)
    assert "free_shaft" not in data["regions"][0]["features"]


def test_a_bar_with_a_cube_alternative_keeps_its_holes():
    holes = [[10.0, 5.0], [30.0, 5.0], [50.0, 5.0]]
    data = {"regions": [
        {"id": 1, "label": "BAR", "alternatives": [["CUBE", 0.1]], "center": [30, 5],
         "axis": [[0, 5], [60, 5]], "area": 600,
         "features": {"bar_holes": 3, "hole_positions": [list(h) for h in holes]}, "adjacent": []}]}
    photogeom.complete(data)
    assert data["regions"][0]["features"]["hole_positions"] == holes


@pytest.mark.skipif(not os.path.exists(photoseg.MODEL_PATH), reason="no model file")
def test_photo_01_gives_its_assembly_with_the_readmes_command():
    """examples/baufix/photo-01.png through the reader of ``ernest analyze IMAGE --kb baufix``
    (no camera): the truth's assembly is found (mating feature graphs isomorphic)."""
    from ernest import load_kb
    from baufix_kb.detect import detect, read_scene, summarize
    from baufix_kb.mfg import plan_to_graph, same_assembly
    from baufix_kb.plans import parse_plan
    with open(os.path.join(EXAMPLES, "photo-01.photo-truth.json"), encoding="utf-8") as fh:
        truth = json.load(fh)
    kb = load_kb("baufix")
    data = read_scene(os.path.join(EXAMPLES, "photo-01.png")).data
    s = summarize(data, detect(kb, data), kb)
    found = [a["_graph"] for c in s["clusters"] for a in c["assemblies"]]
    (want,) = truth["assemblies"]
    assert any(same_assembly(g, plan_to_graph(parse_plan(want["plan"]))) for g in found)


def _cube_region(area, photo=True):
    f = {"color_confidence": 0.9, "alt_colors": {"BOLT": "orange"}} if photo else {}
    side = float(np.sqrt(area))
    return {"id": 1, "label": "CUBE", "color": "red", "confidence": 0.5,
            "alternatives": [["BOLT", 0.4], ["FELLY", 0.1]], "center": [100.0, 100.0],
            "axis": [[100 - side / 2, 100.0], [100 + side / 2, 100.0]], "area": area,
            "polygon": [[100 - side / 2, 100 - side / 2], [100 + side / 2, 100 - side / 2],
                        [100 + side / 2, 100 + side / 2], [100 - side / 2, 100 + side / 2]],
            "features": f, "adjacent": []}


def test_with_a_camera_a_felly_too_small_for_a_felly_is_a_bolt_head():
    P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]        # 2 px per mm, from above
    for mm2, want in ((150, "BOLT"), (photogeom.FELLY_MIN_MM2 + 50, "FELLY")):
        reg = dict(_cube_region(4 * mm2), label="FELLY", alternatives=[["BOLT", 0.25], ["CUBE", 0.1]])
        data = {"regions": [reg]}
        photogeom.complete(data, P)
        assert data["regions"][0]["label"] == want, mm2
    reg = dict(_cube_region(4 * 150), label="FELLY", alternatives=[["CUBE", 0.3]])
    data = {"regions": [reg]}                                     # no bolt reading offered
    photogeom.complete(data, P)
    assert data["regions"][0]["label"] == "FELLY"


def test_with_a_camera_a_cube_too_small_for_a_cube_is_a_bolt_head():
    P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]        # 2 px per mm, from above
    data = {"regions": [_cube_region(4 * 150)]}                   # 150 mm²: a bolt head
    photogeom.complete(data, P)
    r = data["regions"][0]
    assert (r["label"], r["color"], r["confidence"]) == ("BOLT", "orange", 0.4)
    assert r["alternatives"][0] == ["CUBE", 0.5] and r["features"]["alt_colors"] == {"CUBE": "red"}
    assert r["features"]["head"] and r["features"]["tip"]         # a bolt's geometry now
    for reg in (_cube_region(4 * 800), _cube_region(4 * 150, photo=False)):
        data = {"regions": [reg]}                                 # a cube; corrected input
        photogeom.complete(data, P)
        assert data["regions"][0]["label"] == "CUBE"
    data = {"regions": [_cube_region(4 * 150)]}                   # no camera: no scale
    photogeom.complete(data)
    assert data["regions"][0]["label"] == "CUBE"


def test_with_a_camera_a_large_unsure_bolt_is_its_cube_or_felly_alternative():
    P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]
    reg = _cube_region(4 * 900)                                   # 900 mm², square: no nail
    reg.update(label="BOLT", color="red", confidence=0.45, alternatives=[["FELLY", 0.35], ["CUBE", 0.2]])
    data = {"regions": [reg]}
    photogeom.complete(data, P)
    r = data["regions"][0]
    assert (r["label"], r["color"]) == ("FELLY", "red") and r["alternatives"][0] == ["BOLT", 0.45]
    reg = _cube_region(4 * 900)
    reg.update(label="BOLT", color="red", confidence=0.8, alternatives=[["CUBE", 0.2]])   # sure
    data = {"regions": [reg]}
    photogeom.complete(data, P)
    assert data["regions"][0]["label"] == "BOLT"


def _two_colour_block(right_bgr):
    """A block the net reads all as one green cube (BOLT second), left green, right
    ``right_bgr`` in the image; (cp, kp, image) at 120×160."""
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 50), slice(10, 60)), "CUBE", "green", p=0.65, second="BOLT")
    image = np.full((120, 160, 3), 90, np.uint8)               # a grey table
    image[20:100, 20:80] = (40, 170, 40)                         # green (BGR)
    image[20:100, 80:120] = right_bgr
    image[20:100, 20:120] = (image[20:100, 20:120] * np.linspace(0.7, 1.0, 100)[None, :, None]).astype(np.uint8)
    return cp, kp, image


def test_the_images_hue_splits_a_bolt_head_off_the_cube_the_net_merged_it_with():
    cp, kp, image = _two_colour_block((200, 90, 30))             # blue on the right
    r = regions_from_probabilities(cp, kp, (120, 160), image=image)
    got = sorted((x["label"], x["color"]) for x in r["regions"])
    assert got == [("BOLT", "blue"), ("CUBE", "green")]
    bolt = next(x for x in r["regions"] if x["label"] == "BOLT")
    assert abs(bolt["area"] - 80 * 40) < 300 and bolt["alternatives"][0][0] == "CUBE"
    from baufix_kb.jsonfiles import check_regions
    check_regions(r)
    # without the image, or turned off: one region, as before
    assert len(regions_from_probabilities(cp, kp, (120, 160))["regions"]) == 1
    assert len(regions_from_probabilities(cp, kp, (120, 160), image=image, hue_split=0)["regions"]) == 1


def test_one_colour_under_shading_is_not_split_by_hue():
    cp, kp, image = _two_colour_block((40, 170, 40))             # green all over, shaded
    r = regions_from_probabilities(cp, kp, (120, 160), image=image)
    assert [(x["label"], x["color"]) for x in r["regions"]] == [("CUBE", "green")]


def test_a_small_tapering_bolt_region_next_to_a_bar_is_no_loose_bolt():
    """With a camera, a few dozen pixels that happen to taper (a bolt head, 6 mm of it
    visible) are not a bolt lying free: its axis is square to the bar it touches."""
    P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]        # 2 px per mm, from above
    bolt = {"id": 1, "label": "BOLT", "color": "red", "center": [46.0, 30.0],
            "polygon": [[40, 26], [52, 29], [52, 31], [40, 34]],    # 12 px long, tapering
            "axis": [[40, 30], [52, 30]], "area": 70, "features": {"color_confidence": 0.9},
            "adjacent": [2]}
    bar = {"id": 2, "label": "BAR", "color": "wood", "center": [50.0, 43.0],
           "polygon": [[0, 40], [100, 40], [100, 46], [0, 46]], "axis": [[0, 43], [100, 43]],
           "area": 600, "features": {"color_confidence": 0.9}, "adjacent": [1]}
    assert photogeom.is_nail(bolt)                                  # its shape alone says "loose"
    data = {"regions": [bolt, bar]}
    photogeom.complete(data, P)
    f = data["regions"][0]["features"]
    assert f["tip"][1] > f["head"][1] + 2 and abs(f["tip"][0] - f["head"][0]) < 1   # towards the bar
    assert f["free_shaft"] is False


def test_an_elongated_orange_region_is_a_bolt_not_a_rhomb_nut():
    """photogeom.bolt_or_nut: the network's two readings of an orange region and its
    elongation decide (a bolt head with its neck is longer than a rhomb-nut)."""
    def region(elongation):
        return {"id": 1, "label": "RNUT", "color": "orange", "confidence": 0.45,
                "alternatives": [["BOLT", 0.40]], "center": [50.0, 50.0], "area": 300,
                "axis": [[40.0, 50.0], [60.0, 50.0]],
                "polygon": [[40, 45], [60, 45], [60, 55], [40, 55]],
                "features": {"elongation": elongation}, "adjacent": []}
    for elongation, want in ((2.6, "BOLT"), (1.2, "RNUT")):
        data = {"source": photogeom.PHOTO_SOURCE, "regions": [region(elongation)]}
        photogeom.complete(data)
        assert data["regions"][0]["label"] == want, elongation
    data = {"source": "photo truth", "regions": [region(2.6)]}   # corrected input: kept
    photogeom.complete(data)
    assert data["regions"][0]["label"] == "RNUT"
