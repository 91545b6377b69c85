"""Random planar baufix assemblies (issue 6, evaluation): feasible, laid out, rendered."""
import pytest

from baufix_kb.planar import (AXIAL_EXTENT_MM, BOLT_CAPACITY_MM, load_of, planar_plans,
                              random_planar_plan)
from baufix_kb.plans import check_feasibility, parse_plan
from baufix_kb.vision import render_scene
from ernest import load_kb
from ernest.errors import UsageError


@pytest.mark.parametrize("n", range(1, 10))
@pytest.mark.parametrize("seed", [0, 1])
def test_plan_is_feasible_renders_and_has_n_bolts(n, seed):
    text = random_planar_plan(n, seed)
    plan = parse_plan(text)
    assert check_feasibility(plan) == []
    assert len(plan.bolts()) == n
    image, truth = render_scene([text], seed=seed, difficulty="easy", loose=0)
    assert image.shape == (480, 640, 3)
    assert len(truth["parts"]) == len(plan.objects())
    # the whole assembly is inside the image: every feature point (heads, holes, centres)
    for p in truth["parts"]:
        for key, v in p["features"].items():
            for x, y in ([] if key == "direction" else v if isinstance(v[0], list) else [v]):
                assert 0 <= x < 640 and 0 <= y < 480, (p["name"], x, y)


def test_deterministic_for_a_seed():
    assert random_planar_plan(6, 11) == random_planar_plan(6, 11)
    assert planar_plans(3, 4, seed=2) == planar_plans(3, 4, seed=2)
    assert len(set(planar_plans(3, 6, seed=2))) > 1


def test_extents_agree_with_the_knowledge_base():
    data = load_kb("baufix").data
    kb_extent = {k: float(v) for k, v in data["axial_extent_mm"].items()}
    assert kb_extent == AXIAL_EXTENT_MM
    assert float(data["bolt_capacity_mm"]["green"]) == BOLT_CAPACITY_MM["green"]


def test_variety_and_bolt_loads():
    plans = [parse_plan(t) for n in (3, 4, 5, 6) for t in planar_plans(n, 5, seed=7)]
    kinds = {o.kind for p in plans for o in p.objects()}
    assert kinds == {"BOLT", "BAR", "CUBE", "RNUT", "RING", "FELLY", "SOCKET"}
    assert {o.holes for p in plans for o in p.objects() if o.kind == "BAR"} == {3, 5, 7}
    multi_bar = multi_cube_90 = multi_cube_180 = 0
    functions = set()
    for p in plans:
        functions |= {a.function for a in p.root.assemblies()}
        for o in p.objects():
            used = [j for j, s in enumerate(o.slots) if s.bolt]
            if o.kind == "BAR" and len(used) >= 2:
                multi_bar += 1
            if o.kind == "CUBE" and len(used) >= 2:
                gaps = {(b - a) % 2 for a in used for b in used if a < b}
                multi_cube_90 += 1 in gaps
                multi_cube_180 += 0 in gaps
        for b, chain in p.chains().items():
            if p.object(b).color == "green":
                assert load_of(o.kind for o, _ in chain) <= BOLT_CAPACITY_MM["green"]
    assert multi_bar and multi_cube_90 and multi_cube_180
    assert functions == {"HighestLevel", "ComplexBolt", "ComplexMisc", "ComplexNut"}


@pytest.mark.parametrize("n", [0, 13, "3"])
def test_bad_bolt_count(n):
    with pytest.raises(UsageError):
        random_planar_plan(n, 0)
