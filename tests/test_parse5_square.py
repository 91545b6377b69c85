"""In a top view a bolt crosses its bars at right angles and enters its cubes square to a
face: a part lying on the line at another angle is not on the bolt.

Before, any bar or cube whose reference point lay on a bolt's line was taken, and the
search preferred to explain a part lying there by chance (a loose cube touching an
assembly's rhomb-nut, a bar of a neighbouring assembly): 10 of the 23 failing clusters of
corrected input on the tuning seeds 600000-600099 of ``ernest evaluate``."""
import math

import pytest

from baufix_kb import geometry as geo
from baufix_kb import parsing
from flat_scenes import corrected_success
from baufix_kb.clusters import view_of
from baufix_kb.detect import detect, summarize
from ernest import load_kb


@pytest.fixture(scope="module")
def kb():
    return load_kb("baufix")


def box(cx, cy, w, h, deg=0.0):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    pts = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
    return [[cx + c * x - s * y, cy + s * x + c * y] for x, y in pts]


def reg(rid, label, color, cx, cy, w, h, axis=None, deg=0.0, **features):
    axis = axis or ([[cx - w / 2, cy], [cx + w / 2, cy]] if w >= h else [[cx, cy - h / 2], [cx, cy + h / 2]])
    return {"id": rid, "label": label, "color": color, "confidence": 1.0, "alternatives": [],
            "polygon": box(cx, cy, w, h, deg), "center": [cx, cy], "area": w * h, "axis": axis,
            "features": {"width": min(w, h), "length": max(w, h), **features}}


def assembly_and(fourth) -> dict:
    """A bolt through a bar into a rhomb-nut lying across it, and region 4 touching the nut."""
    bolt = reg(1, "BOLT", "red", 30, 100, 30, 14, axis=[[15, 100], [45, 100]], head=[15, 100])
    bar = reg(2, "BAR", "wood", 55, 100, 12, 60, axis=[[55, 70], [55, 130]], bar_holes=3,
              hole_positions=[[55, 80], [55, 100], [55, 120]])
    nut = reg(3, "RNUT", "orange", 66, 100, 10, 22)
    return {"image": {"width": 640, "height": 480}, "regions": [bolt, bar, nut, fourth],
            "clusters": [[1, 2, 3, 4]], "adjacency": [[1, 2], [2, 3], [3, 4]]}


def scene(cube_deg, source=None):
    """:func:`assembly_and` a loose cube turned ``cube_deg``, its centre on the bolt's line."""
    data = assembly_and(reg(4, "CUBE", "yellow", 85, 100, 26, 26, deg=cube_deg))
    if source:
        data["source"] = source
    return data


def assembled(kb, data):
    c = summarize(data, detect(kb, data))["clusters"][0]
    return [sorted(a["regions"]) for a in c["assemblies"]]


def test_a_cube_turned_on_the_line_is_not_the_bolts(kb, monkeypatch):
    assert assembled(kb, scene(30)) == [[1, 2, 3]]
    assert assembled(kb, scene(0)) == [[1, 2, 3, 4]]          # square to the bolt: taken
    assert assembled(kb, scene(10)) == [[1, 2, 3, 4]]         # within the tolerance
    monkeypatch.setattr(parsing, "SQUARE_TOLERANCE_DEG", {"BAR": 90.0, "CUBE": 45.0})
    assert assembled(kb, scene(30)) == [[1, 2, 3, 4]]         # any angle (before)


def test_oblique_views_keep_every_part_on_the_line(kb):
    """In a camera image angles are not the parts' angles: nothing changes there."""
    for source in ("photo truth", "photo segmenter"):
        assert view_of(scene(30, source)) == "oblique"
        assert assembled(kb, scene(30, source)) == [[1, 2, 3, 4]]


class _Ctx:
    def __init__(self, view):
        self.meta = {"view": view}


@pytest.mark.parametrize("axis_deg, expected", [(90, 0.0), (60, 30.0), (120, 30.0), (0, 90.0)])
def test_off_square_of_a_bar(axis_deg, expected):
    line = geo.Line((0.0, 0.0), (1.0, 0.0))
    c, s = math.cos(math.radians(axis_deg)), math.sin(math.radians(axis_deg))
    bar = {"label": "BAR", "axis": [[50 - 30 * c, -30 * s], [50 + 30 * c, 30 * s]]}
    assert parsing.off_square(_Ctx("top"), bar, line) == pytest.approx(expected, abs=1e-6)
    assert parsing.off_square(_Ctx("oblique"), bar, line) is None


#: (seed, preset, cluster) of tuning scenes whose corrected input failed this way: a loose
#: bar taken on a bolt (600055), a loose cube after a rhomb-nut (600018), a bar of the
#: neighbouring assembly (600062)
SCENES = [(600055, "very-hard", 6), (600018, "hard", 1), (600062, "hard", 1)]


@pytest.mark.parametrize("seed, preset, cluster", SCENES)
def test_rendered_clusters_without_parts_lying_there_by_chance(seed, preset, cluster, monkeypatch):
    assert corrected_success(seed, preset, cluster)
    monkeypatch.setattr(parsing, "SQUARE_TOLERANCE_DEG", {"BAR": 90.0, "CUBE": 45.0})
    assert not corrected_success(seed, preset, cluster)          # any angle (before)


def rnut_scene(deg):
    """:func:`assembly_and` a second rhomb-nut turned ``deg`` from across, its centre on the
    bolt's line."""
    c, s = math.cos(math.radians(90 + deg)), math.sin(math.radians(90 + deg))
    return assembly_and(reg(4, "RNUT", "orange", 80, 100, 10, 22,
                            axis=[[80 - 11 * c, 100 - 11 * s], [80 + 11 * c, 100 + 11 * s]]))


def test_a_rhomb_nut_not_across_the_bolt_is_not_on_it(kb, monkeypatch):
    assert assembled(kb, rnut_scene(60)) == [[1, 2, 3]]
    assert assembled(kb, rnut_scene(0)) == [[1, 2, 3, 4]]       # across: the bolt passes the first
    monkeypatch.setattr(parsing, "SQUARE_TOLERANCE_DEG", dict(parsing.SQUARE_TOLERANCE_DEG, RNUT=90.0))
    assert assembled(kb, rnut_scene(60)) == [[1, 2, 3, 4]]      # any angle (before)


def shaft_scene(x):
    """A bolt 40 by 20 (not long enough to count as loose) and a rhomb-nut across its line
    at ``x``, touching it."""
    bolt = reg(1, "BOLT", "red", 30, 100, 40, 20, axis=[[10, 100], [50, 100]], head=[10, 100])
    nut = reg(2, "RNUT", "orange", x, 104, 10, 22)
    return {"image": {"width": 640, "height": 480}, "regions": [bolt, nut],
            "clusters": [[1, 2]], "adjacency": [[1, 2]]}


def test_a_part_beside_the_visible_shaft_is_not_on_the_bolt(kb, monkeypatch):
    assert assembled(kb, shaft_scene(30)) == []
    assert assembled(kb, shaft_scene(55)) == [[1, 2]]          # beyond the neck
    monkeypatch.setattr(parsing, "SHAFT_OVERLAP", 1e9)
    assert assembled(kb, shaft_scene(30)) == [[1, 2]]          # anywhere on the line (before)


def test_rendered_loose_bolt_beside_a_loose_rhomb_nut(monkeypatch):
    """Tuning scene 600027: a loose bolt, its shaft partly under a loose rhomb-nut lying
    beside it, is not an assembly."""
    assert corrected_success(600027, "very-hard", 0)
    monkeypatch.setattr(parsing, "SHAFT_OVERLAP", 1e9)
    assert not corrected_success(600027, "very-hard", 0)
