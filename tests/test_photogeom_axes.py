"""Bolt axes on photographs (photogeom): a bolt that touches a cube enters it, whatever bar
it also touches in the image."""
from baufix_kb import photogeom

P = [[2.0, 0, 0, 0], [0, 2.0, 0, 0], [0, 0, 0, 1.0]]        # 2 px per mm, from above


def _box(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _scene():
    """A bolt head lying against a bar, its axis along the bar, into the cube beside it (a
    bolt of a cube points at the cube's centre in any view; square to the bar it would be
    only if it went through the bar)."""
    bolt = {"id": 1, "label": "BOLT", "color": "red", "center": [45.0, 30.0],
            "polygon": _box(40, 22, 50, 38), "axis": [[45, 22], [45, 38]], "area": 160,
            "features": {"color_confidence": 0.9}, "adjacent": [2, 3]}
    bar = {"id": 2, "label": "BAR", "color": "wood", "center": [50.0, 43.0],
           "polygon": _box(0, 39, 100, 47), "axis": [[0, 43], [100, 43]], "area": 800,
           "features": {"color_confidence": 0.9}, "adjacent": [1, 3]}
    cube = {"id": 3, "label": "CUBE", "color": "yellow", "center": [65.0, 30.0],
            "polygon": _box(51, 16, 79, 38), "axis": [[51, 30], [79, 30]], "area": 616,
            "features": {"color_confidence": 0.9}, "adjacent": [1, 2]}
    return {"regions": [bolt, bar, cube]}


def test_a_bolt_touching_a_cube_and_a_bar_points_at_the_cube():
    data = photogeom.complete(_scene(), P)
    f = data["regions"][0]["features"]
    assert f["tip"][0] > f["head"][0] + 2                      # towards the cube ...
    assert abs(f["tip"][1] - f["head"][1]) < 1                 # ... not across the bar
    assert f["free_shaft"] is False


def test_without_the_cube_the_bolt_goes_across_the_bar():
    data = _scene()
    data["regions"] = data["regions"][:2]
    data["regions"][0]["adjacent"] = [2]
    photogeom.complete(data, P)
    f = data["regions"][0]["features"]
    assert f["tip"][1] > f["head"][1] + 2 and abs(f["tip"][0] - f["head"][0]) < 1


def _beside_scene():
    """A bolt head above a bar (on edge, along the image's x), a cube beside the head that
    it only touches, and a cube below the bar on the bolt's true line: the bolt goes
    through the bar into the lower cube, which one view does not say (the cube it touches
    comes first among its candidate axes)."""
    bolt = {"id": 1, "label": "BOLT", "color": "red", "center": [50.0, 34.0],
            "polygon": _box(44, 30, 56, 38), "axis": [[44, 34], [56, 34]], "area": 96,
            "features": {}, "adjacent": [2, 3]}
    bar = {"id": 2, "label": "BAR", "color": "wood", "center": [50.0, 43.0],
           "polygon": _box(0, 39, 100, 47), "axis": [[0, 43], [100, 43]], "area": 800,
           "features": {}, "adjacent": [1, 3, 4]}
    beside = {"id": 3, "label": "CUBE", "color": "yellow", "center": [70.0, 25.0],
              "polygon": _box(57, 12, 83, 38), "axis": [[57, 25], [83, 25]], "area": 676,
              "features": {}, "adjacent": [1, 2]}
    below = {"id": 4, "label": "CUBE", "color": "green", "center": [50.0, 61.0],
             "polygon": _box(37, 48, 63, 74), "axis": [[37, 61], [63, 61]], "area": 676,
             "features": {}, "adjacent": [2]}
    return {"regions": [bolt, bar, beside, below]}


def test_the_analysis_chooses_the_axis_that_explains_the_cluster():
    from baufix_kb.detect import detect, summarize
    from ernest import load_kb
    kb = load_kb("baufix")
    data = photogeom.complete(_beside_scene(), P, refine=False)
    f = data["regions"][0]["features"]
    assert f["tip"][0] > f["head"][0] + 2                      # the default: the cube it touches
    assert [a[0] for a in f["axes"]][:2] == ["cube 3", "bar 2"]
    data = photogeom.complete(_beside_scene(), P)              # with a camera: chosen
    f = data["regions"][0]["features"]
    assert "axes" not in f
    assert f["tip"][1] > f["head"][1] + 2 and abs(f["tip"][0] - f["head"][0]) < 1
    below = data["regions"][3]["features"]["hole_positions"]
    assert min(p[1] for p in below) < 61 - 5 < 61 + 5 < max(p[1] for p in below)   # turned with it
    plans = [a["plan"] for c in summarize(data, detect(kb, data))["clusters"] for a in c["assemblies"]]
    assert any("BAR1" in p and "CUBE1[green]" in p for p in plans), plans


def _head_region(P, axis):
    """A bolt region: the silhouette of a head (Ø18 × 8 mm) 13 mm above the table."""
    import math

    import cv2
    import numpy as np

    from baufix_kb import viewcam
    a = np.asarray(axis, float)
    u = np.cross(a, [0, 0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    rim = [np.array([0, 0, 13.0]) + 9 * (math.cos(t) * u + math.sin(t) * v) + h * a
           for t in np.linspace(0, 2 * math.pi, 36, endpoint=False) for h in (-4, 4)]
    hull = cv2.convexHull(viewcam.project(P, rim).astype(np.float32)).reshape(-1, 2)
    c = hull.mean(axis=0)
    return {"id": 1, "label": "BOLT", "center": c.tolist(), "polygon": hull.round(1).tolist(),
            "axis": [(c - [5, 0]).tolist(), (c + [5, 0]).tolist()], "area": 200}


def test_an_upright_head_seen_from_above_may_stand_upright_a_lying_one_not():
    from baufix_kb.photo.camera import Camera
    P = Camera(elevation_deg=70.0, azimuth_deg=30.0, distance_mm=300.0, width=320, height=240).P_mm()
    up = photogeom.upright_cost(_head_region(P, [0, 0, 1]), P)
    lying = photogeom.upright_cost(_head_region(P, [1, 0, 0]), P)
    assert up is not None and lying is not None
    assert up <= photogeom.UPRIGHT_COST < lying
