"""Malformed knowledge bases: every error names file, line and column; exit status 2."""
import json
import textwrap

import pytest

from ernest.cli import main
from ernest.errors import InputError, KnowledgeBaseError
from ernest.kbload import check_kb_file, kb_schema, load_kb, loads_kb

GOOD = """\
name: tiny
goal: S
concepts:
  S:
    parts: [a, b]
    ordered: true
  a: {primitive: true}
  b: {primitive: true}
"""

CASES = [
    # (text, line, column, words in the message)
    (GOOD.replace("parts: [a, b]", "parts: [a, c]"), 5, 16, "undefined concept 'c'"),
    (GOOD.replace("goal: S", "goal: T"), 2, 7, "goal concept 'T'"),
    (GOOD.replace("    ordered: true", "    orderd: true"), 6, 5, "unknown key 'orderd'"),
    (GOOD.replace("    ordered: true", "    ordered: 3"), 6, 14, "not of type 'boolean'"),
    (GOOD + "  X: {specializes: Y}\n  Y: {specializes: X}\n", 9, 20, "cycle in specializations: X -> Y -> X"),
    (GOOD + "  Z: {primitive: true, attributes: {w: 'a +* 2'}}\n", 9, 43, "bad expression"),
    (GOOD + "  Z: {primitive: true, attributes: {w: {function: nosuch.f}}}\n", 9, 51, "unknown function module"),
    (GOOD + "  Z: {primitive: true, attributes: {w: {function: ernest.nosuch}}}\n", 9, 51, "no function 'nosuch'"),
    ("name: x\ngoal: S\nconcepts: [1, 2\n", 4, 1, "YAML syntax error"),
    ("name: x\ngoal: S\nconcepts:\n  S: {parts: [a]}\n  S: {primitive: true}\n", 5, 3, "duplicate key"),
]


@pytest.mark.parametrize("text,line,column,words", CASES)
def test_errors_have_positions(tmp_path, text, line, column, words):
    path = tmp_path / "kb.yaml"
    path.write_text(text)
    problems = check_kb_file(str(path))
    assert problems, "the malformed KB was accepted"
    first = problems[0]
    assert words in first.message
    assert first.file == str(path)
    if line is not None:
        assert (first.line, first.column) == (line, column), str(first)
    else:
        assert first.line is not None


def test_cli_check_prints_one_line_and_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(GOOD.replace("parts: [a, b]", "parts: [a, c]"))
    assert main(["kb", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ernest: {path}:5:16: undefined concept 'c' (part of 'S')"]


def test_cli_missing_file(capsys):
    assert main(["kb", "check", "/nonexistent/kb.yaml"]) == 2
    err = capsys.readouterr().err.strip()
    assert "nonexistent" in err and "\n" not in err


def test_good_kb_loads_and_schema_is_json(capsys):
    kb = loads_kb(GOOD, "good.yaml")
    assert kb.concepts["S"].modalities[0].ordered
    assert main(["kb", "schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema == kb_schema() and schema["required"] == ["name", "goal", "concepts"]


def test_yaml_is_loaded_safely():
    evil = GOOD + "data: !!python/object/apply:os.system ['echo pwned']\n"
    with pytest.raises((KnowledgeBaseError, InputError)) as exc:
        loads_kb(evil, "evil.yaml")
    assert "evil.yaml:9" in str(exc.value) or "evil.yaml" in str(exc.value)


def test_specialization_inherits_and_overrides():
    kb = loads_kb(textwrap.dedent("""\
        name: inherit
        goal: W
        concepts:
          W:
            parts: [{role: p, concept: P}]
            attributes: {size: "1", kind: "'general'"}
          V:
            specializes: W
            attributes: {kind: "'special'"}
          P: {primitive: true}
        """))
    v = kb.concepts["V"]
    assert [p.concept for p in v.modalities[0].parts] == ["P"]
    assert v.attributes["size"].source == "1" and v.attributes["kind"].source == "'special'"
    assert kb.is_a("V", "W") and not kb.is_a("W", "V")


def test_kb_by_bundled_name_is_an_error_when_missing():
    with pytest.raises(Exception) as exc:
        load_kb("no-such-kb")
    assert "no-such-kb" in str(exc.value)
