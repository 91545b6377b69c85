"""``ernest evaluate``: accuracy by difficulty (thesis 6.3, Fig. 6.5) and the fit of the
difficulty classifier."""
import csv
import json
import os

import numpy as np
import pytest

from baufix_kb import evaluation as ev
from baufix_kb.difficulty import THESIS_CLASSIFIER
from ernest.cli import main
from ernest.fuzzy import dump_classifier, load_classifier, parse_classifier


def _task(series, D, ok, x=None):
    return {"series": series, "success": ok, "difficulty": {"D": D, "x": x or {"P": 2, "B": 1, "A": 1, "O": 0}}}


def test_accuracy_table_rounds_difficulty_to_tenths():
    tasks = [_task("corrected", 0.14, True), _task("corrected", 0.15, False), _task("real", 0.249, True),
             _task("real", 0.26, False), _task("corrected", 0.74, True), _task("real", 0.751, False)]
    rows = ev.accuracy_table(tasks)
    assert [r["difficulty"] for r in rows] == [0.1, 0.2, 0.3, 0.7, 0.8]
    by = {r["difficulty"]: r for r in rows}
    assert (by[0.1]["corrected_n"], by[0.1]["corrected_accuracy"], by[0.1]["real_n"]) == (1, 1.0, 0)
    assert by[0.1]["real_accuracy"] is None
    assert (by[0.2]["corrected_n"], by[0.2]["corrected_success"], by[0.2]["real_success"]) == (1, 0, 1)
    assert by[0.3]["real_accuracy"] == 0.0 and by[0.8]["real_n"] == 1


def test_failure_auc():
    assert ev.failure_auc([0.1, 0.2, 0.8, 0.9], [False, False, True, True]) == 1.0
    assert ev.failure_auc([0.1, 0.2, 0.8, 0.9], [True, True, False, False]) == 0.0
    assert ev.failure_auc([0.5, 0.5], [True, False]) == 0.5
    assert ev.failure_auc([0.3, 0.4], [False, False]) == 0.5


def test_success_needs_exactly_the_expected_graphs():
    from baufix_kb.mfg import plan_to_graph
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.plans import parse_plan
    g1 = plan_to_graph(parse_plan(random_planar_plan(2, 1)))
    g2 = plan_to_graph(parse_plan(random_planar_plan(3, 2)))
    assert ev._matched([g1], [g1]) and ev._matched([], [])
    assert not ev._matched([g1], [g1, g2])          # a spurious assembly of loose parts
    assert not ev._matched([g1], [g2]) and not ev._matched([g1, g2], [g1, g1])


def test_fit_sets_corners_at_training_quantiles_and_is_reproducible():
    rng = np.random.default_rng(3)
    tasks = []
    for _ in range(80):
        x = {"P": int(rng.integers(2, 20)), "B": int(rng.integers(1, 7)), "A": round(float(rng.uniform(1, 3.5)), 3),
             "O": round(float(rng.uniform(0, 0.3)), 3)}
        hard = x["P"] + 3 * x["B"] > 22
        tasks.append(_task("real", 0.0, not hard, x))
    base = load_classifier(THESIS_CLASSIFIER)
    clf, info = ev.fit_classifier(tasks, base)
    again, info2 = ev.fit_classifier(tasks, base)
    assert dump_classifier(clf) == dump_classifier(again) and info == info2
    assert info["auc"] >= info["auc_base"] and info["auc"] > 0.8
    refitted = [k for k, lv in info["levels"].items() if lv != "base"]
    assert refitted
    for var in clf.inputs:
        if var.name not in refitted:
            assert var == base.inputs[[v.name for v in base.inputs].index(var.name)]
            continue
        vals = np.array([t["difficulty"]["x"][var.name] for t in tasks], float)
        q1, q2, _ = info["levels"][var.name]
        low = var.sets[0]
        assert low.points[0] == (round(float(np.quantile(vals, q1)), 3), 1.0)
        assert low.points[1][0] == max(round(float(np.quantile(vals, q2)), 3),
                                       low.points[0][0] + ev.FIT_STEP[var.name])
    assert clf.rules == base.rules and clf.output == base.output
    # what --fit writes reads back as the same classifier
    assert parse_classifier(dump_classifier(clf), "fitted.yaml").inputs == clf.inputs


def test_shipped_default_is_the_documented_fit():
    """The default classifier names its training set: seeds apart from the test seeds."""
    from baufix_kb.difficulty import DEFAULT_CLASSIFIER
    clf = load_classifier(DEFAULT_CLASSIFIER)
    fit = clf.extra["fit"]
    lo, hi = fit["training"]["seeds"]
    assert lo == ev.TRAIN_SEED and not (lo <= ev.TEST_SEED + 999 and ev.TEST_SEED <= hi)
    assert clf.rules == load_classifier(THESIS_CLASSIFIER).rules


def _read(out):
    with open(os.path.join(out, "accuracy.json"), encoding="utf-8") as fh:
        data = json.load(fh)
    with open(os.path.join(out, "accuracy.csv"), encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return data, rows


def test_evaluate_command_on_generated_scenes_and_on_a_folder_of_them(tmp_path, capsys):
    out = str(tmp_path / "gen")
    argv = ["evaluate", "-n", "1", "--seed", "123", "--size", "480x360", "--presets", "easy,medium",
            "--no-progress", "-o", out]
    assert main(argv) == 0
    data, rows = _read(out)
    assert data["tasks"] and {t["series"] for t in data["tasks"]} <= {"corrected", "real"}
    assert [float(r["difficulty"]) for r in rows] == [r["difficulty"] for r in data["table"]]
    for r in data["table"]:
        for s in ("corrected", "real"):
            sel = [t for t in data["tasks"] if t["series"] == s and ev.rounded(t["difficulty"]["D"]) == r["difficulty"]]
            assert r[f"{s}_n"] == len(sel) and r[f"{s}_success"] == sum(t["success"] for t in sel)
    assert os.path.getsize(os.path.join(out, "accuracy.png")) > 1000
    assert open(os.path.join(out, "accuracy.svg"), encoding="utf-8").read().lstrip().startswith("<?xml")
    # the same scenes written as a user's labelled folder give the same tasks
    folder = tmp_path / "mine"
    folder.mkdir()
    import cv2
    for spec in ev.generated_specs(1, 123, "flat", ("easy", "medium"), (480, 360)):
        scene = ev.make_scene(spec)
        cv2.imwrite(str(folder / f"{spec.name}.png"), scene.image)
        (folder / f"{spec.name}.truth.json").write_text(json.dumps(scene.truth), encoding="utf-8")
    (folder / "notes.md").write_text("not an image", encoding="utf-8")
    out2 = str(tmp_path / "folder")
    assert main(["evaluate", "--data", str(folder), "--no-progress", "-o", out2, "--series", "corrected"]) == 0
    data2, _ = _read(out2)
    strip = lambda ts: [(t["scene"], t["cluster"], t["difficulty"], t["success"]) for t in ts]  # noqa: E731
    assert strip(data2["tasks"]) == strip([t for t in data["tasks"] if t["series"] == "corrected"])


def test_evaluate_bad_inputs_end_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(THESIS_CLASSIFIER, encoding="utf-8").read().replace("then: medium", "then: hard", 1),
                   encoding="utf-8")
    capsys.readouterr()
    assert main(["evaluate", "--classifier", str(bad), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{bad}:" in err and "no set 'hard'" in err
    assert main(["evaluate", "-n", "0", "-o", str(tmp_path / "o")]) == 2
    assert "empty" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["evaluate", "--data", str(tmp_path / "empty"), "-o", str(tmp_path / "o")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert main(["evaluate", "--presets", "easy,nightmare", "-o", str(tmp_path / "o")]) == 2


def test_plan_of_a_relabelled_region_uses_the_labeling():
    """A region the recogniser calls UNKNOWN with the alternative BAR: the assembly found
    under the BAR labeling is written with a BAR (it crashed with KeyError 'UNKNOWN')."""
    from baufix_kb.detect import detect, summarize
    from baufix_kb.mfg import plan_to_graph, same_assembly
    from baufix_kb.plans import parse_plan
    from baufix_kb.vision import render_scene, truth_to_regions
    from ernest import load_kb
    plan = "ASSEMBLY(HighestLevel) BOLT1[red] BAR1 () (BOLT1,a) () CUBE1[yellow] (BOLT1) () () ()"
    _, truth = render_scene([plan], seed=4, size=(480, 360), loose=0)
    data = truth_to_regions(truth)
    bar = next(r for r in data["regions"] if r["label"] == "BAR")
    bar.update(label="UNKNOWN", color="wood", confidence=0.5, alternatives=[["BAR", 0.5]])
    s = summarize(data, detect(load_kb("baufix"), data))
    found = [a for c in s["clusters"] for a in c["assemblies"]]
    assert len(found) == 1 and "BAR1" in found[0]["plan"]
    assert same_assembly(found[0]["_graph"], plan_to_graph(parse_plan(plan)))
