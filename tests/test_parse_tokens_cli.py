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
