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


CONJOIN_KB = """
name: conjoin
goal: W
control: {strategy: bottom-up, conjoin: true}
concepts:
  W:
    modalities:
      - parts: [H, M, E]
        ordered: true
      - parts: [H, B]
        ordered: true
  H: {modalities: [{parts: [x]}, {parts: [{concept: W, expand: false}]}]}
  M: {modalities: [{parts: [y]}, {parts: [{concept: W, expand: false}]}]}
  E: {modalities: [{parts: [z]}, {parts: [{concept: W, expand: false}]}]}
  B: {modalities: [{parts: [{concept: W, expand: false}]}]}
  x: {primitive: true}
  y: {primitive: true}
  z: {primitive: true}
"""


def _tree(an, prims, h, m, e):
    from ernest.instances import Instance
    def wrap(concept, p):
        leaf = Instance.of_primitive(prims[p])
        return Instance(concept, parts=((leaf.concept, leaf),), modality=0)
    return Instance("W", parts=(("H", wrap("H", h)), ("M", wrap("M", m)), ("E", wrap("E", e))), modality=0)


def test_conjoin_with_several_shared_objects_unifies_and_rewraps():
    from ernest.analysis import make_rules
    from ernest.instances import conjoin
    kb = loads_kb(CONJOIN_KB, "conjoin.yaml")
    prims = {p.id: p for p in [Primitive("x0", "x"), Primitive("x1", "x"), Primitive("y", "y"), Primitive("z", "z")]}
    an = make_rules(kb, Dataset(list(prims.values())))
    current = _tree(an, prims, "x0", "y", "z")
    incoming = _tree(an, prims, "x1", "y", "z")
    joined = conjoin(incoming, current, lambda parent, parts: an.rebuild(None, parent, parts))
    # both shared objects are now represented by the one current tree, wrapped as B
    assert bracketed(joined) == "W(H(x) B(W(H(x) M(y) E(z))))"
    assert joined.modality == 1 and sorted(joined.primitives) == ["x0", "x1", "y", "z"]
    # a single shared object is simply substituted: incoming's leaf y becomes the current tree
    prims["z2"] = Primitive("z2", "z")
    current2 = _tree(an, prims, "x0", "y", "z2")
    joined = conjoin(incoming, current2, lambda parent, parts: an.rebuild(None, parent, parts))
    assert bracketed(joined) == "W(H(x) M(W(H(x) M(y) E(z))) E(z))"


def test_user_module_functions_and_only_those(tmp_path):
    from ernest.errors import KnowledgeBaseError
    import pytest
    mod = tmp_path / "mydomain.py"
    mod.write_text("def double(ctx):\n    return 2 * ctx.primitive.value('size')\n\n"
                   "def _hidden(ctx):\n    return 0\n")
    kb_text = """
name: sizes
goal: S
control: {candidates: ernest.sequential}
concepts:
  S: {parts: [a], attributes: {total: "a.twice"}}
  a: {primitive: true, attributes: {twice: {function: mydomain.double}}}
"""
    kb = loads_kb(kb_text, "sizes.yaml", modules=[str(mod)])
    r = analyze(kb, Dataset([Primitive("p", "a", {"size": 21})]))
    assert r.best.root.attributes["total"] == 42
    with pytest.raises(KnowledgeBaseError, match="no function '_hidden'"):
        loads_kb(kb_text.replace("mydomain.double", "mydomain._hidden"), "sizes.yaml", modules=[str(mod)])
    with pytest.raises(KnowledgeBaseError, match="unknown function module 'mydomain'"):
        loads_kb(kb_text, "sizes.yaml")


def test_instance_visitor_dispatches_on_concept_names():
    from ernest import InstanceVisitor
    kb = loads_kb(KB, "toy.yaml")
    root = analyze(kb, ds("x", "y")).best.roots[0]
    seen = []

    class V(InstanceVisitor):
        def visit_W(self, inst):
            seen.append(("W", sorted(inst.primitives)))
            self.generic_visit(inst)

        def visit_y(self, inst):
            seen.append(("y", inst.primitive.id))
    V().visit(root)
    assert seen == [("W", ["p0", "p1"]), ("y", "p1")]


def test_conjoin_keeps_the_notes_of_rebuilt_parents():
    from ernest.analysis import make_rules
    from ernest.instances import Instance, conjoin
    kb = loads_kb(CONJOIN_KB.replace("  H: {modalities:", "  H: {attributes: {k: \"notes.k\"}, modalities:"),
                  "conjoin.yaml")
    prims = {p.id: p for p in [Primitive("x0", "x"), Primitive("x1", "x"), Primitive("y", "y"), Primitive("z", "z")]}
    an = make_rules(kb, Dataset(list(prims.values())))
    h_leaf = Instance.of_primitive(prims["y"])
    noted = Instance("M", parts=(("y", h_leaf),), modality=0, notes=(("k", 7),))
    current = _tree(an, prims, "x0", "y", "z")
    incoming = Instance("W", parts=(("H", _tree(an, prims, "x1", "y", "z").parts[0][1]), ("M", noted),
                                    ("E", current.parts[2][1])), modality=0)
    joined = conjoin(incoming, Instance("W", parts=current.parts[:2] + ((
        "E", Instance("E", parts=(("z", Instance.of_primitive(Primitive("z2", "z"))),), modality=0)),),
        modality=0), lambda parent, parts: an.rebuild(None, parent, parts))
    m_part = [i for r, i in joined.parts if r == "M"][0]
    assert m_part.notes == (("k", 7),)


def test_reader_hook_gets_the_kb_when_it_asks(tmp_path):
    from ernest.api import run_analysis_job
    mod = tmp_path / "rd.py"
    mod.write_text("from ernest import Dataset, Primitive\n"
                   "def read(path, kb):\n    return Dataset([Primitive('p', kb.data['label'])])\n")
    kb = loads_kb("name: r\ngoal: S\ndata: {label: a}\nhooks: {reader: rd.read}\n"
                  "control: {candidates: ernest.sequential}\n"
                  "concepts:\n  S: {parts: [a]}\n  a: {primitive: true}\n", "r.yaml", modules=[str(mod)])
    (tmp_path / "in.txt").write_text("x")
    assert run_analysis_job(kb, str(tmp_path / "in.txt"), None) == 0
