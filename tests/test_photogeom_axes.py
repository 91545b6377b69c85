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
