"""Generic bottom-up analysis: start points, roles, parts filled only bottom-up, conjoin.

Domain-free toy KB: W -> x Y? ; Y -> y | W(found bottom-up). Primitives are given as
letters; the default candidate hook offers every unused primitive.
"""
from ernest import Dataset, Primitive, analyze, bracketed, loads_kb

KB = """
name: toy
goal: W
control:
  strategy: bottom-up
  anchor: ANCHOR
  conjoin: true
concepts:
  ANCHOR:
    primitive: true
    hooks: {start: ernest.unexamined_in_order}
  W:
    parts:
      - {role: head, concept: x}
      - {role: tail, concept: Y}
    ordered: true
  Y:
    modalities:
      - parts: [y]
      - parts: [{concept: W, expand: false}]
  x: {primitive: true}
  y: {primitive: true}
  z: {primitive: true}
"""


def ds(*labels):
    return Dataset([Primitive(f"p{i}", c) for i, c in enumerate(labels)])


def test_bottom_up_start_role_and_anchor_labels():
    kb = loads_kb(KB, "toy.yaml")
    r = analyze(kb, ds("x", "y"))
    assert r.accepted
    root = r.best.roots[0]
    assert bracketed(root) == "W(x Y(y))"
    starts = [d for _, d in r.tree.nodes(data=True) if d["rule"] == "start"]
    assert starts and all(d["concept"] == "ANCHOR" for d in starts)
    assert any(d["rule"] == "fallback" for _, d in r.tree.nodes(data=True))


def test_unexplained_primitive_costs_and_is_examined():
    kb = loads_kb(KB, "toy.yaml")
    r = analyze(kb, ds("x", "y", "z"))
    assert r.accepted
    assert r.best.cost == 1.0  # z stays unexplained
    assert sorted(r.best.roots[0].primitives) == ["p0", "p1"]


def test_part_with_expand_false_is_never_expanded_top_down():
    kb = loads_kb(KB, "toy.yaml")
    r = analyze(kb, ds("x", "x", "y"))
    expands = [d for _, d in r.tree.nodes(data=True) if d["rule"] == "expand"]
    assert expands and all(d["concept"] != "W" for d in expands)
    # the nested structure is still found: W(x Y(W(x Y(y)))) through roles
    shapes = {bracketed(s.roots[0]) for s in r.solutions}
    assert "W(x Y(W(x Y(y))))" in shapes
