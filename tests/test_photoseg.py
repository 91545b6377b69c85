"""The learned photo segmenter: model file, regions from pixel probabilities, the switch
between flat drawings and photographs, accuracy on fresh renders, schema, determinism."""
import json
import os
import random

import numpy as np
import pytest

from baufix_kb.jsonfiles import check_regions
from baufix_kb.vision import photoseg
from baufix_kb.vision.photoseg import CLASSES, COLOURS, EDGE, regions_from_probabilities
from baufix_kb.vision.segmenter import segment_image

HAVE_MODEL = os.path.exists(photoseg.MODEL_PATH)
needs_model = pytest.mark.skipif(not HAVE_MODEL, reason="no model file")


def _probs(h, w):
    cp = np.zeros((len(CLASSES), h, w), np.float32)
    cp[0] = 1.0
    kp = np.full((len(COLOURS), h, w), 0.01, np.float32)
    return cp, kp


def _paint(cp, kp, sl, label, colour, p=0.9):
    cp[:, sl[0], sl[1]] = (1 - p) / (len(CLASSES) - 1)
    cp[CLASSES.index(label), sl[0], sl[1]] = p
    if colour:
        kp[:, sl[0], sl[1]] = 0.01
        kp[COLOURS.index(colour), sl[0], sl[1]] = 1.0


def test_touching_parts_are_split_by_the_edge_class():
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 30), slice(10, 30)), "CUBE", "red")
    _paint(cp, kp, (slice(10, 30), slice(31, 51)), "CUBE", "blue")
    _paint(cp, kp, (slice(10, 30), slice(30, 31)), "EDGE", None)
    r = regions_from_probabilities(cp, kp, (120, 160))
    got = sorted((x["label"], x["color"]) for x in r["regions"])
    assert got == [("CUBE", "blue"), ("CUBE", "red")]
    assert r["adjacency"] == [[1, 2]] and r["clusters"] == [[1, 2]]
    check_regions(r)


def test_an_island_of_another_class_joins_its_part_and_becomes_an_alternative():
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 40)), "CUBE", "green")
    _paint(cp, kp, (slice(20, 24), slice(20, 24)), "BOLT", "green", p=0.6)
    r = regions_from_probabilities(cp, kp, (120, 160))
    assert [(x["label"], x["color"]) for x in r["regions"]] == [("CUBE", "green")]
    reg = r["regions"][0]
    assert reg["area"] == 60 * 60
    assert reg["alternatives"] and reg["alternatives"][0][0] == "BOLT"
    assert 0.5 < reg["confidence"] < 1.0


def test_colour_is_restricted_to_the_kinds_colours():
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 20), slice(5, 60)), "BAR", "ivory")   # a lit bar: ivory-ish
    kp[COLOURS.index("wood"), 10:20, 5:60] = 0.3
    r = regions_from_probabilities(cp, kp, (120, 160))
    assert [(x["label"], x["color"]) for x in r["regions"]] == [("BAR", "wood")]
    assert r["regions"][0]["features"]["bar_holes"] in (3, 5, 7)


def test_no_model_file_is_a_usage_error(tmp_path):
    from ernest.errors import UsageError
    with pytest.raises(UsageError, match="no photo segmentation model"):
        photoseg.PhotoSegmenter(str(tmp_path / "none.onnx"))


@needs_model
def test_model_loads_small_and_gives_distributions():
    assert os.path.getsize(photoseg.MODEL_PATH) <= 20 * 2 ** 20
    seg = photoseg.default_segmenter()
    img = np.full((240, 320, 3), 120, np.uint8)
    cp, kp, flat = seg.probabilities(img)
    assert cp.shape == (len(CLASSES), 120, 160) and kp.shape == (len(COLOURS), 120, 160)
    assert np.allclose(cp.sum(axis=0), 1, atol=1e-4) and 0 <= flat <= 1


def _flat(seed, diff):
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene
    plan = random_planar_plan(1 + seed % 4, random.Random(seed))
    return render_scene([plan], seed=seed, difficulty=diff)


@needs_model
@pytest.mark.parametrize("seed,diff", [(810001, "easy"), (810002, "medium"), (810003, "hard")])
def test_flat_drawings_go_to_the_colour_segmenter(seed, diff):
    from baufix_kb.vision import score
    img, truth = _flat(seed, diff)
    assert photoseg.default_segmenter().domain(img) > photoseg.FLAT_THRESHOLD
    r = segment_image(img)
    assert "photoseg" not in json.dumps(r.get("source"))
    assert score(r, truth)["label_accuracy"] >= 0.9


@needs_model
def test_domain_decides_on_half_the_pixels_and_sends_crowded_drawings_to_colour():
    """Eight assemblies at 0.9-1.2 px/mm and a very hard drawing, among the closest flat
    cases of the switch, stay flat drawings."""
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene
    seg = photoseg.default_segmenter()
    plans = [random_planar_plan(3, 9000 + j) for j in range(8)]
    crowded, _ = render_scene(plans, seed=900, difficulty="easy", loose=0)
    hard, _ = _flat(810005, "very-hard")
    for img in (crowded, hard):
        p = seg.domain(img)
        assert p > photoseg.FLAT_THRESHOLD
        small = photoseg._scaled(img, photoseg.DOMAIN_SIZE)
        assert small.shape[0] * small.shape[1] <= 1.2 * photoseg.DOMAIN_SIZE[0] * photoseg.DOMAIN_SIZE[1]
        assert "photo" not in str(segment_image(img).get("source"))


#: measured with the packaged model on the render below (see docs/vision.md), minus a margin
MIN_PARTS_LABELLED = 0.2
MIN_PIXEL_ACCURACY = 0.5


@pytest.fixture(scope="module")
def photo_render():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo import random_scene
    # a held-out seed (training uses 10000 + i), preset c, a small image, few samples
    return random_scene(990003, "c", size=(320, 240), samples=4)


def _scores(regions, labmap, mask, parts):
    import sys
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tools"))
    from train_photoseg import part_scores, pixel_scores
    ps = part_scores(regions, mask, parts)
    pred, true = pixel_scores(labmap, mask, parts)
    fg = true > 0
    return sum(g for _, g in ps) / len(ps), float((pred[fg] == true[fg]).mean()), len(ps)


@needs_model
def test_a_photo_render_is_labelled_validates_and_is_deterministic(photo_render):
    image, mask, truth = photo_render
    seg = photoseg.default_segmenter()
    assert seg.domain(image) <= photoseg.FLAT_THRESHOLD
    r = segment_image(image)
    check_regions(r)
    again, labmap = seg.segment(image, return_classes=True)
    assert r == again
    labelled, pixels, n = _scores(r, labmap, mask, truth["parts"])
    assert n >= 8
    assert labelled >= MIN_PARTS_LABELLED and pixels >= MIN_PIXEL_ACCURACY, (labelled, pixels)
    for reg in r["regions"]:
        assert 0 < reg["confidence"] <= 1 and reg["label"] in CLASSES[1:EDGE]
        assert reg["alternatives"] and reg["alternatives"][0][0] != reg["label"]


def test_a_relabelled_region_takes_the_colour_of_its_new_kind():
    from baufix_kb.detect import cluster_dataset
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 30), slice(10, 40)), "FELLY", "orange", p=0.55)
    cp[CLASSES.index("BOLT"), 10:30, 10:40] = 0.4
    kp[COLOURS.index("red"), 10:30, 10:40] = 0.5        # orange 1.0 > red 0.5
    r = regions_from_probabilities(cp, kp, (120, 160))
    (reg,) = r["regions"]
    # a felly is red whatever the colour head says; read as a bolt it is orange
    assert (reg["label"], reg["color"]) == ("FELLY", "red")
    assert reg["alternatives"][0][0] == "BOLT"
    assert reg["features"]["alt_colors"] == {"BOLT": "orange"}
    ds = cluster_dataset(r, [reg["id"]], {str(reg["id"]): "BOLT"})
    (prim,) = ds.primitives
    assert prim.concept == "BOLT" and prim.data["color"] == "orange"
    ds = cluster_dataset(r, [reg["id"]])
    assert ds.primitives[0].data["color"] == "red"


def _paint_edge(cp, sl, second, p=0.6):
    """Edge pixels whose most likely part class is ``second``."""
    cp[:, sl[0], sl[1]] = (1 - p - 0.25) / (len(CLASSES) - 2)
    cp[EDGE, sl[0], sl[1]] = p
    cp[CLASSES.index(second), sl[0], sl[1]] = 0.25


def test_a_sliver_the_net_calls_edge_is_a_part_of_its_own():
    # a cube, and next to it a bolt head seen only as a sliver: all EDGE, BOLT second
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 40)), "CUBE", "blue")
    _paint_edge(cp, (slice(10, 40), slice(40, 44)), "BOLT")
    kp[:, 10:40, 40:44] = 0.01
    kp[COLOURS.index("red"), 10:40, 40:44] = 1.0
    r = regions_from_probabilities(cp, kp, (120, 160))
    got = sorted((x["label"], x["color"], x["area"]) for x in r["regions"])
    assert [g[:2] for g in got] == [("BOLT", "red"), ("CUBE", "blue")]
    assert abs(got[0][2] - 60 * 8) < 70 and abs(got[1][2] - 60 * 60) < 70   # (bilinear edges)
    assert r["clusters"] == [[1, 2]]
    # turned off, the sliver's inner pixels go to the cube, the rest to nothing
    r = regions_from_probabilities(cp, kp, (120, 160), sliver_ratio=0)
    assert [x["label"] for x in r["regions"]] == ["CUBE"]


def test_an_edge_strip_between_two_parts_makes_no_part():
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 30)), "CUBE", "red")
    _paint(cp, kp, (slice(10, 40), slice(34, 54)), "CUBE", "green")
    _paint_edge(cp, (slice(10, 40), slice(30, 34)), "CUBE")
    r = regions_from_probabilities(cp, kp, (120, 160))
    assert sorted((x["label"], x["color"]) for x in r["regions"]) == [("CUBE", "green"), ("CUBE", "red")]
    assert len(r["regions"]) == 2


def test_touching_fragments_of_one_colour_are_joined_when_unsure():
    # one red part the net reads half as cube, half as bolt, unsure of both
    cp, kp = _probs(60, 80)
    _paint(cp, kp, (slice(10, 40), slice(10, 25)), "CUBE", "red", p=0.5)
    _paint(cp, kp, (slice(10, 40), slice(25, 40)), "BOLT", "red", p=0.45)
    cp[CLASSES.index("BOLT"), 10:40, 10:25] = 0.4
    cp[CLASSES.index("CUBE"), 10:40, 25:40] = 0.4
    assert len(regions_from_probabilities(cp, kp, (120, 160), merge_conf=0, boundary_edge=0)["regions"]) == 2
    r = regions_from_probabilities(cp, kp, (120, 160), merge_conf=0.6, boundary_edge=0)
    (reg,) = r["regions"]
    assert reg["label"] in ("CUBE", "BOLT") and reg["color"] == "red"
    assert {reg["label"], reg["alternatives"][0][0]} == {"CUBE", "BOLT"}
    assert abs(reg["area"] - 60 * 60) < 130
    # a sure cube next to a sure bolt of the same colour stays two parts
    cp2, kp2 = _probs(60, 80)
    _paint(cp2, kp2, (slice(10, 40), slice(10, 25)), "CUBE", "red", p=0.9)
    _paint(cp2, kp2, (slice(10, 40), slice(25, 40)), "BOLT", "red", p=0.9)
    assert len(regions_from_probabilities(cp2, kp2, (120, 160), merge_conf=0.6,
                                          boundary_edge=0)["regions"]) == 2


def _tools():
    import sys
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tools"))
    import train_photoseg
    return train_photoseg


def test_the_unet2_net_gives_every_head_on_the_half_resolution_grid():
    torch = pytest.importorskip("torch")
    T = _tools()
    net = T.build_net(8, "unet2").eval()
    with torch.no_grad():
        out = net(torch.full((1, 3, 64, 96), 128.0))
    assert tuple(out.shape) == (1, len(CLASSES) + len(COLOURS) + 2, 32, 48)
    assert sum(p.numel() for p in net.parameters()) > sum(
        p.numel() for p in T.build_net(8, "unet").parameters())


def test_render_shards_split_the_jobs_without_overlap():
    T = _tools()
    jobs = T._job_list(10, 3, 2)
    shards = [jobs[k::3] for k in range(3)]
    assert sorted(sum(shards, [])) == sorted(jobs) and sum(map(len, shards)) == len(jobs)


def test_stress_scenes_hold_bolts_into_cubes_and_the_confused_loose_parts():
    pytest.importorskip("mitsuba")
    T = _tools()
    image, mask, truth = T.stress_scene(30000, "c", "grey cloth", samples=2, size=(160, 120))
    labels = [p["label"] for p in truth["parts"]]
    assert "CUBE" in labels and "BOLT" in labels
    ids = {int(p["id"]) for p in truth["parts"]}
    assert set(np.unique(mask).tolist()) - {0} <= ids
    loose = truth["loose"]
    kinds = {d["kind"] for d in T.STRESS_LOOSE}
    assert 2 <= len(loose) <= 5
    assert all((x.get("kind") or x.get("label")) in kinds for x in loose), loose
    again = T.stress_scene(30000, "c", "grey cloth", samples=2, size=(160, 120))
    assert np.array_equal(again[1], mask)


def _tiny_nets(tmp_path, instances):
    """Two tiny nets (seeds 0 and 1), with an instance head where ``instances`` says,
    exported to ONNX: their paths, the tools module and a forward pass through cv2.dnn."""
    torch = pytest.importorskip("torch")
    pytest.importorskip("onnx")
    import cv2
    T = _tools()
    paths = []
    for seed, head in enumerate(instances):
        torch.manual_seed(seed)
        net = T.build_net(4, instances=head).eval()
        paths.append(str(tmp_path / f"m{seed}.onnx"))
        T.export_onnx(net, paths[-1])

    def run(path, img):
        net = cv2.dnn.readNetFromONNX(path)
        net.setInput(cv2.dnn.blobFromImage(img))
        return net.forward()[0]
    return paths, T, run


def test_a_weighted_merge_is_the_weighted_mean_of_the_nets_logits(tmp_path):
    paths, T, forward = _tiny_nets(tmp_path, (False, False))
    out = str(tmp_path / "merged.onnx")
    T.merge_models(paths, out, domain="first", half=False, weights=[3, 1])
    img = np.random.default_rng(0).integers(0, 255, (64, 96, 3)).astype(np.uint8)
    a, b, m = (forward(p, img) for p in (paths[0], paths[1], out))
    nk = len(CLASSES) + len(COLOURS)
    assert np.allclose(m[:nk], 0.75 * a[:nk] + 0.25 * b[:nk], atol=1e-4)
    assert np.allclose(m[nk:], a[nk:], atol=1e-5)          # the first model's domain head
    assert not np.allclose(m[:nk], 0.5 * (a[:nk] + b[:nk]), atol=1e-3)


def _two_bars_touching():
    """Two bars of one wood side by side (one class component) and a bolt on its own."""
    truth = np.zeros((60, 80), np.uint8)
    truth[10:20, 5:70] = 1
    truth[20:30, 10:75] = 2
    truth[40:52, 30:42] = 3
    cp, kp = _probs(30, 40)
    small = truth[::2, ::2]
    for pid, label, colour in ((1, "BAR", "wood"), (2, "BAR", "wood"), (3, "BOLT", "red")):
        sel = small == pid
        cp[:, sel] = 0.1 / (len(CLASSES) - 1)
        cp[CLASSES.index(label), sel] = 0.9
        kp[:, sel] = 0.01
        kp[COLOURS.index(colour), sel] = 1.0
    return truth, cp, kp


def test_instance_targets_as_the_head_output_split_touching_bars_into_their_parts():
    truth, cp, kp = _two_bars_touching()
    alone = regions_from_probabilities(cp, kp, truth.shape)["regions"]
    assert sorted(r["label"] for r in alone) == ["BAR", "BOLT"]       # the bars are one region
    heat, off, _ = photoseg.instance_targets(truth[::2, ::2])
    centres = np.concatenate([heat[None], off * photoseg.OFFSET_SCALE])
    regions = regions_from_probabilities(cp, kp, truth.shape, centres=centres, centre_min=0.3)["regions"]
    assert sorted(r["label"] for r in regions) == ["BAR", "BAR", "BOLT"]
    bars = sorted(r["area"] for r in regions if r["label"] == "BAR")
    assert all(abs(a - 650) <= 65 for a in bars), bars       # each bar 10 × 65 pixels


def test_a_region_pointing_to_one_centre_stays_whole():
    truth, cp, kp = _two_bars_touching()
    merged = truth.copy()
    merged[merged == 2] = 1                                   # what if it were one part
    heat, off, _ = photoseg.instance_targets(merged[::2, ::2])
    centres = np.concatenate([heat[None], off * photoseg.OFFSET_SCALE])
    regions = regions_from_probabilities(cp, kp, truth.shape, centres=centres, centre_min=0.3)["regions"]
    assert sorted(r["label"] for r in regions) == ["BAR", "BOLT"]
    off_only = regions_from_probabilities(cp, kp, truth.shape, centres=centres, centre_min=0)
    assert len(off_only["regions"]) == 2


def test_a_merge_keeps_the_instance_head_of_its_first_net_apart_from_the_mean(tmp_path):
    paths, T, forward = _tiny_nets(tmp_path, (True, False))
    out = str(tmp_path / "merged.onnx")
    T.merge_models(paths, out, domain="first", half=False)
    img = np.random.default_rng(0).integers(0, 255, (64, 96, 3)).astype(np.uint8)
    a, b, m = (forward(p, img) for p in (paths[0], paths[1], out))
    nk, nb = len(CLASSES) + len(COLOURS), len(CLASSES) + len(COLOURS) + 2
    assert a.shape[0] == nb + photoseg.INSTANCE_CHANNELS and m.shape == a.shape and b.shape[0] == nb
    assert np.allclose(m[:nk], 0.5 * (a[:nk] + b[:nk]), atol=1e-4)
    assert np.allclose(m[nk:], a[nk:], atol=1e-5)          # domain and instance head: the first's
    seg = photoseg.PhotoSegmenter(out, parts_path=None)
    cp, kp, flat, centres = seg.outputs(img)
    assert centres.shape == (3,) + cp.shape[1:]
    img = photoseg._scaled(img, photoseg.INPUT_SIZE)         # what outputs() gives the net
    assert np.allclose(centres[1:], forward(out, img)[nb + 1:] * photoseg.OFFSET_SCALE, atol=1e-4)
    img = photoseg._scaled(img, photoseg.DOMAIN_SIZE)         # the domain: its two logits only
    d = forward(paths[0], img)[nk:nb]
    assert abs(seg.domain(img) - float((1 / (1 + np.exp(d[0] - d[1]))).mean())) < 1e-4


def test_pieces_of_a_bar_behind_another_are_joined_but_crossing_bars_are_not():
    cp, kp = _probs(30, 40)
    bar, edge = CLASSES.index("BAR"), CLASSES.index("EDGE")
    over = (slice(11, 13), slice(2, 38))                    # the bar in front, across
    under = [(slice(1, 11), slice(18, 22)), (slice(13, 23), slice(18, 22))]   # the one behind
    for sl in [over] + under:
        _paint(cp, kp, sl, "BAR", "wood")
    for rows in (slice(10, 11), slice(13, 14)):               # the net's boundary between them
        _paint(cp, kp, (rows, slice(18, 22)), "EDGE", "wood")
    centres = np.zeros((3, 30, 40), np.float32)
    centres[0, 12, 20] = 1.0
    yy, xx = np.mgrid[0:30, 0:40].astype(np.float32)
    centres[1], centres[2] = 12 - yy, 20 - xx                 # every pixel points to (12, 20)
    regions = regions_from_probabilities(cp, kp, (60, 80), centres=centres, centre_min=0.3)["regions"]
    assert [r["label"] for r in regions] == ["BAR", "BAR"]
    areas = sorted(r["area"] for r in regions)
    assert areas[0] >= 0.7 * 2 * 36 * 4 and areas[1] >= 0.7 * 2 * 10 * 4 * 4, areas
    alone = regions_from_probabilities(cp, kp, (60, 80))["regions"]
    assert len(alone) == 3                                   # without the head: three pieces
