"""The control as one validated dataclass, typed hooks, the one analysis job, honest budgets."""
from __future__ import annotations

import itertools
import json
import math
import pathlib

import pytest
from hypothesis import given, settings, strategies as st

import ernest
from ernest.cli import main
from ernest.control import Control, control_from_mapping
from ernest.errors import KnowledgeBaseError, UsageError
from ernest.job import run_job
from ernest.kbload import loads_kb

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

TOY = """\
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
      - {role: tail, concept: y}
    ordered: true
  x: {primitive: true}
  y: {primitive: true}
  z: {primitive: true}
"""


# -- the control block --------------------------------------------------------------------
def test_unknown_control_key_is_an_error_with_its_position():
    text = TOY.replace("  conjoin: true\n", "  conjoin: true\n  stratgy: top-down\n")
    with pytest.raises(KnowledgeBaseError) as err:
        loads_kb(text, "toy.yaml")
    assert str(err.value).startswith("toy.yaml:7:3:") and "stratgy" in str(err.value)


def test_unknown_strategy_is_an_error_with_its_position():
    with pytest.raises(KnowledgeBaseError) as err:
        loads_kb(TOY.replace("strategy: bottom-up", "strategy: sideways"), "toy.yaml")
    assert str(err.value).startswith("toy.yaml:4:")


def test_variants_are_validated():
    with pytest.raises(KnowledgeBaseError, match="unknown key 'conjion'"):
        control_from_mapping({"variants": {"a": {"conjion": True}}})
    with pytest.raises(KnowledgeBaseError, match="hook 'roles'"):
        loads_kb(TOY.replace("  conjoin: true\n", "  conjoin: true\n  variants: {v: {hook_args: {roles: {a: 1}}}}\n"),
                 "toy.yaml")
    c = control_from_mapping({"variants": {"joined": {"conjoin": True}, "single": {"conjoin": False}}})
    assert [v.name for v in c.variants] == ["joined", "single"]
    assert c.apply(c.variant("single")).conjoin is False
    with pytest.raises(UsageError, match="unknown variant"):
        c.variant("both")


def test_control_is_frozen_and_options_are_checked():
    c = Control()
    with pytest.raises(Exception):
        c.k_best = 3  # frozen
    assert c.with_options(k_best=3, max_nodes=None).k_best == 3
    for bad in ({"strategy": "nonsense"}, {"max_nodes": 0}, {"max_nodes": 10 ** 20}, {"k_best": -1},
                {"max_seconds": float("nan")}):
        with pytest.raises(UsageError):
            c.with_options(**bad)
    assert Control(strategy="bottom-up").falls_back and not Control().falls_back
    assert not Control(strategy="bottom-up", fallback=False).falls_back


def test_strategy_nonsense_is_one_line_and_exit_2(capsys):
    status = main(["analyze", str(EXAMPLES / "furniture" / "fig3-28.yaml"), "--kb", "furniture",
                   "--strategy", "nonsense"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "unknown strategy 'nonsense'" in err[0]


# -- hooks and their contracts -------------------------------------------------------------
def test_a_hook_breaking_its_contract_is_a_clear_error(tmp_path):
    mod = tmp_path / "badhooks.py"
    mod.write_text("def ints(ctx):\n    return [1, 2]\n")
    kb = loads_kb("name: b\ngoal: S\ncontrol: {candidates: badhooks.ints}\n"
                  "concepts:\n  S: {parts: [a]}\n  a: {primitive: true}\n", "b.yaml", modules=[str(mod)])
    with pytest.raises(ernest.analysis.HookContractError, match="expected Candidate"):
        ernest.analyze(kb, ernest.Dataset.from_tokens(["a"]))


def test_static_check_of_attribute_references():
    base = """\
name: t
goal: S
concepts:
  S: {parts: [R], attributes: {r: "R.radius"}}
  R: {parts: [x], attributes: {radius: "x.size / 2"}}
  x: {primitive: true, fields: [size]}
"""
    assert loads_kb(base).name == "t"
    with pytest.raises(KnowledgeBaseError, match=r"t.yaml:4:35: .*no field 'raduis' on R"):
        loads_kb(base.replace("R.radius", "R.raduis"), "t.yaml")
    with pytest.raises(KnowledgeBaseError, match="no field 'sise' on x"):
        loads_kb(base.replace("x.size", "x.sise"), "t.yaml")
    with pytest.raises(KnowledgeBaseError, match="unknown name 'Q'"):
        loads_kb(base.replace("R.radius", "Q + 1"), "t.yaml")


# -- the job --------------------------------------------------------------------------------
def test_bottom_up_solution_without_trees_is_no_interpretation(tmp_path, capsys):
    kb = loads_kb(TOY, "toy.yaml")
    job = run_job(kb, "-", payload=ernest.Dataset([ernest.Primitive("p0", "z")]))
    best = job.outcomes[0].best.result
    assert best.accepted            # the search ends in a solution: everything examined ...
    assert not job.interpreted      # ... but it holds no tree of the goal
    path = tmp_path / "in.json"
    path.write_text(json.dumps({"primitives": [{"id": "p0", "concept": "z"}]}))
    kb_path = tmp_path / "toy.yaml"
    kb_path.write_text(TOY)
    assert main(["analyze", str(path), "--kb", str(kb_path)]) == 1
    assert "no interpretation" in capsys.readouterr().out


def test_an_ended_budget_still_writes_every_output(tmp_path):
    # a deadline that has passed: no search gets a node, the job is partial, outputs exist
    out = tmp_path / "o"
    status = main(["analyze", str(EXAMPLES / "baufix" / "scene-01.png"), "--kb", "baufix",
                   "--max-seconds", "1e-9", "--out", str(out)])
    result = json.loads((out / "result.json").read_text())
    assert status == 1 and result["partial"] is True
    assert (out / "annotated.png").exists() and (out / "plans.txt").exists()


def test_k_best_reaches_every_kb(tmp_path):
    # through the job (as `ernest analyze --k-best` goes), not only through analyze()
    from ernest.grammar import grammar_to_kb, parse_grammar
    from ernest.kbload import dump_kb_dict
    kb = loads_kb(dump_kb_dict(grammar_to_kb(parse_grammar("S -> S S | a"))))
    one = run_job(kb, "-", payload=ernest.Dataset.from_tokens("aaa"))
    two = run_job(kb, "-", payload=ernest.Dataset.from_tokens("aaa"), k_best=5)
    assert len(one.outcomes[0].best.result.solutions) == 1
    # Catalan(2): a(aa) and (aa)a
    assert sorted(repr(s.root) for s in two.outcomes[0].best.result.solutions) == [
        "S(S=S(S=S(a=a(t0)), S#2=S(a=a(t1))), S#2=S(a=a(t2)))",
        "S(S=S(a=a(t0)), S#2=S(S=S(a=a(t1)), S#2=S(a=a(t2))))"]


def test_old_strategy_spelling_selects_a_variant(capsys):
    regions = EXAMPLES / "baufix" / "scene-01.png"
    for spelling in (["--strategy", "linear"], ["--variant", "linear"]):
        main(["analyze", str(regions), "--kb", "baufix", "--json"] + spelling)
        out = json.loads(capsys.readouterr().out)
        assert {c["strategy"] for c in out["clusters"] if c["assemblies"]} <= {"linear"}
    assert main(["analyze", str(regions), "--kb", "baufix", "--variant", "both"]) == 2


# -- competing labelings, lazily ------------------------------------------------------------
def _brute_force(regions, k):
    from baufix_kb.detect import _options
    options = _options(regions)
    combos = []
    for combo in itertools.product(*options):
        score = math.prod(max(p, 1e-6) for _, _, p in combo)
        combos.append((-score, [lab for _, lab, _ in combo], {rid: lab for rid, lab, _ in combo}))
    combos.sort(key=lambda c: (c[0], c[1]))
    return [c[2] for c in combos[:k]]


LABELS = ["BOLT", "BAR", "CUBE", "RNUT", "RING", "FELLY"]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(LABELS), st.sampled_from(LABELS),
                          st.sampled_from([0.3, 0.5, 0.6, 0.8, 0.9, 1.0]),
                          st.sampled_from([0.2, 0.3, 0.45, 0.5, 0.7, 0.9, 1.2])), min_size=1, max_size=9),
       st.integers(1, 12))
def test_lazy_labelings_agree_with_the_sorted_product(spec, k):
    from baufix_kb.detect import labelings
    regions = [{"id": i, "label": a, "confidence": p, "alternatives": [[b, q * p / 0.5 * 0.6]]}
               for i, (a, b, p, q) in enumerate(spec)]
    got = labelings(regions, k)
    want = _brute_force(regions, k)
    # equal scores may come in either order only if their label lists are equal too
    assert got == want


def test_forty_uncertain_regions_do_not_enumerate_two_to_the_forty():
    from baufix_kb.detect import detect
    regions = [{"id": i, "label": "BOLT" if i % 2 else "CUBE", "confidence": 0.8,
                "alternatives": [["FELLY", 0.6]], "center": [20.0 * i, 10.0],
                "axis": [[20.0 * i - 5, 10.0], [20.0 * i + 5, 10.0]]} for i in range(1, 41)]
    data = {"regions": regions, "clusters": [[r["id"] for r in regions]]}
    kb = ernest.load_kb("baufix")
    (det,) = detect(kb, data, max_nodes=30)
    # exactly the KB's number of labelings, the most likely first (no labeling changed)
    assert len(det["ranked"]) == kb.control.alternatives == 8
    assert det["ranked"][0].labeling == {}


def test_outputs_never_replace_a_device():
    import os
    import stat
    from ernest.cliutil import write_text
    write_text(os.devnull, "discarded")
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)


def test_reader_options_reach_the_reader_or_are_refused(tmp_path, capsys):
    mod = tmp_path / "rdopt.py"
    mod.write_text("from ernest import Dataset, Primitive\n"
                   "def read(path, label='a'):\n    return Dataset([Primitive('p', label)])\n")
    kb_file = tmp_path / "r.yaml"
    kb_file.write_text("name: r\ngoal: S\nhooks: {reader: rdopt.read}\ncontrol: {candidates: ernest.sequential}\n"
                       "concepts:\n  S: {parts: [b]}\n  a: {primitive: true}\n  b: {primitive: true}\n")
    (tmp_path / "in.txt").write_text("x")
    base = ["analyze", str(tmp_path / "in.txt"), "--kb", str(kb_file), "--module", str(mod)]
    assert main(base) == 1                                    # default label a: no S
    assert main(base + ["--reader-option", "label=b"]) == 0   # the option reached the reader
    capsys.readouterr()
    assert main(base + ["--camera", "cam.json"]) == 2
    assert "takes no option 'camera'" in capsys.readouterr().err
    assert main(base + ["--reader-option", "novalue"]) == 2


def test_furniture_report_leaves_pictures_out_when_no_time_is_left(tmp_path):
    from furniture_kb.report import write_structures
    kb = ernest.load_kb("furniture")
    job = run_job(kb, str(EXAMPLES / "furniture" / "two-tables.yaml"))
    out = write_structures(job.outcomes[0].best.result, str(tmp_path), seconds=0.0)
    assert out["furniture"]["skipped"] == {"files": ["scene.png", "scene.svg"], "reason": "time budget"}
    assert (tmp_path / "structures.json").exists() and not (tmp_path / "scene.png").exists()
    write_structures(job.outcomes[0].best.result, str(tmp_path), seconds=None)
    assert (tmp_path / "scene.png").exists() and (tmp_path / "scene.svg").exists()
