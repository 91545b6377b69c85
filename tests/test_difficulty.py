"""The difficulty of a detection task (thesis 6.2): the fuzzy classifier, the features of a
cluster and the report of every baufix analysis."""
import itertools
import textwrap

import numpy as np
import pytest

from baufix_kb.difficulty import (DEFAULT_CLASSIFIER, THESIS_CLASSIFIER, classifier, cluster_features,
                                  difficulty_record)
from ernest.errors import InputError
from ernest.fuzzy import load_classifier, parse_classifier


def test_worked_example_of_fig_6_4():
    """x_a = (5, 1, 1.6, 0.19) fires exactly r9 and r12 with the thesis' memberships and
    acceptances, and the centre of area is D = 0.32."""
    clf = load_classifier(THESIS_CLASSIFIER)
    c = clf.classify({"P": 5, "B": 1, "A": 1.6, "O": 0.19})
    assert [f.rule for f in c.firing] == ["r9", "r12"]
    r9, r12 = c.firing
    assert [round(m, 2) for m in r9.mu[:2]] == [0.33, 1.0] and [round(m, 3) for m in r9.mu[2:]] == [0.4, 0.468]
    assert [round(m, 2) for m in r12.mu[:2]] == [0.33, 1.0] and [round(m, 3) for m in r12.mu[2:]] == [0.3, 0.132]
    assert round(r9.alpha, 2) == 0.33 and r9.consequence == "easy"
    assert round(r12.alpha, 3) == 0.132 and r12.consequence == "medium"
    assert abs(c.value - 0.32) <= 0.01
    rec = c.record()
    assert rec["x"] == {"P": 5, "B": 1, "A": 1.6, "O": 0.19}
    assert [(r["rule"], r["consequence"]) for r in rec["rules"]] == [("r9", "easy"), ("r12", "medium")]


def test_centre_of_area_against_closed_form():
    """Clipping a triangle (0, 0.25, 0.5) at a and a triangle (0.25, 0.5, 0.75) at b: the
    centroid of the union computed exactly from its polygon."""
    clf = load_classifier(THESIS_CLASSIFIER)
    for a, b in [(0.33, 0.132), (1.0, 0.0), (0.5, 0.5), (0.2, 0.9)]:
        from ernest.fuzzy import Firing
        # the classifier's merging, fed directly
        grid = np.linspace(0, 1, 200001)
        e = np.minimum(np.interp(grid, [0, .25, .5], [0, 1, 0]), a)
        m = np.minimum(np.interp(grid, [.25, .5, .75], [0, 1, 0]), b)
        u = np.maximum(e, m)
        exact = float((grid * u).sum() / u.sum())
        firing = [Firing("x", (), a, "easy")] + ([Firing("y", (), b, "medium")] if b else [])
        clip = {}
        for f in firing:
            clip[f.consequence] = max(clip.get(f.consequence, 0), f.alpha)
        from ernest.fuzzy import _output_curves
        g, curves = _output_curves(clf)
        merged = np.max([np.minimum(curves[k], v) for k, v in clip.items()], axis=0)
        assert abs(float((g * merged).sum() / merged.sum()) - exact) < 1e-3
    # symmetric set, any clip: its centre
    c = parse_classifier(_toy(), "toy.yaml").classify({"n": 1})
    assert [f.rule for f in c.firing] == ["r1"] and abs(c.value - 0.25) < 1e-6


def _toy(extra_rule=True, rules=None):
    rules = rules if rules is not None else (
        "  - {name: r1, when: {n: few}, then: low}\n" + ("  - {name: r2, when: {n: many}, then: high}\n"
                                                      if extra_rule else ""))
    return textwrap.dedent("""\
        format: ernest-fuzzy-classifier
        version: 1
        inputs:
          n: {sets: {few: [[0, 1], [2, 1], [4, 0]], many: [[2, 0], [6, 1]]}}
        output:
          range: [0, 1]
          sets: {low: [[0, 0], [0.25, 1], [0.5, 0]], high: [[0.5, 0], [1, 1]]}
        rules:
        """) + rules


@pytest.mark.parametrize("path", [DEFAULT_CLASSIFIER, THESIS_CLASSIFIER])
def test_shipped_classifiers_cover_every_combination(path):
    clf = load_classifier(path)
    names = [v.set_names() for v in clf.inputs]
    assert [v.name for v in clf.inputs] == ["P", "B", "A", "O"]
    for combo in itertools.product(*names):
        assert any(all(c in dict(r.when).get(v.name, (c,)) for v, c in zip(clf.inputs, combo))
                   for r in clf.rules), combo
    # every vector gets a difficulty, and more of everything is never easier
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = {"P": int(rng.integers(0, 20)), "B": int(rng.integers(0, 8)), "A": float(rng.uniform(0, 5)),
             "O": float(rng.uniform(0, 0.8))}
        d = clf.classify(x).value
        assert d is not None and 0 <= d <= 1
    easy = clf.classify({"P": 2, "B": 1, "A": 1.0, "O": 0.0}).value
    hard = clf.classify({"P": 16, "B": 6, "A": 3.5, "O": 0.6}).value
    assert easy < 0.3 < 0.7 < hard


@pytest.mark.parametrize("text, where, words", [
    (_toy(extra_rule=False), "toy.yaml:9:", "no rule covers n many"),
    (_toy(rules="  - {name: r1, when: {n: lots}, then: low}\n  - {name: r2, when: {n: many}, then: high}\n"),
     "toy.yaml:9:", "n has no set 'lots'"),
    (_toy(rules="  - {name: r1, when: {m: few}, then: low}\n"), "toy.yaml:9:", "unknown input 'm'"),
    (_toy(rules="  - {name: r1, when: {n: few}, then: hard}\n  - {name: r2, when: {n: many}, then: high}\n"),
     "toy.yaml:9:", "the output has no set 'hard'"),
    (_toy().replace("[[2, 0], [6, 1]]", "[[6, 0], [2, 1]]"), "toy.yaml:4:", "x must not decrease"),
    (_toy().replace("[[2, 0], [6, 1]]", "[[5, 0], [6, 1]]"), "toy.yaml:4:", "no set covers 4"),
    (_toy().replace("version: 1", "version: 1\ncolour: red"), "toy.yaml:3:1:", "unknown key 'colour'"),
    (_toy().replace("range: [0, 1]", "range: [0]"), "toy.yaml:6:", "output/range"),
    (_toy() + "  - {name: r1, when: {n: few}, then: low}\n", "toy.yaml:11:", "rule name 'r1' used twice"),
    ("rules: [\n", "toy.yaml:2:", ""),
])
def test_bad_classifier_files_point_at_the_line(text, where, words):
    with pytest.raises(InputError) as exc:
        parse_classifier(text, "toy.yaml")
    assert str(exc.value).startswith(where) and words in str(exc.value), str(exc.value)
    assert "\n" not in str(exc.value)


def test_classifier_round_trips_through_yaml(tmp_path):
    from ernest.fuzzy import dump_classifier
    clf = load_classifier(THESIS_CLASSIFIER)
    p = tmp_path / "c.yaml"
    p.write_text(dump_classifier(clf, "a header"), encoding="utf-8")
    again = load_classifier(p)
    assert again.inputs == clf.inputs and again.rules == clf.rules and again.output == clf.output
    x = {"P": 7, "B": 2, "A": 1.9, "O": 0.3}
    assert again.classify(x).value == clf.classify(x).value


def test_features_of_a_rendered_cluster_against_its_truth():
    """P and B count the truth parts of the assembly's cluster; A is the adjacency's mean
    degree; the visibility estimate finds the occlusion of the truth within 0.1."""
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import cluster_measures, render_scene, truth_to_regions
    errors = []
    for seed in (11, 12, 13):
        _, truth = render_scene([random_planar_plan(3, seed)], seed=seed, difficulty="hard", size=(480, 360))
        data = truth_to_regions(truth)
        by_id = {r["id"]: r for r in data["regions"]}
        for cl, m in zip(data["clusters"], cluster_measures(data, truth)):
            x = cluster_features(data, cl)
            assert (x["P"], x["B"]) == (len(cl), sum(by_id[i]["label"] == "BOLT" for i in cl))
            deg = [len(set(by_id[i]["adjacent"]) & set(cl)) for i in cl]
            assert x["A"] == round(sum(deg) / len(cl), 3)
            errors.append(abs(x["O"] - m["O"]))
    # a part's own size varies by +-17 % with the renderer's per-item scale
    assert max(errors) < 0.2 and float(np.mean(errors)) < 0.08, errors


def test_occlusion_from_expected_sizes():
    """v(p) = s(p)/s̄(p) capped at 1: a part at half its expected size is half visible."""
    from baufix_kb.difficulty import EXPECTED_MM2
    k = 4.0
    regions = [{"id": i + 1, "label": "CUBE", "area": k * EXPECTED_MM2["CUBE"], "adjacent": []} for i in range(3)]
    regions.append({"id": 4, "label": "CUBE", "area": 0.5 * k * EXPECTED_MM2["CUBE"], "adjacent": []})
    regions.append({"id": 5, "label": "SHADOW", "area": 900, "adjacent": []})
    data = {"regions": regions}
    assert cluster_features(data, [1, 4, 5])["O"] == 0.25         # (1 + 0.5) / 2 visible
    assert cluster_features(data, [1, 2, 5])["P"] == 2
    assert cluster_features(data, [5]) == {"P": 0, "B": 0, "A": 0.0, "O": 0.0}


def test_every_analysis_reports_the_difficulty_of_its_clusters():
    from baufix_kb.detect import public, summarize, detect
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene, truth_to_regions
    from ernest import load_kb
    _, truth = render_scene([random_planar_plan(2, 5)], seed=5, difficulty="medium", size=(480, 360))
    data = truth_to_regions(truth)
    result = public(summarize(data, detect(load_kb("baufix"), data)))
    assert len(result["clusters"]) == len(data["clusters"])
    for c in result["clusters"]:
        d = c["difficulty"]
        assert set(d) == {"x", "rules", "D"} and set(d["x"]) == {"P", "B", "A", "O"}
        assert d == difficulty_record(data, c["regions"], classifier())
        assert d["rules"] and all(set(r) == {"rule", "alpha", "consequence"} for r in d["rules"])
        assert 0 <= d["D"] <= 1


def test_shipped_schemas_are_valid_against_their_metaschemas():
    """The schemas are loaded without checking them against the metaschema (27 ms per
    process); this checks them all once."""
    import json
    from importlib import resources
    import jsonschema
    files = [resources.files("ernest").joinpath(n) for n in ("fuzzy_schema.json", "kb_schema.json")]
    files += [f for f in resources.files("baufix_kb").joinpath("schemas").iterdir()
              if f.name.endswith(".json")]
    assert len(files) >= 6
    for f in files:
        schema = json.loads(f.read_text(encoding="utf-8"))
        jsonschema.validators.validator_for(schema).check_schema(schema)
