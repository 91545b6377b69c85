import json
import shutil

import pytest

from ernest.cli import main

GRAMMAR = "S -> NP VP\nNP -> det n | n\nVP -> v NP | v\n"


@pytest.fixture
def kb_file(tmp_path):
    g = tmp_path / "g.txt"
    g.write_text(GRAMMAR)
    kb = tmp_path / "g.yaml"
    assert main(["kb", "from-grammar", str(g), "-o", str(kb)]) == 0
    return kb


def test_parse_tokens_json_and_dot(kb_file, tmp_path, capsys):
    dot = tmp_path / "tree.dot"
    assert main(["parse-tokens", "--kb", str(kb_file), "--json", "--dot", str(dot),
                 "det", "n", "v", "n"]) == 0
    out = json.loads(capsys.readouterr().out)
    tree = out["solutions"][0]["trees"][0]
    assert tree["concept"] == "S"
    assert [p["concept"] for p in tree["parts"]] == ["NP", "VP"]
    text = dot.read_text()
    assert "peripheries=2" in text and "instantiate: S" in text
    if shutil.which("dot"):
        assert (tmp_path / "tree.svg").read_text().lstrip().startswith(("<?xml", "<svg"))


def test_parse_tokens_rejects_with_exit_1(kb_file, capsys):
    assert main(["parse-tokens", "--kb", str(kb_file), "det", "det"]) == 1
    assert "not accepted" in capsys.readouterr().err


def test_to_grammar_round_trip(kb_file, capsys):
    assert main(["kb", "to-grammar", str(kb_file)]) == 0
    assert capsys.readouterr().out == GRAMMAR


def test_from_grammar_bad_grammar_exit_2(tmp_path, capsys):
    g = tmp_path / "bad.txt"
    g.write_text("S -> a\nB a b\n")
    assert main(["kb", "from-grammar", str(g)]) == 2
    assert capsys.readouterr().err.strip() == f"ernest: {g}:2:1: expected 'LHS -> alternatives'"


def test_node_budget_flags_partial(kb_file, capsys):
    assert main(["parse-tokens", "--kb", str(kb_file), "--json", "--max-nodes", "2",
                 "det", "n", "v", "n"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["partial"] is True and out["reason"] == "node budget"


def test_generic_analyze_with_a_primitives_file(tmp_path, capsys):
    import re
    from pathlib import Path
    doc = (Path(__file__).resolve().parents[1] / "docs" / "kb-format.md").read_text()
    kb_text, prims_text = re.findall(r"```yaml\n(.*?)```", doc, re.S)[:2]
    (tmp_path / "kb.yaml").write_text(kb_text)
    (tmp_path / "words.yaml").write_text(prims_text)
    out = tmp_path / "out"
    assert main(["analyze", str(tmp_path / "words.yaml"), "--kb", str(tmp_path / "kb.yaml"),
                 "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["accepted"] and result["solutions"][0]["trees"][0]["concept"] == "NP"
    assert (out / "result.json").exists() and (out / "search_tree.dot").exists()
    (tmp_path / "bad.yaml").write_text("primitives:\n  - {concept: N}\n")
    assert main(["analyze", str(tmp_path / "bad.yaml"), "--kb", str(tmp_path / "kb.yaml")]) == 2
    assert "bad.yaml:2:5: each primitive needs 'id' and 'concept'" in capsys.readouterr().err


def test_every_command_has_help(capsys):
    from ernest.cli import build_parser
    import argparse
    parser = build_parser()
    names = []

    def walk(p, prefix):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    names.append(prefix + [name])
                    walk(sub, prefix + [name])
    walk(parser, [])
    assert ["kb", "check"] in names and ["parse-tokens"] in names and ["analyze"] in names
    for cmd in names:
        try:
            main(cmd + ["--help"])
        except SystemExit as exc:
            assert exc.code == 0, cmd
        assert "usage:" in capsys.readouterr().out
