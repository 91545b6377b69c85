"""The renderer: layout from plans (thesis 3.3.1, 4.2.2), appearance, ground truth."""
import glob
import json
import os

import numpy as np
import pytest

from baufix_kb.plans import parse_plan
from baufix_kb.vision import parts as P
from baufix_kb.vision.layout import (AssemblySpec, ChainLink, LayoutError, PartSpec,
                                     layout_assembly)
from baufix_kb.vision.plan_adapter import spec_from_file, spec_from_text
from baufix_kb.vision.render import parse_loose, render_scene
from ernest.cli import main
from ernest.errors import UsageError

PLANS = os.path.join(os.path.dirname(__file__), "..", "examples", "baufix", "plans")
FIG_3_18 = ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 BAR1 (BOLT1,a) () () "
            "CUBE1 (BOLT1) () (BOLT2) ()")
FIG_4_4 = ("ASSEMBLY(HighestLevel) BOLT3 ASSEMBLY(ComplexNut) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 "
           "BAR1 () (BOLT1,a) () (BOLT2,a) () CUBE2 (BOLT1) () () () CUBE1 (BOLT2) () (BOLT3) ()")


def _placed(text):
    return {p.name: p for p in layout_assembly(spec_from_text(text))}


def _dist_to_axis(point, bolt):
    d = bolt.e2
    v = np.asarray(point) - bolt.origin
    return abs(v[0] * d[1] - v[1] * d[0])


def test_fig_3_18_opposite_cube_holes_give_antiparallel_bolts():
    pl = _placed(FIG_3_18)
    b1, b2 = pl["BOLT1"], pl["BOLT2"]
    assert np.dot(b1.e2, b2.e2) == pytest.approx(-1.0)
    # BOLT1 runs through the first hole of the bar and both bolts meet in the cube's centre line
    hole = pl["BAR1"].features()["holes"][0]
    assert _dist_to_axis(hole, b1) == pytest.approx(0.0, abs=1e-9)
    assert _dist_to_axis(pl["CUBE1"].origin, b1) == pytest.approx(0.0, abs=1e-9)
    assert _dist_to_axis(pl["CUBE1"].origin, b2) == pytest.approx(0.0, abs=1e-9)
    # chain order along the axis: head, bar, cube
    t = lambda p: float(np.dot(np.asarray(p) - b1.origin, b1.e2))
    assert 0 < t(hole) < t(pl["CUBE1"].origin)


def test_fig_4_4_same_side_bolts_parallel_two_pitches_apart():
    pl = _placed(FIG_4_4)
    b1, b2, b3 = pl["BOLT1"], pl["BOLT2"], pl["BOLT3"]
    assert np.dot(b1.e2, b2.e2) == pytest.approx(1.0)          # 0 degrees (same flag)
    assert np.dot(b2.e2, b3.e2) == pytest.approx(-1.0)         # 180 degrees (facing)
    assert _dist_to_axis(b2.origin, b1) == pytest.approx(2 * P.BAR_PITCH)
    holes = pl["BAR1"].features()["holes"]
    assert _dist_to_axis(holes[1], b1) == pytest.approx(0.0, abs=1e-9)
    assert _dist_to_axis(holes[3], b2) == pytest.approx(0.0, abs=1e-9)
    # the bar is perpendicular to its bolts
    a0, a1 = map(np.asarray, pl["BAR1"].features()["axis"])
    assert np.dot(a1 - a0, b1.e2) == pytest.approx(0.0, abs=1e-9)


def test_fig_3_14_neighbouring_cube_holes_give_perpendicular_bolts():
    pl = layout_assembly(spec_from_file(os.path.join(PLANS, "fig3-14-structure-1.txt")))
    pl = {p.name: p for p in pl}
    assert np.dot(pl["BOLT1"].e2, pl["BOLT2"].e2) == pytest.approx(0.0, abs=1e-9)
    assert pl["BOLT1"].colour == "blue" and pl["CUBE1"].colour == "yellow"


def test_side_b_bolts_are_antiparallel():
    pl = _placed("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) () () () "
                 "(BOLT2,b) CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()")
    assert np.dot(pl["BOLT1"].e2, pl["BOLT2"].e2) == pytest.approx(-1.0)


def test_every_example_plan_lays_out():
    files = sorted(glob.glob(os.path.join(PLANS, "*.txt")))
    assert len(files) >= 5
    for f in files:
        placed = layout_assembly(spec_from_file(f))
        assert {p.kind for p in placed} >= {"BOLT"}


def test_shared_bars_fig_b6_are_parallel_and_consistent():
    pl = layout_assembly(spec_from_file(os.path.join(PLANS, "figB-6.txt")))
    pl = {p.name: p for p in pl}
    assert np.dot(pl["BOLT1"].e2, pl["BOLT2"].e2) == pytest.approx(1.0)
    a = pl["BAR1"].features()["axis"]
    b = pl["BAR2"].features()["axis"]
    u, v = np.subtract(a[1], a[0]), np.subtract(b[1], b[0])
    assert u[0] * v[1] - u[1] * v[0] == pytest.approx(0.0, abs=1e-6)


def test_contradicting_plan_is_refused_with_reason():
    # two parallel bolts through one bar cannot end in neighbouring holes of one cube
    spec = AssemblySpec(
        {"BOLT1": PartSpec("BOLT1", "BOLT"), "BOLT2": PartSpec("BOLT2", "BOLT"),
         "BAR1": PartSpec("BAR1", "BAR", holes=3), "CUBE1": PartSpec("CUBE1", "CUBE")},
        {"BOLT1": [ChainLink("BAR1", 0, "a"), ChainLink("CUBE1", 0)],
         "BOLT2": [ChainLink("BAR1", 2, "a"), ChainLink("CUBE1", 1)]})
    with pytest.raises(LayoutError, match="cannot be laid out in the plane"):
        layout_assembly(spec)


def test_overlapping_parts_are_refused():
    text = ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) (BOLT2,a) () "
            "CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()")
    with pytest.raises(LayoutError, match="CUBE1 and CUBE2 would overlap"):
        layout_assembly(spec_from_text(text))


def test_bolt_lengths_carry_their_chain():
    pl = _placed(FIG_4_4)
    for name in ("BOLT1", "BOLT2"):
        shaft = pl[name].shape.features["tip"][1]
        assert shaft in P.BOLT_LENGTHS
        assert shaft >= P.BOLT_NECK + P.BAR_WIDTH + P.CUBE_ENGAGEMENT


def test_render_is_deterministic_and_seed_dependent():
    a, ta = render_scene([FIG_4_4], seed=7, size=(320, 240), difficulty="medium")
    b, tb = render_scene([FIG_4_4], seed=7, size=(320, 240), difficulty="medium")
    c, _ = render_scene([FIG_4_4], seed=8, size=(320, 240), difficulty="medium")
    assert np.array_equal(a, b) and json.dumps(ta) == json.dumps(tb)
    assert not np.array_equal(a, c)


def test_truth_is_consistent_with_the_drawing():
    img, truth = render_scene([FIG_4_4], seed=3, size=(640, 480), difficulty="hard")
    assert truth["image"] == {"width": 640, "height": 480}
    labels = sorted(p["label"] for p in truth["parts"] if p["assembly"] == 0)
    assert labels == ["BAR", "BOLT", "BOLT", "BOLT", "CUBE", "CUBE"]
    asm = truth["assemblies"][0]
    assert parse_plan(asm["plan"]) == parse_plan(FIG_4_4)
    assert sorted(asm["parts"]) == sorted(p["id"] for p in truth["parts"] if p["assembly"] == 0)
    total = 0
    for p in truth["parts"]:
        assert 0.0 <= p["visible_fraction"] <= 1.0
        assert p["visible_area"] <= p["own_area"] <= p["full_area"]
        total += p["visible_area"]
        for x, y in p["polygon"]:
            assert 0 <= x < 640 and 0 <= y < 480
        if p["label"] == "BAR":
            assert len(p["features"]["holes"]) == p["holes"]
            h = np.asarray(p["features"]["holes"])
            gaps = np.linalg.norm(np.diff(h, axis=0), axis=1)
            assert np.allclose(gaps, gaps[0], atol=0.05)              # equally spaced on the axis
        if p["label"] == "BOLT" and p["assembly"] is not None:
            # the visible part of an assembled bolt is its head: truth's pixel colour there
            x, y = map(int, p["features"]["head"])
            assert img[y, x].astype(int).tolist() != [0, 0, 0]
    assert total <= 640 * 480
    # drawn colours: the pixel at a fully visible cube's centre ring is the cube's colour
    for p in truth["parts"]:
        if p["label"] == "CUBE" and p["visible_fraction"] == 1.0:
            c = np.mean(np.asarray(p["features"]["holes"]), axis=0)
            q = (np.asarray(p["features"]["holes"][0]) + c) / 2
            b, g, r = img[int(q[1]), int(q[0])].astype(int)
            want = P.PALETTE[p["color"]]
            assert np.argmax([b, g, r]) == int(np.argmax(want))


def test_difficulty_raises_parts_and_noise():
    def stats(d):
        n, noise = [], []
        for seed in range(3):
            img, t = render_scene([FIG_3_18], seed=seed, size=(320, 240), difficulty=d)
            n.append(len(t["parts"]))
            g = img[:, :, 1].astype(float)
            noise.append(np.median(np.abs(g[:, 1:] - g[:, :-1])))
        return np.mean(n), np.mean(noise)
    e, vh = stats("easy"), stats("very-hard")
    assert vh[0] > e[0] and vh[1] > e[1]


def test_parse_loose():
    items = parse_loose("2xBOLT:blue, BAR:7, CUBE:yellow, RNUT")
    assert [(i.kind, i.colour, i.holes) for i in items] == [
        ("BOLT", "blue", None), ("BOLT", "blue", None), ("BAR", None, 7),
        ("CUBE", "yellow", None), ("RNUT", None, None)]
    assert parse_loose("3") == [None, None, None]
    for bad in ("SCREW", "CUBE:purple", "BAR:4", "BOLT:"):
        with pytest.raises(UsageError):
            parse_loose(bad)


def test_loose_parts_in_truth():
    _, t = render_scene([], seed=1, size=(320, 240), loose="BOLT:green,FELLY,SOCKET,RING")
    assert [(p["label"], p["color"], p["assembly"]) for p in sorted(t["parts"], key=lambda p: p["name"])] == [
        ("BOLT", "green", None), ("FELLY", "red", None), ("RING", "purple", None),
        ("SOCKET", "ivory", None)]


def test_cli_render(tmp_path, capsys):
    out, truth = tmp_path / "s.png", tmp_path / "s.json"
    plan = os.path.join(PLANS, "fig3-18b.txt")
    assert main(["render", plan, "-o", str(out), "--truth", str(truth), "--seed", "4",
                 "--size", "320x240", "--loose", "BOLT:red"]) == 0
    t = json.loads(truth.read_text())
    assert t["assemblies"][0]["file"] == plan and out.stat().st_size > 1000
    assert len(t["parts"]) == 5


@pytest.mark.parametrize("argv", [
    ["render", "nope.txt", "-o", "x.png"],
    ["render", "--size", "huge", "-o", "x.png", "--loose", "1"],
    ["render", "--size", "100000x5", "-o", "x.png", "--loose", "1"],
    ["render", "-o", "x.png"],
    ["render", "--loose", "WHEEL", "-o", "x.png"],
    ["render", "--loose", "1", "-o", "x.gif"],
])
def test_cli_render_bad_input_one_line_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ernest:")


def test_cli_render_bad_plan_names_file_and_position(tmp_path, capsys):
    bad = tmp_path / "bad.txt"
    bad.write_text("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a\n")
    assert main(["render", str(bad), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert str(bad) in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------ random plans: invariants
from hypothesis import given, settings, strategies as st


@st.composite
def random_specs(draw):
    """Random assemblies: bolts whose chains go through bars, rings, ... into a nut,
    reusing bars and cubes (shared objects) at random."""
    parts = {}
    chains = {}
    free = {}                      # object -> free slots
    n_bolts = draw(st.integers(1, 4))
    counter = {}

    def new(kind, **kw):
        counter[kind] = counter.get(kind, 0) + 1
        name = f"{kind}{counter[kind]}"
        parts[name] = PartSpec(name, kind, **kw)
        if kind == "BAR":
            free[name] = list(range(kw["holes"]))
        elif kind == "CUBE":
            free[name] = [0, 1, 2, 3]
        return name

    for i in range(n_bolts):
        bolt = new("BOLT")
        chain = []
        # later bolts join what is there: through a shared bar or into a shared cube
        join = draw(st.sampled_from(["bar", "cube"])) if i else None
        bars = [o for o in free if parts[o].kind == "BAR" and free[o]]
        if join == "bar" and not bars:
            join = "cube"
        for k in range(draw(st.integers(1 if join == "bar" else 0, 2))):
            reuse = [o for o in free if parts[o].kind == "BAR" and free[o]
                     and o not in [c.obj for c in chain]]
            if reuse and (draw(st.booleans()) or (join == "bar" and k == 0)):
                bar = draw(st.sampled_from(sorted(reuse)))
            else:
                kind = draw(st.sampled_from(["BAR", "BAR", "RING", "SOCKET", "FELLY"]))
                if kind != "BAR":
                    chain.append(ChainLink(new(kind), 0))
                    continue
                bar = new("BAR", holes=draw(st.sampled_from([3, 5, 7])))
            slot = draw(st.sampled_from(free[bar]))
            free[bar].remove(slot)
            chain.append(ChainLink(bar, slot, draw(st.sampled_from("ab"))))
        cubes = [o for o in free if parts[o].kind == "CUBE" and free[o]]
        if join != "cube" and draw(st.booleans()):
            chain.append(ChainLink(new("RNUT"), 0))
        else:
            share = cubes and (join == "cube" or draw(st.booleans()))
            cube = draw(st.sampled_from(sorted(cubes))) if share else new("CUBE")
            slot = draw(st.sampled_from(free[cube]))
            free[cube].remove(slot)
            chain.append(ChainLink(cube, slot))
        chains[bolt] = chain
    return AssemblySpec(parts, chains)


def _on_axis(point, bolt):
    return _dist_to_axis(point, bolt) < 1e-6


@settings(max_examples=60, deadline=None)
@given(random_specs())
def test_random_plans_lay_out_by_the_rules_or_are_refused(spec):
    try:
        placed = layout_assembly(spec)
    except LayoutError as exc:
        assert "cannot be laid out in the plane" in str(exc) or "not connected" in str(exc)
        return
    pl = {p.name: p for p in placed}
    assert set(pl) == set(spec.parts)
    for bolt, chain in spec.chains.items():
        b = pl[bolt]
        along = []
        for link in chain:
            o = pl[link.obj]
            if o.kind == "BAR":
                hole = o.features()["holes"][link.slot]
                assert _on_axis(hole, b)
                a0, a1 = map(np.asarray, o.features()["axis"])
                assert abs(np.dot(a1 - a0, b.e2)) < 1e-6                       # perpendicular
                assert np.dot(o.e2, b.e2) == pytest.approx(1.0 if link.side == "a" else -1.0)
                along.append(np.dot(hole - b.origin, b.e2))
            elif o.kind == "CUBE":
                face = o.features()["holes"][link.slot]
                assert _on_axis(face, b) and _on_axis(o.origin, b)
                # the bolt enters through that face, towards the centre
                assert np.dot(o.origin - np.asarray(face), b.e2) > 0
                along.append(np.dot(np.asarray(face) - b.origin, b.e2))
            else:
                assert _on_axis(o.origin, b)
                along.append(np.dot(o.origin - b.origin, b.e2))
        assert along == sorted(along) and (not along or along[0] > 0)   # chain order
    # angles between bolts meeting in one object (4.2.2): bars 0/180, cubes 90/180
    for name, p in spec.parts.items():
        users = [(b, l) for b, ch in spec.chains.items() for l in ch if l.obj == name]
        for (b1, l1) in users:
            for (b2, l2) in users:
                c = float(np.dot(pl[b1].e2, pl[b2].e2))
                if p.kind == "BAR":
                    assert c == pytest.approx(1.0 if l1.side == l2.side else -1.0)
                if p.kind == "CUBE":
                    want = {0: 1.0, 1: 0.0, 2: -1.0, 3: 0.0}[(l2.slot - l1.slot) % 4]
                    assert c == pytest.approx(want, abs=1e-9)


def test_cli_refuses_a_plan_that_cannot_be_laid_out(tmp_path, capsys):
    plan = tmp_path / "overlap.txt"
    plan.write_text("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) "
                    "(BOLT2,a) () CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()\n")
    assert main(["render", str(plan), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(plan) in err[0] and "would overlap" in err[0]
    assert not (tmp_path / "x.png").exists()
