"""Every command's ``--json`` output: one style (a ``version`` key first, two-space indent;
JSON Lines for streams), valid against its published schema docs/schemas/cli-*.json."""
import json
from pathlib import Path

import jsonschema
import pytest

from cli_schemas import schema
from ernest.cli import main
from ernest.cliutil import JSON_VERSION

ROOT = Path(__file__).resolve().parents[1]
PLANS = ROOT / "examples" / "baufix" / "plans"
STEREO = ROOT / "examples" / "baufix" / "stereo"
SCENES = ROOT / "examples" / "baufix" / "scenes"
FIG44 = str(PLANS / "fig4-4b.txt")
GRAMMAR = "S -> NP VP\nNP -> det n | n\nVP -> v NP | v\n"


def run_json(capsys, argv, status=0):
    assert main(argv) == status, capsys.readouterr().err
    return capsys.readouterr().out


def check_document(text, name):
    data = json.loads(text)
    assert next(iter(data)) == "version"             # the version comes first
    assert text == json.dumps(data, indent=2, ensure_ascii=False) + "\n"  # the one style
    jsonschema.validate(data, schema(name))
    return data


def check_lines(text, name):
    lines = text.splitlines()
    assert lines
    for line in lines:
        data = json.loads(line)
        assert data["version"] == JSON_VERSION and line == json.dumps(data, ensure_ascii=False)
        jsonschema.validate(data, schema(name))
    return [json.loads(line) for line in lines]


@pytest.fixture
def grammar(tmp_path):
    g = tmp_path / "g.txt"
    g.write_text(GRAMMAR)
    return g


def test_kb_commands(capsys, grammar, tmp_path):
    data = check_document(run_json(capsys, ["kb", "list", "--json"]), "kb-list")
    assert {"baufix", "furniture", "room"} <= set(data["kbs"])
    data = check_document(run_json(capsys, ["kb", "check", "furniture", "--json"]), "kb-check")
    assert data["ok"] and data["errors"] == [] and data["concepts"] > 3
    kb = tmp_path / "g.yaml"
    data = check_document(run_json(capsys, ["kb", "from-grammar", str(grammar), "--json",
                                            "-o", str(kb)]), "kb-from-grammar")
    assert data["file"] == str(kb) and data["kb"]["goal"] == "S" and kb.exists()
    assert set(data["kb"]["concepts"]) == {"S", "NP", "VP", "det", "n", "v"}
    data = check_document(run_json(capsys, ["kb", "to-grammar", str(kb), "--json"]),
                          "kb-to-grammar")
    assert data["start"] == "S" and data["productions"]["NP"] == [["det", "n"], ["n"]]
    data = check_document(run_json(capsys, ["parse-tokens", "--kb", str(kb), "--json",
                                            "det", "n", "v"]), "parse-tokens")
    assert data["accepted"] and data["tokens"] == ["det", "n", "v"]


def test_generic_analyze(capsys, tmp_path):
    import re
    doc = (ROOT / "docs" / "kb-format.md").read_text()
    kb_text, prims_text = re.findall(r"```yaml\n(.*?)```", doc, re.S)[:2]
    (tmp_path / "kb.yaml").write_text(kb_text)
    (tmp_path / "words.yaml").write_text(prims_text)
    data = check_document(run_json(capsys, ["analyze", str(tmp_path / "words.yaml"), "--kb",
                                            str(tmp_path / "kb.yaml"), "--json"]), "analyze")
    assert data["accepted"] is True


def test_plan_commands(capsys, tmp_path):
    data = check_document(run_json(capsys, ["plan", "graph", FIG44, "--json"]), "plan-graph")
    assert len(data["nodes"]) == 13
    data = check_document(run_json(capsys, ["plan", "check", FIG44, "--json"]), "plan-check")
    assert data["feasible"] is True and data["problems"] == []
    data = check_document(run_json(capsys, ["plan", "format", FIG44, "--json"]), "plan-format")
    assert data["plan"].startswith("ASSEMBLY")
    data = check_document(run_json(capsys, ["plan", "count", FIG44, "--json"]), "plan-count")
    n = data["structures"]
    rows = check_lines(run_json(capsys, ["plan", "structures", FIG44, "--json"]),
                       "plan-structures")
    assert len(rows) == n and len({r["plan"] for r in rows}) == n
    data = check_document(run_json(capsys, ["plan", "andor", FIG44, "--json"]), "plan-andor")
    assert data["structures"] == n and data["files"] == []
    rows = check_lines(run_json(capsys, ["plan", "random", "--bolts", "3", "--count", "2",
                                         "--json"]), "plan-random")
    assert len(rows) == 2
    data = check_document(run_json(capsys, ["learn-grammar", FIG44, "--json"]), "learn-grammar")
    assert data["start"] == "ASSEMBLY" and "BOLT-PART" in data["productions"]


def test_matching_commands(capsys, tmp_path):
    with_ring, without = str(PLANS / "fig3-21-with-ring.txt"), str(PLANS / "fig3-21-without-ring.txt")
    data = check_document(run_json(capsys, ["match", without, with_ring, "--json"]), "match")
    assert data["distance"] == 1
    data = check_document(run_json(capsys, ["stereo", str(STEREO / "left.txt"),
                                            str(STEREO / "right.txt"), "--focal", "800",
                                            "--baseline", "0.12", "--json"]), "stereo")
    assert data["points"]
    db = str(tmp_path / "m.sqlite")
    data = check_document(run_json(capsys, ["db", "add", with_ring, "--db", db, "--json"]), "db-add")
    assert data["id"] == 1
    data = check_document(run_json(capsys, ["db", "name", "1", "ring", "--db", db, "--json"]),
                          "db-name")
    data = check_document(run_json(capsys, ["db", "recognize", with_ring, "--db", db, "--json"]),
                          "db-recognize")
    assert data["matches"][0]["relation"] == "identical"
    data = check_document(run_json(capsys, ["db", "learn", without, "--db", db, "--json"]),
                          "db-learn")
    assert data["learned"] is True and data["id"] == 2
    data = check_document(run_json(capsys, ["db", "list", "--db", db, "--json"]), "db-list")
    assert [(m["id"], m["name"]) for m in data["models"]] == [(1, "ring"), (2, None)]


def test_vision_commands(capsys, tmp_path):
    pytest.importorskip("cv2")
    png, truth = tmp_path / "s.png", tmp_path / "t.json"
    data = check_document(run_json(capsys, ["render", FIG44, "-o", str(png), "--truth",
                                            str(truth), "--size", "320x240", "--json"]), "render")
    assert data["image"] == str(png) and data["assemblies"] == 1 and png.stat().st_size > 0
    out = run_json(capsys, ["segment", "--from-truth", str(truth), "--json"])
    data = json.loads(out)
    jsonschema.validate(data, schema("segment"))
    assert data["regions"] and next(iter(data)) == "version"
