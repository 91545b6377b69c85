"""Hostile option values end in one line on stderr and exit 2, never a hang; old option
spellings still work (hidden) for one release."""
import json
import os
from pathlib import Path

import pytest

from ernest.cli import main
from ernest.cliutil import BudgetExceeded, time_limit

ROOT = Path(__file__).resolve().parents[1]
FIG44 = str(ROOT / "examples" / "baufix" / "plans" / "fig4-4b.txt")
WITH_RING = str(ROOT / "examples" / "baufix" / "plans" / "fig3-21-with-ring.txt")


def one_line(capsys, argv, status=2):
    assert main(argv) == status
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ernest: "), err
    return err.strip()


@pytest.mark.parametrize("argv", [
    ["plan", "structures", FIG44, "--limit", "99999999999999999999"],
    ["db", "recognize", FIG44, "--limit", "99999999999999999999"],
    ["parse-tokens", "--kb", "baufix", "--max-nodes", "99999999999999999999", "a"],
    ["plan", "random", "--bolts", "99999999999999999999"],
])
def test_huge_counts_are_refused(capsys, argv):
    assert "at most" in one_line(capsys, argv)


@pytest.mark.parametrize("value, message", [
    ("-1", "at least 0"), ("x", "expected a whole number"), ("1e3", "expected a whole number")])
def test_bad_counts(capsys, value, message):
    assert message in one_line(capsys, ["plan", "structures", FIG44, "--limit", value])


@pytest.mark.parametrize("value", ["0", "-3", "nan", "inf", "soon"])
def test_bad_time_budgets(capsys, value):
    err = one_line(capsys, ["match", FIG44, FIG44, "--max-seconds", value])
    assert "argument --max-seconds: expected a positive number of seconds" in err


def test_empty_module_name(capsys):
    err = one_line(capsys, ["kb", "check", "furniture", "--module", ""])
    assert "--module: expected a module name or a .py file" in err


def test_module_calling_exit(capsys, tmp_path):
    mod = tmp_path / "leaving.py"
    mod.write_text("raise SystemExit(7)\n")
    err = one_line(capsys, ["kb", "check", "furniture", "--module", str(mod)])
    assert err == f"ernest: cannot load module {str(mod)!r}: its code called exit(7)"
    mod.write_text("1 / 0\n")
    assert "ZeroDivisionError" in one_line(capsys, ["kb", "check", "furniture", "--module", str(mod)])


def test_render_caps_loose_parts_before_drawing(capsys, tmp_path):
    pytest.importorskip("cv2")
    png = str(tmp_path / "x.png")
    for spec in ("99999xBOLT", "99999999999999999999999", "300xBOLT,300xCUBE", "501"):
        assert "at most 500 loose parts" in one_line(capsys, ["render", "--loose", spec, "-o", png])
    assert not Path(png).exists()
    assert "--size: each side 16..8192" in one_line(
        capsys, ["render", "--loose", "1", "-o", png, "--size", "100000x2"])


def test_plan_random_30_bolts_is_quick_and_capped(capsys):
    assert main(["plan", "random", "--bolts", "30", "--seed", "1"]) == 0
    plan = capsys.readouterr().out
    assert plan.count("BOLT") >= 30
    assert "at most 100" in one_line(capsys, ["plan", "random", "--bolts", "101"])


def test_time_limit_interrupts_endless_work():
    with pytest.raises(BudgetExceeded, match="spin: time budget of 0.05 s ended"):
        with time_limit(0.05, "spin"):
            while True:
                pass


def test_memory_limit_interrupts_growing_work():
    with pytest.raises(BudgetExceeded, match="grow: memory budget of 1 MiB"):
        with time_limit(None, "grow", max_memory_mb=1):
            while True:
                pass


def test_old_spellings_still_work(capsys, tmp_path):
    kb = tmp_path / "g.yaml"
    grammar = tmp_path / "g.txt"
    grammar.write_text("S -> a S | a\n")
    assert main(["kb", "from-grammar", str(grammar), "--output", str(kb)]) == 0
    assert "goal: S" in kb.read_text()
    dot = tmp_path / "a.dot"
    assert main(["plan", "andor", FIG44, "--dot", str(dot)]) == 0
    assert dot.read_text().startswith("digraph andor {")
    db = str(tmp_path / "m.sqlite")
    assert main(["db", "add", WITH_RING, "--db", db]) == 0
    capsys.readouterr()
    assert main(["db", "recognize", WITH_RING, "--db", db, "--top", "1", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["matches"]) == 1
    assert main(["db", "learn", FIG44, "--db", db, "--threshold", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["learned"] is True
    tree = tmp_path / "t.dot"
    assert main(["parse-tokens", "--kb", str(kb), "--dot", str(tree), "a", "a"]) == 0
    assert "instantiate: S" in tree.read_text()


def test_parse_tokens_out_directory(capsys, tmp_path):
    kb = tmp_path / "g.yaml"
    grammar = tmp_path / "g.txt"
    grammar.write_text("S -> a S | a\n")
    assert main(["kb", "from-grammar", str(grammar), "-o", str(kb)]) == 0
    out = tmp_path / "out"
    assert main(["parse-tokens", "--kb", str(kb), "-o", str(out), "a", "a", "a"]) == 0
    assert capsys.readouterr().out == "S(a S(a S(a)))\n"
    result = json.loads((out / "result.json").read_text())
    assert result["version"] == 1 and result["accepted"]
    assert str(out / "search_tree.dot") in result["files"]
    assert "S" in (out / "instances.dot").read_text()


def test_required_out_accepts_the_old_spelling(capsys, tmp_path):
    pytest.importorskip("cv2")
    assert one_line(capsys, ["render", "--loose", "1"]) == \
        "ernest: the following arguments are required: -o/--out"
    png = tmp_path / "x.png"
    assert main(["render", "--loose", "BOLT", "--output", str(png), "--size", "64x48"]) == 0
    assert png.stat().st_size > 0


def test_stereo_principal_point_must_be_finite(capsys):
    left = str(ROOT / "examples" / "baufix" / "stereo" / "left.txt")
    right = str(ROOT / "examples" / "baufix" / "stereo" / "right.txt")
    err = one_line(capsys, ["stereo", left, right, "--focal", "800", "--baseline", "0.1",
                            "--principal-point", "nan", "0"])
    assert err == "ernest: --principal-point must be two finite numbers"


def test_outputs_that_are_not_directories_or_files(capsys, tmp_path):
    afile = tmp_path / "a.txt"
    afile.write_text("keep me\n")
    err = one_line(capsys, ["parse-tokens", "--kb", "furniture", "-o", str(afile), "x"])
    assert err == f"ernest: {afile}: cannot write results here: not a directory"
    err = one_line(capsys, ["analyze", str(ROOT / "examples" / "furniture" / "two-tables.yaml"),
                            "--kb", "furniture", "-o", str(tmp_path / ("x" * 300))])
    assert err.endswith("cannot make the directory: File name too long")
    assert afile.read_text() == "keep me\n"


def test_a_dot_output_into_a_device_writes_no_picture_next_to_it(capsys, tmp_path):
    from ernest.export import write_dot
    assert write_dot("digraph g { a -> b }\n", os.devnull) == [os.devnull]
    assert not os.path.exists(os.devnull + ".svg")
    assert main(["plan", "andor", FIG44, "-o", os.devnull]) == 0


@pytest.mark.parametrize("argv", [
    ["segment", "--from-truth", os.devnull],
    ["match", FIG44, FIG44, "--costs", os.devnull],
    ["kb", "check", "furniture", "--module", os.devnull],
])
def test_special_files_as_option_values(capsys, argv):
    assert "ernest: " in one_line(capsys, argv)
