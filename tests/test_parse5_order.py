"""The order of the objects on a bolt when the search finds them from the nut outwards.

The linear strategy of 3.2.1 (and the discourse one, where a start at a bolt fails) may
begin an ASSEMBLY at its nut and collect its misc parts from the nut towards the bolt's
head; the bolt comes last. Those MISC-PARTs are then bound far side first, and the chain of
the bolt, its mating features and its plan used to come out reversed (a bar and a ring
swapped on a bolt: 3 of the 23 failing clusters of corrected input on the tuning seeds
600000-600099 of ``ernest evaluate``)."""
from types import SimpleNamespace

import pytest

from baufix_kb import parsing
from flat_scenes import corrected_success
from baufix_kb import geometry as geo
from ernest.instances import Instance, Primitive


def _ctx(positions):
    """A horizontal bolt with its head at x = 0 and objects centred on its line at x."""
    regions = {"b": {"id": "b", "label": "BOLT", "center": [20, 0], "axis": [[0, 0], [40, 0]],
                     "area": 400, "features": {"head": [0, 0], "width": 10}}}
    for pid, (kind, x, area) in positions.items():
        r = {"id": pid, "label": kind, "center": [x, 0], "area": area}
        if kind == "BAR":
            r.update(axis=[[x, -40], [x, 40]], features={"bar_holes": 3})
        regions[pid] = r
    prims = {pid: Primitive(pid, r["label"], r) for pid, r in regions.items()}
    return SimpleNamespace(primitives=prims), geo.bolt_line(regions["b"])


def _misc(ctx, pid):
    p = ctx.primitives[pid]
    return Instance("MISC-PART", parts=((p.concept, Instance.of_primitive(p)),))


@pytest.mark.parametrize("found, expected", [
    (["bar", "ring"], [0, 1]),                  # from the bolt: nearest the head first
    (["ring", "bar"], [1, 0]),                  # from the nut: read the other way round
    (["socket", "ring", "bar"], [2, 1, 0]),
])
def test_misc_parts_come_in_their_order_on_the_bolt(found, expected):
    ctx, line = _ctx({"bar": ("BAR", 30, 40 * 80), "ring": ("RING", 52, 400),
                      "socket": ("SOCKET", 80, 500)})
    assert parsing.misc_order(ctx, [_misc(ctx, p) for p in found], line) == expected


def test_a_tie_the_forward_search_tried_keeps_its_order():
    """Two objects about as far along (the forward search tries both orders) stay as found."""
    ctx, line = _ctx({"ring": ("RING", 33, 400), "bar": ("BAR", 30, 40 * 80)})
    miscs = [_misc(ctx, p) for p in ("ring", "bar")]
    assert parsing.misc_order(ctx, miscs, line) == [0, 1]


#: (seed, preset, cluster) of tuning scenes whose corrected input failed this way
SCENES = [(600006, "hard", 0), (600086, "hard", 1), (600071, "very-hard", 1)]


@pytest.mark.parametrize("seed, preset, cluster", SCENES)
def test_rendered_clusters_found_from_the_nut_are_right(seed, preset, cluster, monkeypatch):
    assert corrected_success(seed, preset, cluster)
    monkeypatch.setattr(parsing, "misc_order", lambda ctx, miscs, line: list(range(len(miscs))))
    assert not corrected_success(seed, preset, cluster)         # as the order was found (before)
