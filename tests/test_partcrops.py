"""The crop classifier of photo regions: crops, how its opinion enters a region's label,
the packaged model, and the training script's crops and fit."""
import os
import sys

import numpy as np
import pytest

from baufix_kb.vision import partcrops, photoseg
from baufix_kb.vision.photoseg import CLASSES, COLOURS, PART_CLASSES, regions_from_probabilities

HAVE_PARTS = os.path.exists(partcrops.MODEL_PATH)
TOOLS = os.path.join(os.path.dirname(__file__), "..", "tools")


def test_crop_centres_the_region_and_records_its_size():
    image = np.full((240, 320, 3), 90, np.uint8)
    image[100:120, 150:190] = (10, 20, 250)
    mask = np.ones((20, 40), bool)
    c = partcrops.region_crop(image, mask, 150, 100)
    side = round(40 * partcrops.MARGIN + partcrops.PAD)
    assert c.shape == (5, partcrops.SIZE, partcrops.SIZE)
    # the mask's share of the square, its centre on the crop's centre
    assert c[3].mean() == pytest.approx(40 * 20 / side ** 2, abs=0.03)
    ys, xs = np.nonzero(c[3] > 0.5)
    assert abs(xs.mean() - (partcrops.SIZE - 1) / 2) < 1 and abs(ys.mean() - (partcrops.SIZE - 1) / 2) < 1
    assert np.allclose(c[4], np.log(side / np.sqrt(240 * 320)))
    assert c[2, 20, 20] == pytest.approx(250 / 255) and c[2, 0, 0] == pytest.approx(90 / 255)


def test_crop_at_the_image_border_repeats_edge_pixels():
    image = np.zeros((60, 80, 3), np.uint8)
    image[:, :5] = 200
    c = partcrops.region_crop(image, np.ones((10, 5), bool), 0, 25)
    assert c.shape == (5, partcrops.SIZE, partcrops.SIZE) and np.isfinite(c).all()
    assert c[0, 20, :8].min() > 0.7     # left of the image: the bright column repeated


def test_crop_does_not_depend_on_the_image_resolution():
    rng = np.random.default_rng(3)
    small = (rng.random((120, 160, 3)) * 255).astype(np.uint8)
    import cv2
    small = cv2.GaussianBlur(small, (0, 0), 2)
    big = cv2.resize(small, (320, 240), interpolation=cv2.INTER_LINEAR)
    a = partcrops.region_crop(small, np.ones((20, 30), bool), 40, 50)
    b = partcrops.region_crop(big, np.ones((40, 60), bool), 80, 100)
    assert np.abs(a[:3] - b[:3]).mean() < 0.03
    assert np.allclose(a[4], b[4], atol=0.03)


def _two_regions():
    cp = np.zeros((len(CLASSES), 40, 60), np.float32)
    cp[0] = 1
    kp = np.full((len(COLOURS), 40, 60), 0.01, np.float32)
    kp[COLOURS.index("red")] = 1
    for sl in ((slice(5, 15), slice(5, 15)), (slice(20, 35), slice(30, 50))):
        cp[:, sl[0], sl[1]] = 0
        cp[CLASSES.index("CUBE"), sl[0], sl[1]] = 0.6
        cp[CLASSES.index("BOLT"), sl[0], sl[1]] = 0.4
    return cp, kp, np.full((80, 120, 3), 128, np.uint8)


class _Says:
    def __init__(self, label):
        self.label, self.asked = label, []

    def __call__(self, image, regions):
        self.asked.append([(m.shape, x0, y0, int(m.sum())) for m, x0, y0 in regions])
        p = np.full((len(regions), len(PART_CLASSES)), 0.01)
        if self.label:
            p[:, PART_CLASSES.index(self.label)] = 0.94
        return p / p.sum(axis=1, keepdims=True)


def test_the_crop_classifier_can_overrule_the_pixels():
    cp, kp, image = _two_regions()
    alone = regions_from_probabilities(cp, kp, image.shape[:2], image=image)
    assert [r["label"] for r in alone["regions"]] == ["CUBE", "CUBE"]
    says = _Says("BOLT")
    r = regions_from_probabilities(cp, kp, image.shape[:2], image=image, part_classifier=says)
    # asked once, about both regions, with their full-resolution masks
    assert len(says.asked) == 1
    assert sorted(a[3] for a in says.asked[0]) == [pytest.approx(400, rel=0.02),
                                                    pytest.approx(1200, rel=0.02)]
    assert [x["label"] for x in r["regions"]] == ["BOLT", "BOLT"]
    assert all(x["alternatives"][0][0] == "CUBE" for x in r["regions"])
    w, t = photoseg.PART_WEIGHT, photoseg.PART_TEMPERATURE

    def score(pix, crop):
        return (max(pix, 1e-6) ** (1 - w) * crop ** w) ** (1 / t)
    total = score(0.4, 0.94) + score(0.6, 0.01) + 5 * score(0, 0.01)
    assert r["regions"][0]["confidence"] == pytest.approx(score(0.4, 0.94) / total, abs=2e-3)
    assert r["regions"][0]["alternatives"][0][1] == pytest.approx(score(0.6, 0.01) / total, abs=2e-3)
    # no opinion (uniform): the pixels' labels and the order of their alternatives
    flat = regions_from_probabilities(cp, kp, image.shape[:2], image=image,
                                      part_classifier=_Says(None))
    assert [(x["label"], [a for a, _ in x["alternatives"]]) for x in flat["regions"]] == \
        [(x["label"], [a for a, _ in x["alternatives"]]) for x in alone["regions"]]


def test_without_the_image_the_classifier_is_not_asked():
    cp, kp, _ = _two_regions()
    says = _Says("BOLT")
    r = regions_from_probabilities(cp, kp, (80, 120), part_classifier=says)
    assert says.asked == [] and [x["label"] for x in r["regions"]] == ["CUBE", "CUBE"]


@pytest.mark.skipif(not HAVE_PARTS, reason="no crop classifier file")
def test_packaged_classifier_is_small_and_gives_distributions():
    assert os.path.getsize(partcrops.MODEL_PATH) <= 2 * 2 ** 20
    clf = partcrops.default_classifier()
    image = np.full((240, 320, 3), 120, np.uint8)
    p = clf(image, [(np.ones((20, 30), bool), 10, 10), (np.ones((5, 50), bool), 200, 100)])
    assert p.shape == (2, len(PART_CLASSES)) and np.allclose(p.sum(axis=1), 1)
    assert clf(image, []).shape == (0, len(PART_CLASSES))
    seg = photoseg.PhotoSegmenter()
    assert seg.parts is not None and seg.parts.path == partcrops.MODEL_PATH
    assert photoseg.PhotoSegmenter(parts_path=None).parts is None


@pytest.mark.skipif(not HAVE_PARTS, reason="no crop classifier file")
def test_packaged_classifier_tells_a_bar_from_a_cube():
    """Drawn shapes, not renders: a long wooden strip with holes and a compact red square."""
    import cv2
    image = np.full((240, 320, 3), (150, 160, 165), np.uint8)
    cv2.rectangle(image, (40, 100), (200, 122), (120, 170, 215), -1)      # wood, BGR
    for x in range(55, 200, 30):
        cv2.circle(image, (x, 111), 4, (60, 80, 100), -1)
    cv2.rectangle(image, (240, 60), (275, 95), (30, 30, 200), -1)        # a red block
    bar = np.zeros((23, 161), bool)
    bar[:, :] = True
    cube = np.ones((36, 36), bool)
    p = partcrops.default_classifier()(image, [(bar, 40, 100), (cube, 240, 60)])
    assert PART_CLASSES[int(p[0].argmax())] == "BAR"
    assert PART_CLASSES[int(p[1].argmax())] != "BAR"


def _training_script():
    sys.path.insert(0, TOOLS)
    import train_photoparts
    return train_photoparts


def test_training_crops_are_the_true_parts_and_the_regions():
    tp = _training_script()

    class Seg:  # pixel probabilities that find one region: the cube
        def outputs(self, image):
            cp = np.zeros((len(CLASSES), 30, 40), np.float32)
            cp[0] = 1
            cp[:, 10:20, 10:20] = 0
            cp[CLASSES.index("CUBE"), 10:20, 10:20] = 1
            kp = np.full((len(COLOURS), 30, 40), 0.1, np.float32)
            return cp, kp, 0.0, None
    image = np.full((60, 80, 3), 100, np.uint8)
    mask = np.zeros((60, 80), np.uint8)
    mask[20:40, 20:40] = 1      # the cube, where the region is
    mask[50:52, 0:10] = 2       # a bolt of 20 pixels: too small
    parts = [{"id": 1, "label": "CUBE"}, {"id": 2, "label": "BOLT"}]
    crops, kinds = tp.scene_crops(Seg(), image, mask, parts)
    assert kinds == [PART_CLASSES.index("CUBE")] * 2
    assert all(c.shape == (5, partcrops.SIZE, partcrops.SIZE) for c in crops)
    assert np.allclose(crops[0], crops[1], atol=0.05)   # the region is the true mask


def test_training_is_seeded_and_exports_a_working_model(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("onnx")
    tp = _training_script()
    rng = np.random.default_rng(0)
    X = rng.random((96, 5, partcrops.SIZE, partcrops.SIZE)).astype(np.float32)
    y = np.arange(96) % len(PART_CLASSES)
    X[y == 2, 0] += 1.0      # something to learn
    nets = [tp.fit(X, y, epochs=2, width=4, seed=5, batch=16, log=lambda s: None) for _ in range(2)]
    a, b = (list(n.state_dict().values()) for n in nets)
    assert all(np.array_equal(u.numpy(), v.numpy()) for u, v in zip(a, b))
    out = str(tmp_path / "parts.onnx")
    tp.export_onnx(nets[0], out)
    clf = partcrops.PartClassifier(out)
    image = np.full((60, 80, 3), 100, np.uint8)
    p = clf(image, [(np.ones((10, 10), bool), 5, 5)] * 3)
    assert p.shape == (3, len(PART_CLASSES)) and np.allclose(p.sum(axis=1), 1)


def test_training_script_without_model_or_renders_says_so_in_one_line(tmp_path, capsys):
    tp = _training_script()
    for args, want in ((["--model", str(tmp_path / "none.onnx"), "--cache", str(tmp_path)],
                        "none.onnx: no such model file"),
                       (["--cache", str(tmp_path)], "no training renders")):
        with pytest.raises(SystemExit) as exc:
            tp.main(args)
        err = capsys.readouterr().err.strip()
        assert exc.value.code == 2 and want in err and len(err.splitlines()) == 1
