"""3-D scene model: part meshes, layouts of plans, scenes on a table, the interpenetration
check (baufix_kb.scene3d)."""
from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest

from baufix_kb.scene3d import meshes as M
from baufix_kb.scene3d.collide import penetration, winding_number
from baufix_kb.scene3d.layout3d import (Layout3DError, geometry_of, layout_plan_3d,
                                        mass_centre, stability_margin, support, to_spec)
from baufix_kb.scene3d.model import Part3D, Scene3D
from baufix_kb.scene3d.scene import build_scene, interpenetrations

PLANS = sorted(Path(__file__).resolve().parents[1].glob("examples/baufix/plans/*.txt"))

ALL_KINDS = [("BOLT", None, 20.0, False), ("BOLT", None, 70.0, True), ("BAR", 3, None, False),
             ("BAR", 5, None, False), ("BAR", 7, None, False), ("CUBE", None, None, False),
             ("RNUT", None, None, False), ("RING", None, None, False),
             ("SOCKET", None, None, False), ("FELLY", None, None, False)]


# ------------------------------------------------------------------ meshes

@pytest.mark.parametrize("kind,holes,length,hexh", ALL_KINDS)
def test_meshes_closed_and_outward(kind, holes, length, hexh):
    g = M.part_geometry(kind, holes=holes, length=length, hex_head=hexh)
    f = np.asarray(g.mesh.faces)
    # every directed edge exactly once, and its opposite exactly once
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    pairs = {}
    for a, b in map(tuple, e):
        pairs[(a, b)] = pairs.get((a, b), 0) + 1
    assert all(c == 1 for c in pairs.values())
    assert all((b, a) in pairs for a, b in pairs)
    assert M.volume(g.mesh) > 0
    assert not M.edge_problems(g.mesh)


def _radius(v):
    return np.hypot(v[:, 0], v[:, 1])


def test_bolt_proportions():
    g = M.part_geometry("BOLT", length=40.0)
    v = g.mesh.vertices
    zb = g.features["bearing"][0][2]
    shaft = v[v[:, 2] > zb + 0.5]
    assert _radius(shaft).max() == pytest.approx(3.5, abs=0.01)      # Ø7 thread crest
    assert _radius(shaft).min() < 3.05                               # thread root: ridges
    head = v[v[:, 2] < zb - 0.01]
    assert _radius(head).max() == pytest.approx(9.0, abs=0.01)      # Ø18 domed head
    assert float(np.ptp(v[:, 2])) == pytest.approx(48.0, abs=0.2)   # 8 head + 40 shaft
    assert g.features["tip"][0][2] - zb == pytest.approx(40.0)
    hexg = M.part_geometry("BOLT", length=30.0, hex_head=True)
    hv = hexg.mesh.vertices
    hz = hexg.features["bearing"][0][2]
    assert _radius(hv[hv[:, 2] < hz - 0.01]).max() == pytest.approx(10.0, abs=0.01)  # 20 a/c
    # the thread is helical: the radius at one height varies with the angle
    ring = shaft[np.isclose(shaft[:, 2], shaft[len(shaft) // 2, 2])]
    assert np.ptp(_radius(ring)) > 0.3


def test_cube_bar_and_small_parts_proportions():
    cube = M.part_geometry("CUBE")
    assert np.ptp(cube.mesh.vertices, axis=0) == pytest.approx([26, 26, 26], abs=1e-6)
    # a hole through each face: the face centres and the cube's centre are not in the solid
    assert not cube.inside(np.array([[0, 0, 12.9], [12.9, 0, 0], [0, -12.9, 0], [0, 0, 0]])).any()
    wn = winding_number(cube.mesh, [[0, 0, 12.0], [0, 0, -12.0], [0, 0, 0], [8, 8, 8]])
    assert np.round(wn).tolist() == [0, 0, 0, 1]               # the mesh agrees
    # bevelled: a corner point is cut off
    assert winding_number(cube.mesh, [[12.6, 12.6, 12.6]])[0] < 0.5
    for n in (3, 5, 7):
        bar = M.part_geometry("BAR", holes=n)
        v = bar.mesh.vertices
        assert np.ptp(v, axis=0) == pytest.approx([20 * n, 16, 8], abs=1e-6)
        xs = [bar.features[f"hole{k}"][0][0] for k in range(n)]
        assert np.diff(xs) == pytest.approx([20.0] * (n - 1))
        centres = np.array([[x, 0, z] for x in xs for z in (-3.0, 0.0, 3.0)])
        assert (winding_number(bar.mesh, centres) < 0.5).all()       # holes go through
        assert (winding_number(bar.mesh, [[x + 10, 0, 0] for x in xs[:-1]]) > 0.5).all()
        # rounded long edges: the side's middle is solid, its top and bottom edges are not
        edge = M.BAR_WIDTH / 2 - 0.3
        wn = winding_number(bar.mesh, [[0, edge, 0], [0, edge, 3.8], [0, -edge, -3.8]])
        assert np.round(wn).tolist() == [1, 0, 0]
        assert bar.inside(np.array([[0, edge, 3.8]]))[0]      # the contact test stays the box
    rn = M.part_geometry("RNUT").mesh.vertices
    assert np.ptp(rn, axis=0) == pytest.approx([24, 14, 10], abs=1e-6)
    ring = M.part_geometry("RING").mesh.vertices
    assert np.ptp(ring, axis=0) == pytest.approx([18, 18, 4], abs=1e-6)
    assert _radius(ring).min() == pytest.approx(M.HOLE_RADIUS)
    fv = M.part_geometry("FELLY").mesh.vertices
    rho = np.hypot(fv[:, 0], fv[:, 2] + 43.0)
    assert rho.min() == pytest.approx(38.0, abs=1e-6) and rho.max() == pytest.approx(48.0, abs=1e-6)
    ang = np.degrees(np.arctan2(fv[:, 0], fv[:, 2] + 43.0))
    assert ang.min() == pytest.approx(-28.0, abs=1e-6) and ang.max() == pytest.approx(28.0, abs=1e-6)
    assert np.ptp(fv[:, 1]) == pytest.approx(12.0)
    sv = M.part_geometry("SOCKET").mesh.vertices
    assert _radius(sv).max() == pytest.approx(8.0) and np.ptp(sv[:, 2]) == pytest.approx(14.0)


@pytest.mark.parametrize("kind,holes", [("CUBE", None), ("BAR", 3), ("RNUT", None),
                                        ("RING", None), ("FELLY", None), ("SOCKET", None)])
def test_inside_tests_agree_with_the_meshes(kind, holes):
    g = M.part_geometry(kind, holes=holes)
    v = g.mesh.vertices
    rng = np.random.default_rng(1)
    p = rng.uniform(v.min(axis=0) - 1, v.max(axis=0) + 1, (400, 3))
    mesh_in = winding_number(g.mesh, p) > 0.5
    assert 0.1 < mesh_in.mean() < 0.9
    assert np.mean(mesh_in != g.inside(p)) < 0.02        # only where facets cut curves


# ------------------------------------------------------------------ collision check

def _pose(t=(0, 0, 0), R=None):
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T


def test_penetration_detects_overlap_and_ignores_contact():
    cube, bolt = M.part_geometry("CUBE"), M.part_geometry("BOLT", length=20.0)
    assert penetration(cube, _pose(), cube, _pose((25.0, 0, 0))) > 0      # 1 mm overlap
    assert penetration(cube, _pose(), cube, _pose((26.0, 0, 0))) == 0      # face to face
    assert penetration(cube, _pose(), cube, _pose((13.0, 13.0, 0))) > 0
    # a bolt through a cube's hole touches nothing; shifted sideways by 1 mm it does
    assert penetration(cube, _pose(), bolt, _pose((0, 0, -7.0))) == 0   # bearing on the face
    assert penetration(cube, _pose(), bolt, _pose((1.0, 0, -7.0))) > 0
    # the depth tolerance: 1 mm deep counts at 0.5 mm, not at 2 mm
    assert penetration(cube, _pose(), cube, _pose((25.0, 0, 0)), tol=2.0) == 0
    assert penetration(cube, _pose(), cube, _pose((23.0, 0, 0)), tol=2.0) > 0


def test_interpenetrations_reports_pairs_and_the_table():
    g = M.part_geometry("CUBE")
    parts = [Part3D(i + 1, f"CUBE{i + 1}", "CUBE", "red", g.mesh, _pose(t))
             for i, t in enumerate([(0, 0, 13), (20, 0, 13), (60, 0, 10)])]
    out = interpenetrations(Scene3D(parts))
    assert [(a, b) for a, b, _ in out] == [("CUBE1", "CUBE2"), ("CUBE3", "TABLE")]
    assert out[1][2] == pytest.approx(3.0)
    assert out[0][2] > 50.0                     # mm² of surface inside the other cube


# ------------------------------------------------------------------ layouts

def _check_assembly(parts, spec, tol=0.0):
    """Zero interpenetrations, resting on the table, stable; every bolt's axis passes
    through the hole centres of what it carries, in chain order, without gaps."""
    assert interpenetrations(parts, tol=tol) == []
    zmin = min(float(p.world_vertices()[:, 2].min()) for p in parts)
    assert zmin == pytest.approx(0.0, abs=1e-6)
    poly, com = support(parts)
    assert stability_margin(poly, com) > 0.0          # the centre of mass over the support
    by = {p.name: p for p in parts}
    from baufix_kb.vision.layout import _fill_slots
    slots = _fill_slots(spec)
    for bolt, chain in spec.chains.items():
        b = by[bolt]
        o, d = b.features["bearing"], np.asarray(b.info["axes"]["bearing"])
        assert np.linalg.norm(d) == pytest.approx(1.0)
        along = []
        for link in chain:
            obj = by[link.obj]
            kind = obj.label
            slot = slots[(bolt, link.obj)][0]
            key = f"hole{slot}" if kind in ("BAR", "CUBE") else "hole"
            c = np.asarray(obj.features[key])
            axis = np.asarray(obj.info["axes"][key])
            off = c - o
            assert np.linalg.norm(off - (off @ d) * d) < 1e-6      # on the axis
            assert abs(axis @ d) == pytest.approx(1.0, abs=1e-9)   # hole parallel to it
            along.append((kind, float(off @ d)))
        # entry faces follow each other without gaps (a cube's hole point is its face)
        s = 0.0
        for i, (kind, t) in enumerate(along):
            entry = t if kind == "CUBE" else t - M.AXIAL_EXTENT[kind] / 2
            if kind == "FELLY":
                prev = along[i - 1][0] if i else "BOLT"
                s += M.felly_gap(M.BEFORE_FELLY[prev])
            assert entry == pytest.approx(s, abs=1e-6)
            s += M.AXIAL_EXTENT[kind]


@pytest.mark.parametrize("path", PLANS, ids=[p.stem for p in PLANS])
def test_example_plans_lay_out(path):
    text = path.read_text()
    parts = layout_plan_3d(text, file=str(path))
    spec = to_spec(text)
    assert [p.name for p in parts] == list(spec.parts)
    assert [p.id for p in parts] == list(range(1, len(parts) + 1))
    _check_assembly(parts, spec)
    for p in parts:
        if p.label == "BOLT":
            assert p.info["length_mm"] > 0 and isinstance(p.info["hex_head"], bool)
        if p.label == "BAR":
            assert p.info["holes"] == spec.parts[p.name].holes


def test_random_planar_plans_lay_out():
    from baufix_kb.planar import random_planar_plan
    done = 0
    for seed in range(500, 512):
        text = random_planar_plan(1 + seed % 8, seed=seed)
        try:
            parts = layout_plan_3d(text, tolerance_mm=2.5)
        except Layout3DError as exc:
            assert " would " in str(exc)
            continue
        _check_assembly(parts, to_spec(text), tol=2.5)
        done += 1
    assert done >= 11


def test_random_feasible_plans_lay_out_or_name_the_part():
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    from baufix_kb.plans import check_feasibility, parse_plan
    ok = 0
    for seed in range(900, 912):
        rng = random.Random(seed)
        text = assembly_plan(random_assembly(rng.randint(1, 5), rng))
        assert check_feasibility(parse_plan(text)) == []
        try:
            parts = layout_plan_3d(text)
        except Layout3DError as exc:
            names = {o.name for o in parse_plan(text).objects()}
            assert any(n in str(exc) for n in names)
            continue
        _check_assembly(parts, to_spec(text))
        ok += 1
    assert ok >= 4


def test_non_planar_plans():
    # bolts into four faces of one cube, and two bars crossing at 90 degrees
    cube4 = ("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexNut) BOLT2 ASSEMBLY(ComplexNut) "
             "BOLT3 ASSEMBLY(ComplexNut) BOLT4 BAR1 (BOLT4,a) () () CUBE1 (BOLT1) (BOLT2) "
             "(BOLT3) (BOLT4)")
    # two bars on BOLT1, each with a bolt in its third hole: the flat layout refuses it
    two_bars = ("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexMisc) BOLT2 BAR1 (BOLT1,a) () "
                "(BOLT2,a) RNUT2 (BOLT2) ASSEMBLY(ComplexMisc) BOLT3 BAR2 (BOLT1,a) () (BOLT3,a) "
                "RNUT3 (BOLT3) RNUT1 (BOLT1)")
    # a bolt through a cube (Fig. 6.1(a)) and a cube with a bolt from each side
    for text in (cube4, two_bars, PLANS[-2].read_text()):
        parts = layout_plan_3d(text)
        _check_assembly(parts, to_spec(text))
    from baufix_kb.vision.layout import LayoutError, layout_assembly
    with pytest.raises(LayoutError):
        layout_assembly(to_spec(two_bars))
    by = {p.name: p for p in layout_plan_3d(cube4)}
    axes = [np.asarray(by[f"BOLT{i}"].info["axes"]["tip"]) for i in (1, 2, 3, 4)]
    assert axes[0] @ axes[1] == pytest.approx(0.0, abs=1e-9)       # neighbouring: 90°
    assert axes[0] @ axes[2] == pytest.approx(-1.0)                # opposite: 180°


def test_impossible_plans_name_the_part():
    two_places = ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) "
                  "(BOLT2,a) () BAR2 (BOLT1,a) () (BOLT2,a) RNUT1 (BOLT1) RNUT2 (BOLT2)")
    with pytest.raises(Layout3DError, match=r"BAR2 would have to be in two places"):
        layout_plan_3d(two_places, file="p.txt")
    cubes = ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) "
             "(BOLT2,a) () CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()")
    with pytest.raises(Layout3DError, match=r"^p.txt: cannot be built in 3-D: CUBE1 would "
                                            r"interpenetrate CUBE2"):
        layout_plan_3d(cubes, file="p.txt")


def test_resting_pose_is_stable_and_low():
    from baufix_kb.scene3d.layout3d import AXES, _table_pose
    for text in ("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () () ()",
                 PLANS[-1].read_text()):
        free = layout_plan_3d(text, rest=False)
        parts = layout_plan_3d(text)
        poly, cxy = support(parts)
        assert stability_margin(poly, cxy) >= 1.0
        # no other stable axis-aligned pose has a lower centre of mass
        pts = np.concatenate([p.world_vertices() for p in free])
        c0 = mass_centre(free)
        for n in AXES:
            T = _table_pose(pts, c0, np.asarray(n))
            poly, cxy = support(free, T)
            if stability_margin(poly, cxy) >= 1.0:
                assert mass_centre(parts)[2] <= (T[:3, :3] @ c0 + T[:3, 3])[2] + 1e-9
    # a loose cube rests on a face, a felly on its side, a ring flat
    from baufix_kb.scene3d.scene import loose_part
    rng = np.random.default_rng(0)
    assert loose_part("CUBE", rng, 1).center()[2] == pytest.approx(13.0)
    assert loose_part("FELLY", rng, 2).center()[2] == pytest.approx(6.0)
    assert loose_part("RING", rng, 3).center()[2] == pytest.approx(2.0)


# ------------------------------------------------------------------ scenes

def test_scene_places_assemblies_and_loose_parts():
    plans = [PLANS[0].read_text(), "ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()"]
    s = build_scene(plans, loose="2xBAR:5, BOLT:blue, CUBE, RNUT", seed=7)
    assert [p.id for p in s.parts] == list(range(1, len(s.parts) + 1))
    assert interpenetrations(s) == []
    assert [a["index"] for a in s.assemblies] == [0, 1]
    assert [lo["label"] for lo in s.loose] == ["BAR", "BAR", "BOLT", "CUBE", "RNUT"]
    for k in (0, 1):
        low = min(float(p.world_vertices()[:, 2].min()) for p in s.parts if p.assembly == k)
        assert low == pytest.approx(0.0, abs=1e-6)
    for p in s.parts:
        v = p.world_vertices()
        if p.assembly is None:
            assert v[:, 2].min() == pytest.approx(0.0, abs=1e-6)
        assert (np.abs(v[:, :2]) <= [200.0 + 1e-6, 150.0 + 1e-6]).all()
        if p.assembly is None and p.label == "BAR":       # loose bars lie flat
            assert p.pose[:3, 2] == pytest.approx([0, 0, 1])
            assert p.info["holes"] == 5
        if p.label == "BOLT":
            assert {"length_mm", "hex_head"} <= set(p.info)
            assert set(p.features) >= {"head", "tip"}
    blue = [p for p in s.parts if p.name == "BOLT-loose-3"]
    assert blue and blue[0].color == "blue"


def test_scene_is_deterministic():
    plans = ["ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () () ()"]
    a = build_scene(plans, loose=3, seed=11)
    b = build_scene(plans, loose=3, seed=11)
    c = build_scene(plans, loose=3, seed=12)
    assert [p.name for p in a.parts] == [p.name for p in b.parts]
    assert all(np.array_equal(p.pose, q.pose) for p, q in zip(a.parts, b.parts))
    assert [p.color for p in a.parts] == [p.color for p in b.parts]
    assert not all(np.allclose(p.pose, q.pose) for p, q in zip(a.parts, c.parts))


def test_interpenetrations_catches_a_moved_part():
    s = build_scene([PLANS[0].read_text()], seed=2)
    moved = s.parts[-1]
    T = np.eye(4)
    T[:3, 3] = s.parts[0].center() - moved.center()
    moved.pose = T @ moved.pose
    assert any(moved.name in (a, b) for a, b, _ in interpenetrations(s))


def test_geometry_of_mesh_made_elsewhere_falls_back_to_winding_numbers():
    g = M.part_geometry("RING")
    foreign = M.Mesh(g.mesh.vertices.copy(), g.mesh.faces.copy())
    assert geometry_of(Part3D(1, "RING1", "RING", "purple", foreign, np.eye(4))) is None
    parts = [Part3D(1, "RING1", "RING", "purple", foreign, _pose((0, 0, 2))),
             Part3D(2, "RING2", "RING", "purple", g.mesh, _pose((5, 0, 3)))]
    assert [(a, b) for a, b, _ in interpenetrations(parts)] == [("RING1", "RING2")]


# ------------------------------------------------------------------ the flat renderer

TWO_BARS = ("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexMisc) BOLT2 BAR1 (BOLT1,a) () "
            "(BOLT2,a) RNUT2 (BOLT2) ASSEMBLY(ComplexMisc) BOLT3 BAR2 (BOLT1,a) () (BOLT3,a) "
            "RNUT3 (BOLT3) RNUT1 (BOLT1)")
# bolts into two neighbouring faces of a cube, each through a bar: the bars cross at 90°
CROSSED = ("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexMisc) BOLT3 BAR1 (BOLT1,a) () "
           "(BOLT3,a) () () RNUT1 (BOLT3) ASSEMBLY(ComplexNut) BOLT2 BAR2 (BOLT2,b) () () "
           "CUBE1 (BOLT1) (BOLT2) () ()")


def _poly_mask(polys, lo, s, size):
    import cv2
    m = np.zeros(size[::-1], np.uint8)
    for q in polys:
        cv2.fillPoly(m, [np.round((np.asarray(q) - lo) * s).astype(np.int32)], 1)
    return m.astype(bool)


@pytest.mark.parametrize("text", [TWO_BARS, CROSSED])
def test_non_planar_plans_are_drawn_from_3d(text):
    from baufix_kb.scene3d.project import placed_from_3d
    from baufix_kb.vision.layout import DRAWING_TOLERANCE_MM, layout_drawing
    spec = to_spec(text)
    placed, how = layout_drawing(spec)
    assert how == "3d"
    assert sorted(p.name for p in placed) == sorted(spec.parts)
    # the drawing is the 3-D layout seen from above: features are the projected 3-D ones
    parts = {p.name: p for p in layout_plan_3d(spec, neck=4.0, tolerance_mm=DRAWING_TOLERANCE_MM)}
    for p in placed:
        q = parts[p.name]
        f = p.features()
        if p.kind == "BOLT":
            assert f["tip"] == pytest.approx(tuple(q.features["tip"][:2]))
            d = np.asarray(q.info["axes"]["tip"][:2])
            if np.linalg.norm(d) > 1e-6:
                assert p.e2 == pytest.approx(d / np.linalg.norm(d))
        elif p.kind == "BAR":
            assert np.asarray(f["holes"]) == pytest.approx(
                np.array([q.features[f"hole{k}"][:2] for k in range(p.holes)]))
        elif p.kind != "CUBE":
            assert f["hole"] == pytest.approx(tuple(q.features["hole"][:2]))
    # drawn in order, the polygons give what is seen from above (per-pixel highest surface)
    from baufix_kb.scene3d.project import _visible_ids
    plist = list(parts.values())
    allv = np.concatenate([q.world_vertices()[:, :2] for q in plist])
    lo, s = allv.min(axis=0) - 3, 4.0
    size = tuple(np.ceil((allv.max(axis=0) + 3 - lo) * s).astype(int))
    seen = _visible_ids(plist, lo - 0.5 / s, size, s)
    index = {q.name: k + 1 for k, q in enumerate(plist)}
    drawn = np.zeros(size[::-1], np.int32)
    for p in placed:
        drawn[_poly_mask(p.polygons(), lo, s, size)] = index[p.name]
        if p.insets():
            drawn[_poly_mask(p.insets(), lo, s, size) & (drawn == index[p.name])] = 0
    fg = (seen > 0) | (drawn > 0)
    assert np.count_nonzero(seen[fg] == drawn[fg]) >= 0.9 * fg.sum()


def test_render_draws_non_planar_plans_with_truth():
    from baufix_kb.vision.render import render_scene
    flat = PLANS[0].read_text()
    image, truth = render_scene([flat, CROSSED], seed=5, size=(320, 240))
    assert image.shape == (240, 320, 3)
    assert [a.get("layout") for a in truth["assemblies"]] == [None, "3d"]
    parts3d = [p for p in truth["parts"] if p["assembly"] == 1]
    assert sorted(p["name"] for p in parts3d) == sorted(to_spec(CROSSED).parts)
    assert all(p["own_area"] > 0 for p in parts3d)
    for p in parts3d:
        if p["label"] == "BOLT":
            d = np.asarray(p["features"]["direction"])
            axis = np.subtract(p["features"]["tip"], p["features"]["head"])
            if np.linalg.norm(axis) > 10:     # (truth rounds to 0.01 px)
                assert d @ axis / np.linalg.norm(axis) == pytest.approx(1.0, abs=0.01)


def test_render_refuses_what_cannot_be_built(tmp_path, capsys):
    from ernest.cli import main
    bad = tmp_path / "bad.txt"
    bad.write_text("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 BAR1 (BOLT1,a) "
                   "(BOLT2,a) () CUBE1 (BOLT1) () () () CUBE2 (BOLT2) () () ()\n")
    assert main(["render", str(bad), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.txt: cannot be built in 3-D: CUBE" in err[0]
    assert "would interpenetrate CUBE" in err[0]


def test_layout_has_no_interpenetration_by_the_meshes_alone():
    """An oracle independent of the inside tests: winding numbers of every part's (inset)
    surface samples with respect to the other parts' meshes."""
    from baufix_kb.scene3d.collide import samples
    parts = layout_plan_3d(next(p for p in PLANS if p.stem == "fig3-19b").read_text())
    for a in parts:
        pts = samples(geometry_of(a))[0][::12]
        w = pts @ a.pose[:3, :3].T + a.pose[:3, 3]
        for b in parts:
            vb = b.world_vertices()
            keep = ((w >= vb.min(axis=0)) & (w <= vb.max(axis=0))).all(axis=1)
            if b is a or not keep.any():
                continue
            rel = (w[keep] - b.pose[:3, 3]) @ b.pose[:3, :3]
            assert (winding_number(b.mesh, rel) < 0.5).all(), (a.name, b.name)
