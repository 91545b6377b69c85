"""The camera estimated for a photograph without a camera file (baufix_kb.camest), and the
slivers a camera tells from parts (photogeom.mark_sliver)."""
import doctest
import json
import os

import numpy as np
import pytest

from baufix_kb import camest, photogeom, viewcam
from baufix_kb.detect import NO_CAMERA, read_scene
from baufix_kb.photo.camera import Camera
from baufix_kb.vision import photoseg

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples", "baufix")


def _regions_seen_by(cam: Camera, labels, scale=1.0):
    """Regions of the given labels spread over the image, each of its label's median area
    (times ``scale``) as the camera sees the table at 10 mm where the region lies."""
    P = cam.P_mm()
    regions = []
    for k, label in enumerate(labels):
        u = cam.width * (0.2 + 0.6 * ((k * 0.37) % 1.0))
        v = cam.height * (0.2 + 0.6 * ((k * 0.61) % 1.0))
        s = viewcam.px_per_mm(P, [u, v], 10.0)
        regions.append({"id": k + 1, "label": label, "confidence": 0.8, "center": [u, v],
                        "area": camest.AREA_MM2[label] * scale * s * s})
    return {"image": {"width": cam.width, "height": cam.height}, "regions": regions,
            "source": photogeom.PHOTO_SOURCE}


def _centre_scale(P, w, h):
    return viewcam.px_per_mm(P, [w / 2, h / 2], 10.0)


@pytest.mark.parametrize("distance, size", [(250.0, (640, 480)), (700.0, (640, 480)),
                                            (400.0, (320, 240))])
def test_the_distance_of_regions_of_the_kits_sizes(distance, size):
    truth = camest.camera_at(distance, *size)
    data = _regions_seen_by(truth, ["CUBE", "BOLT", "BAR", "RNUT", "BOLT", "CUBE"])
    cam = camest.estimate_camera(data)
    assert cam is not None and cam.elevation_deg == camest.ELEVATION_DEG
    assert cam.distance_mm == pytest.approx(distance, rel=0.02)
    # at another elevation the scale at the image centre is what the estimate gets right
    other = Camera(45.0, 120.0, distance, (30.0, -10.0, 0.0), width=size[0], height=size[1])
    cam = camest.estimate_camera(_regions_seen_by(other, ["CUBE"] * 5))
    ratio = _centre_scale(cam.P_mm(), *size) / _centre_scale(other.P_mm(), *size)
    assert 0.8 < ratio < 1.25


def test_pieces_of_a_part_do_not_push_the_table_away(monkeypatch):
    truth = camest.camera_at(300.0, 640, 480)
    data = _regions_seen_by(truth, ["CUBE", "BAR", "BOLT"])
    pieces = _regions_seen_by(truth, ["CUBE"] * 6, scale=0.05)["regions"]
    for k, r in enumerate(pieces):
        r["id"] = 100 + k
    data["regions"] += pieces
    assert camest.estimate_camera(data).distance_mm == pytest.approx(300.0, rel=0.02)
    monkeypatch.setattr(camest, "PIECE_FRACTION", 0.0)
    assert camest.estimate_camera(data).distance_mm > 400.0


def test_no_part_of_a_known_size_gives_no_camera():
    data = {"image": {"width": 640, "height": 480},
            "regions": [{"id": 1, "label": "SHADOW", "center": [5, 5], "area": 100}]}
    assert camest.estimate_camera(data) is None


def _write(tmp_path, data, name="regions.json"):
    p = tmp_path / name
    p.write_text(json.dumps(data))
    return str(p)


def test_the_reader_estimates_a_camera_for_a_photograph_only(tmp_path, capsys):
    data = _regions_seen_by(camest.camera_at(350.0, 640, 480), ["CUBE", "BOLT"])
    for r in data["regions"]:
        side = float(np.sqrt(r["area"]))
        x, y = r["center"]
        r["polygon"] = [[x - side / 2, y - side / 2], [x + side / 2, y - side / 2],
                        [x + side / 2, y + side / 2], [x - side / 2, y + side / 2]]
        r["axis"] = [[x - side / 2, y], [x + side / 2, y]]
        r["features"], r["adjacent"] = {"width": side}, []
    path = _write(tmp_path, data)
    scene = read_scene(path)
    assert scene.data["camera"]["source"] == "estimated"
    assert scene.data["camera"]["distance_mm"] == pytest.approx(350.0, rel=0.02)
    assert np.allclose(scene.camera, scene.data["camera"]["P_mm"], atol=1e-5)
    scene = read_scene(path, camera=NO_CAMERA)          # --camera none
    assert scene.camera is None and "camera" not in scene.data
    flat = dict(data, source=None)                      # a flat drawing's regions: a top view
    scene = read_scene(_write(tmp_path, flat, "flat.json"))
    assert scene.camera is None and "camera" not in scene.data
    # the command says what it assumed, and result.json records it
    from ernest.cli import main
    capsys.readouterr()
    assert main(["analyze", path, "--kb", "baufix", "-o", str(tmp_path / "out")]) in (0, 1)
    assert "camera: estimated from the parts' sizes, 350 mm away" in capsys.readouterr().out
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["camera"]["source"] == "estimated" and len(result["camera"]["P_mm"]) == 3


@pytest.mark.skipif(not os.path.exists(photoseg.MODEL_PATH), reason="no model file")
def test_the_estimate_on_photo_01_against_its_truth():
    with open(os.path.join(EXAMPLES, "photo-01.photo-truth.json"), encoding="utf-8") as fh:
        truth = json.load(fh)
    scene = read_scene(os.path.join(EXAMPLES, "photo-01.png"))
    w, h = scene.data["image"]["width"], scene.data["image"]["height"]
    ratio = _centre_scale(scene.camera, w, h) / _centre_scale(truth["camera"]["P_mm"], w, h)
    assert 0.85 < ratio < 1.15
    # the two shaded slivers of the bar's edge (1.6 and 2.3 mm wide) are not parts
    slivers = [r for r in scene.data["regions"] if r["features"].get("sliver_of")]
    assert len(slivers) == 2 and all(r["label"] == "SHADOW" for r in slivers)


def test_a_sliver_needs_a_camera_and_a_ring_is_never_one():
    P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]       # 2 px per mm, from above
    ring = {"id": 1, "label": "RING", "center": [10, 10], "features": {"width": 4.0}}
    assert not photogeom.mark_sliver(ring, P) and ring["label"] == "RING"
    bolt = {"id": 2, "label": "BOLT", "center": [10, 10], "features": {"width": 4.0},
            "alternatives": [["BAR", 0.4]], "polygon": [[8, 0], [12, 0], [12, 20], [8, 20]],
            "axis": [[10, 0], [10, 20]], "area": 80, "adjacent": []}
    data = {"source": photogeom.PHOTO_SOURCE, "regions": [dict(bolt, features=dict(bolt["features"]))]}
    photogeom.complete(data)                                     # no camera: no sizes
    assert data["regions"][0]["label"] == "BOLT"
    photogeom.complete(data, P)
    assert data["regions"][0]["label"] == "SHADOW"


def test_doctests():
    for mod in (camest, photogeom, viewcam):
        res = doctest.testmod(mod)
        assert res.failed == 0 and res.attempted > 0, mod.__name__


# --------------------------------------------------------------------- pieces of one bar
P_TOP = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]        # 2 px per mm, from above


def _bar(i, x0, x1, y=50.0, w=32.0):
    return {"id": i, "label": "BAR", "color": "wood", "cluster": 0, "confidence": 0.9,
            "area": int((x1 - x0) * w), "center": [(x0 + x1) / 2, y],
            "axis": [[x0, y], [x1, y]],
            "polygon": [[x0, y - w / 2], [x1, y - w / 2], [x1, y + w / 2], [x0, y + w / 2]],
            "features": {"width": w}, "adjacent": [9]}


def _head(x0, x1, label="BOLT"):
    return {"id": 9, "label": label, "cluster": 0, "area": 1200, "center": [(x0 + x1) / 2, 50.0],
            "polygon": [[x0, 25], [x1, 25], [x1, 75], [x0, 75]], "adjacent": [1, 2]}


def _scene(*regions):
    return {"source": photogeom.PHOTO_SOURCE, "regions": list(regions),
            "clusters": [[r["id"] for r in regions]]}


def test_a_bar_cut_by_a_bolt_head_in_front_is_one_bar():
    data = _scene(_bar(1, 0, 110), _bar(2, 130, 250), _head(105, 135))   # 55 + 60 mm, 10 mm apart
    groups = photogeom.join_bar_pieces(data, P_TOP)
    assert [[r["id"] for r in g] for g in groups] == [[2, 1]]
    (bar,) = [r for r in data["regions"] if r["label"] == "BAR"]
    assert bar["features"]["joined"] == [2, 1] and bar["area"] == 110 * 32 + 120 * 32
    assert photogeom.bar_holes_mm(bar, P_TOP)[0] == 7            # 125 mm: seven holes
    assert data["regions"][-1]["adjacent"] == [2]                # the head touches the one bar


@pytest.mark.parametrize("regions, why", [
    ((_bar(1, 0, 110), _bar(2, 130, 250)), "table between them"),
    ((_bar(1, 0, 110), _bar(2, 130, 250), _head(105, 135, "CUBE")), "two bars may end at a cube"),
    ((_bar(1, 0, 170), _bar(2, 190, 320), _head(165, 195)), "longer than the longest bar"),
    ((_bar(1, 0, 200), _bar(2, 20, 180, y=80.0)), "a bar beside it"),
])
def test_pieces_that_are_not_one_bar(regions, why):
    data = _scene(*regions)
    assert photogeom.join_bar_pieces(data, P_TOP) == [], why
    assert len(data["regions"]) == len(regions)
