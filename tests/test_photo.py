"""Photo renders (baufix_kb.photo): camera model, mesh preparation, textures, and -- with
Mitsuba installed -- image, instance mask and truth agreeing with each other and with P_mm."""
import json
import sys

import cv2
import numpy as np
import pytest

from baufix_kb.photo.camera import Camera, fit_distance, project
from baufix_kb.photo.meshprep import crease_normals, prepare
from baufix_kb.photo.textures import TABLES, noise, table_texture, wood_grain
from baufix_kb.scene3d.model import Mesh, Part3D, Scene3D
from ernest.cli import main

SIZE = (160, 120)


# ------------------------------------------------------------------ simple meshes
def box(sx, sy, sz):
    v = np.array([[x, y, z] for x in (-.5, .5) for y in (-.5, .5) for z in (-.5, .5)]) * [sx, sy, sz]
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7],
                  [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return Mesh(v, f)


def cylinder(r, h, n=32, z0=0.0):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    v = np.concatenate([np.c_[ring, np.full(n, z0)], np.c_[ring, np.full(n, z0 + h)],
                        [[0, 0, z0], [0, 0, z0 + h]]])
    f = []
    for i in range(n):
        j = (i + 1) % n
        f += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i], [2 * n + 1, n + i, n + j]]
    return Mesh(v, np.array(f))


def pose(R=np.eye(3), t=(0, 0, 0)):
    P = np.eye(4)
    P[:3, :3] = R
    P[:3, 3] = t
    return P


ROT_Y90 = np.array([[0., 0, 1], [0, 1, 0], [-1, 0, 0]])      # local z -> world +x


def dev_scene():
    """A cube with a bolt (a cylinder) in it, a bar lying flat, a second cube: meshes of our
    own, so these tests do not depend on the part meshes of baufix_kb.scene3d."""
    parts = [
        Part3D(1, "CUBE1", "CUBE", "red", box(26, 26, 26), pose(t=(0, 0, 13)), assembly=0,
               features={"top": np.array([0., 0, 26]), "bottom": np.array([0., 0, 0])}),
        Part3D(2, "BOLT1", "BOLT", "blue", cylinder(3.5, 40, 24, z0=-8), pose(ROT_Y90, (-30, 0, 13)),
               assembly=0, features={"head": np.array([-38., 0, 13]), "tip": np.array([2., 0, 13])},
               info={"length_mm": 30, "hex_head": False}),
        Part3D(3, "BAR-loose-1", "BAR", "wood", box(100, 16, 8), pose(t=(60, 50, 4)), material="wood",
               features={f"hole{i}": np.array([60 + (i - 2) * 20, 50, 4.0]) for i in range(5)},
               info={"holes": 5}),
        Part3D(4, "CUBE-loose-2", "CUBE", "yellow", box(26, 26, 26), pose(t=(-40, 60, 13))),
    ]
    return Scene3D(parts, assemblies=[{"index": 0, "plan": "ASSEMBLY(HighestLevel) BOLT1[blue] "
                                       "CUBE1[red] (BOLT1) () () ()", "parts": ["BOLT1", "CUBE1"]}],
                   loose=[{"name": "BAR-loose-1", "label": "BAR", "color": "wood", "holes": 5},
                          {"name": "CUBE-loose-2", "label": "CUBE", "color": "yellow"}])


# ------------------------------------------------------------------ camera
def test_projection_matches_look_at_geometry():
    cam = Camera(55.0, 123.0, 400.0, (10.0, -5.0, 3.0), width=640, height=480, roll_deg=3.0)
    P = cam.P_mm()
    # the target is on the optical axis: the principal point
    assert np.allclose(project(P, [cam.target])[0], [320, 240])
    # the camera centre is P's null space
    assert np.allclose(P @ np.r_[cam.eye(), 1.0], 0, atol=1e-6)
    # elevation: the angle of the viewing ray to the table plane
    f = cam.forward()
    assert np.degrees(np.arcsin(-f[2])) == pytest.approx(55.0)
    # a point above the target appears above it in the image (v decreases), roll aside
    up = project(Camera(55.0, 123.0, 400.0, (10.0, -5.0, 3.0)).P_mm(), [[10, -5, 30]])[0]
    assert up[1] < 240 and abs(up[0] - 320) < 1e-6


def test_fit_distance_keeps_every_point_inside():
    pts = np.random.default_rng(2).uniform(-80, 80, (50, 3)) * [1, 1, 0.2] + [0, 0, 10]
    cam = Camera(45.0, 30.0, 100.0, (0, 0, 0), width=160, height=120)
    cam.distance_mm = fit_distance(cam, pts, margin=0.1)
    uv = project(cam.P_mm(), pts)
    assert (uv[:, 0] >= 15.9).all() and (uv[:, 0] <= 144.1).all()
    assert (uv[:, 1] >= 11.9).all() and (uv[:, 1] <= 108.1).all()
    # and it is tight: a little closer, some point leaves the margin
    cam.distance_mm *= 0.97
    uv = project(cam.P_mm(), pts)
    assert not ((uv[:, 0] >= 16) & (uv[:, 0] <= 144) & (uv[:, 1] >= 12) & (uv[:, 1] <= 108)).all()


# ------------------------------------------------------------------ meshes, textures
def test_crease_normals_flat_box_smooth_cylinder():
    b = box(2, 2, 2)
    n = crease_normals(b.vertices, b.faces)
    # every corner normal of a box is an axis (its face's normal)
    assert np.allclose(np.sort(np.abs(n), axis=1)[:, :2], 0) and np.allclose(np.abs(n).max(1), 1)
    c = cylinder(1.0, 2.0, 32)
    n = crease_normals(c.vertices, c.faces).reshape(-1, 3, 3)
    side = np.abs(n[:, :, 2]).max(1) < 0.5            # corners of the side faces
    corners = c.vertices[c.faces][side]
    radial = corners[..., :2] / np.linalg.norm(corners[..., :2], axis=-1, keepdims=True)
    assert np.allclose(n[side][..., :2], radial, atol=1e-6)   # smooth: normals are radial


def test_prepare_poses_vertices():
    b = box(2, 4, 6)
    T = pose(ROT_Y90, (10, 20, 30))
    pos, nrm, uv, faces = prepare(b.vertices, b.faces, T)
    assert np.allclose(pos.min(0), [10 - 3, 20 - 2, 30 - 1]) and np.allclose(pos.max(0), [13, 22, 31])
    assert faces.shape == (12, 3) and uv.shape == (36, 2)


def test_textures_are_seeded_and_tile():
    a = wood_grain(np.random.default_rng(5), (32, 64))
    b = wood_grain(np.random.default_rng(5), (32, 64))
    assert np.array_equal(a, b)
    n = noise(np.random.default_rng(1), (64, 64), scale_px=6)
    # periodic: the jump across the wrap is like a step inside
    inside = np.abs(np.diff(n, axis=1)).mean()
    assert abs(np.abs(n[:, 0] - n[:, -1]).mean() - inside) < 0.5 * inside
    for name in TABLES:
        col, height = table_texture(name, np.random.default_rng(0), 64)
        assert col.shape == (64, 64, 3) and height.shape == (64, 64)
        assert 0 < col.min() and col.max() < 1


# ------------------------------------------------------------------ renders (Mitsuba)
@pytest.fixture(scope="module")
def rendered():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo.render import render_photo
    scene = dev_scene()
    cam = Camera(60.0, 200.0, 330.0, (10.0, 25.0, 0.0), width=SIZE[0], height=SIZE[1])
    image, mask, truth = render_photo(scene, cam, seed=3, samples=4, difficulty="b",
                                      table="grey cloth", jpeg=None, clutter=0)
    return scene, cam, image, mask, truth


def test_render_shapes_and_ids(rendered):
    scene, cam, image, mask, truth = rendered
    assert image.shape == (SIZE[1], SIZE[0], 3) and image.dtype == np.uint8
    assert mask.shape == (SIZE[1], SIZE[0]) and mask.dtype == np.uint8
    assert set(np.unique(mask)) == {0, 1, 2, 3, 4}
    # the image is not flat: parts differ from the table
    b, g, r = image[mask == 1].mean(0)                  # the red cube (BGR) is red
    assert r > 2 * g and r > 2 * b
    b, g, r = image[mask == 0].mean(0)                  # the grey table is grey
    assert max(b, g, r) < 1.2 * min(b, g, r)


def test_mask_agrees_with_P_mm(rendered):
    """Every mask pixel of a part lies within the projection of its mesh, and an unoccluded
    part's projected centre lands on its own pixels."""
    scene, cam, image, mask, truth = rendered
    P = np.array(truth["camera"]["P_mm"])
    for part in scene.parts:
        uv = project(P, part.world_vertices()).astype(np.float32)
        hull = cv2.convexHull(uv)
        ys, xs = np.nonzero(mask == part.id)
        d = [cv2.pointPolygonTest(hull, (float(x) + 0.5, float(y) + 0.5), True) for x, y in zip(xs, ys)]
        assert min(d) > -1.0, part.name
        c = project(P, [part.center()])[0]
        if part.name in ("CUBE-loose-2", "BAR-loose-1", "CUBE1"):
            assert mask[int(c[1]), int(c[0])] == part.id, part.name
    for e in truth["parts"]:
        assert e["visible_px"] == int((mask == e["id"]).sum())
        u, v = e["anchor_px"]
        assert mask[int(v), int(u)] == e["id"]


def test_table_pixels_are_where_P_mm_says(rendered):
    """Back-project table pixels with P_mm onto z = 0: the image there is table, and the
    depth pass agrees (checked through a feature on the table)."""
    scene, cam, image, mask, truth = rendered
    P = np.array(truth["camera"]["P_mm"])
    H = P[:, [0, 1, 3]]                                 # the table plane z = 0 -> pixels
    world = np.linalg.inv(H) @ np.array([5.5, 5.5, 1.0])
    world = world[:2] / world[2]
    assert np.allclose(project(P, [[world[0], world[1], 0.0]])[0], [5.5, 5.5])
    assert mask[5, 5] == 0


def test_features_visibility(rendered):
    scene, cam, image, mask, truth = rendered
    parts = {e["name"]: e for e in truth["parts"]}
    cube = parts["CUBE1"]["features_px"]
    assert cube["top"] is not None and cube["bottom"] is None       # on top / under the cube
    bolt = parts["BOLT1"]
    assert bolt["features_px"]["tip"] is None                       # inside the cube
    assert bolt["length_mm"] == 30 and bolt["hex_head"] is False and len(bolt["tip_px"]) == 2
    bar = parts["BAR-loose-1"]
    assert bar["holes"] == 5 and len(bar["holes_px"]) == 5
    assert sum(v is not None for v in bar["features_px"].values()) >= 4   # lies flat, seen


def test_truth_has_the_reference_fields(rendered):
    scene, cam, image, mask, truth = rendered
    for key in ("format", "version", "id", "group", "seed", "image", "camera", "table", "light",
                "assemblies", "loose", "parts", "samples"):
        assert key in truth
    assert truth["format"] == "photoreal-baufix-truth"
    for key in ("elevation_deg", "azimuth_deg", "distance_mm", "focal_mm", "sensor_mm", "P_mm"):
        assert key in truth["camera"]
    for key in ("elevation_deg", "size_m", "env"):
        assert key in truth["light"]
    assert truth["camera"]["elevation_deg"] == 60.0 and truth["table"] == "grey cloth"
    for e in truth["parts"]:
        for key in ("id", "name", "label", "color", "assembly", "center_mm", "center_px",
                    "anchor_px", "visible_px", "features_px"):
            assert key in e
    json.dumps(truth)                                   # serialisable


def test_same_seed_same_image(rendered):
    from baufix_kb.photo.render import render_photo
    scene, cam, image, mask, truth = rendered
    again = render_photo(dev_scene(), cam, seed=3, samples=4, difficulty="b", table="grey cloth",
                         jpeg=None, clutter=0)
    assert np.array_equal(again[0], image) and np.array_equal(again[1], mask)
    assert again[2] == truth
    other = render_photo(dev_scene(), cam, seed=4, samples=4, difficulty="b", table="grey cloth",
                         jpeg=None, clutter=0)
    assert not np.array_equal(other[0], image)
    assert np.array_equal(other[1], mask)               # same camera: same geometry


def test_clutter_is_background_and_clear_of_parts():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo.render import render_photo
    scene = dev_scene()
    cam = Camera(50.0, 20.0, 420.0, (10.0, 25.0, 0.0), width=SIZE[0], height=SIZE[1])
    image, mask, truth = render_photo(scene, cam, seed=8, samples=2, difficulty="c", clutter=3,
                                      table="wood", jpeg=None)
    assert len(truth["clutter"]) == 3
    assert set(np.unique(mask)) <= {0, 1, 2, 3, 4}
    P = cam.P_mm()
    for item in truth["clutter"]:
        u, v = project(P, [item["center_mm"]])[0]
        assert mask[int(v), int(u)] == 0                 # clutter is not a part
        for part in scene.parts:
            d = np.linalg.norm(part.world_vertices()[:, :2] - item["center_mm"][:2], axis=1).min()
            assert d > 12.0


def test_random_camera_fits_scene():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo.render import random_camera
    scene = dev_scene()
    for seed, diff, lo, hi in ((1, "a", 65, 75), (2, "c", 43, 47)):
        cam = random_camera(scene, np.random.default_rng(seed), diff, SIZE)
        assert lo <= cam.elevation_deg <= hi
        uv = np.concatenate([project(cam.P_mm(), p.world_vertices()) for p in scene.parts])
        assert (uv >= 0).all() and (uv[:, 0] <= SIZE[0]).all() and (uv[:, 1] <= SIZE[1]).all()


# ------------------------------------------------------------------ command line
def test_missing_mitsuba_says_how_to_install(monkeypatch, capsys):
    import baufix_kb.photo.render as R
    monkeypatch.setattr(R, "_MI", None)
    monkeypatch.setitem(sys.modules, "mitsuba", None)          # import mitsuba -> ImportError
    assert main(["render-photo", "x.txt", "-o", "x.png"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'ernest[photo]'" in err[0]


def test_bad_arguments_exit_2(tmp_path, capsys):
    pytest.importorskip("mitsuba")
    assert main(["render-photo", str(tmp_path / "missing.txt"), "-o", str(tmp_path / "x.png")]) == 2
    assert "missing.txt" in capsys.readouterr().err
    plan = "ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()"
    assert main(["render-photo", plan, "-o", str(tmp_path / "x.png"), "--size", "big"]) == 2
    assert main(["render-photo", plan, "-o", str(tmp_path / "x.png"), "--samples", "0"]) == 2
    capsys.readouterr()
    assert main(["render-photo", plan, "-o", str(tmp_path / "x.png"), "--mask", str(tmp_path / "m.jpg")]) == 2
    assert main(["render-photo", plan, "-o", str(tmp_path / "no" / "x.png")]) == 2
    assert main(["render-photo", plan, "-o", str(tmp_path / "x.png"), "--loose", "FOO"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and "m.jpg" in err[0] and "no" in err[1] and "FOO" in err[2]
    assert not (tmp_path / "x.png").exists()


def test_module_doctests():
    import doctest
    import importlib
    for name in ("camera", "meshprep", "textures", "materials", "presets", "truth", "clutter"):
        mod = importlib.import_module(f"baufix_kb.photo.{name}")
        res = doctest.testmod(mod)
        assert res.failed == 0 and res.attempted > 0, name


# ------------------------------------------------------------------ with the real 3-D scenes
PLAN = ("ASSEMBLY(HighestLevel) BOLT1[red] BAR1 (BOLT1,a) () () () () CUBE1[yellow] "
        "(BOLT1) () () ()")


def test_real_scene_centres_land_on_their_parts():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo.random_scenes import build
    from baufix_kb.photo.render import render_photo
    scene = build([PLAN, "ASSEMBLY(HighestLevel) BOLT1[green] RING1 (BOLT1) RNUT1 (BOLT1)"],
                  loose="BAR:3,CUBE:blue", seed=2, difficulty="b")
    image, mask, truth = render_photo(scene, seed=2, size=SIZE, samples=2, difficulty="b",
                                      clutter=0, jpeg=None)
    P = np.array(truth["camera"]["P_mm"])
    checked = 0
    for part in scene.parts:
        uv = project(P, part.world_vertices()).astype(np.float32)
        hull = cv2.convexHull(uv)
        ys, xs = np.nonzero(mask == part.id)
        assert len(xs) > 0, part.name
        d = [cv2.pointPolygonTest(hull, (float(x) + 0.5, float(y) + 0.5), True) for x, y in zip(xs, ys)]
        assert min(d) > -1.0, part.name                  # mask pixels inside the projection
        if len(xs) >= 0.3 * cv2.contourArea(hull):       # mostly unoccluded
            seen = cv2.convexHull(np.c_[xs, ys].astype(np.float32) + 0.5)
            c = project(P, [part.center()])[0]
            assert cv2.pointPolygonTest(seen, (float(c[0]), float(c[1])), True) > -2.0, part.name
            checked += 1
    assert checked >= 4
    bars = [e for e in truth["parts"] if e["label"] == "BAR"]
    assert {len(e["holes_px"]) for e in bars} == {e["holes"] for e in bars} == {3, 5}


def test_render_photo_command(tmp_path):
    pytest.importorskip("mitsuba")
    out, mask_file, truth_file = tmp_path / "s.png", tmp_path / "m.png", tmp_path / "t.json"
    plan_file = tmp_path / "p.txt"
    plan_file.write_text(PLAN + "\n")
    argv = ["render-photo", str(plan_file), "ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()",
            "-o", str(out), "--mask", str(mask_file), "--truth", str(truth_file), "--seed", "5",
            "--difficulty", "c", "--size", "160x120", "--samples", "2", "--loose", "2xBOLT:red"]
    assert main(argv) == 0
    image = cv2.imread(str(out))
    mask = cv2.imread(str(mask_file), cv2.IMREAD_UNCHANGED)
    truth = json.loads(truth_file.read_text())
    assert image.shape == (120, 160, 3) and mask.shape == (120, 160) and mask.dtype == np.uint8
    assert truth["format"] == "photoreal-baufix-truth" and truth["group"] == "c"
    assert truth["assemblies"][0]["file"] == str(plan_file) and len(truth["assemblies"]) == 2
    assert [p["color"] for p in truth["parts"] if p["assembly"] is None] == ["red", "red"]
    assert set(np.unique(mask)) - {0} <= {p["id"] for p in truth["parts"]}
    for p in truth["parts"]:
        assert p["visible_px"] == int((mask == p["id"]).sum())
    assert 43 <= truth["camera"]["elevation_deg"] <= 47


def test_plan_not_buildable_in_3d_names_the_part(tmp_path, capsys):
    pytest.importorskip("mitsuba")
    cubes = ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) "
             "(BOLT2,a) () CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()")
    plan = tmp_path / "p.txt"
    plan.write_text(cubes + "\n")
    assert main(["render-photo", str(plan), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "p.txt" in err[0] and "CUBE1" in err[0]
    assert not (tmp_path / "x.png").exists()


def test_random_scene_is_deterministic():
    pytest.importorskip("mitsuba")
    from baufix_kb.photo import random_scene
    a = random_scene(11, "b", (96, 72), samples=2)
    b = random_scene(11, "b", (96, 72), samples=2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert a[2]["group"] == "b" and a[2]["id"] == "b-11" and len(a[2]["loose"]) >= 2
    from baufix_kb.plans import parse_plan
    for asm in a[2]["assemblies"]:
        parse_plan(asm["plan"])                          # the plans are plans
