"""Hostile inputs end in exactly one line on stderr and exit status 2 -- never an internal
error (exit 3), a traceback, a hang or a runaway allocation."""
import hashlib
import json
import os
import sqlite3
import threading
from pathlib import Path

import numpy as np
import pytest

from ernest.cli import main
from ernest.errors import ErnestError, ExpressionError, InputError
from ernest.expressions import as_judgment, compile_expression
from ernest.textfiles import loads_json, read_text
from ernest.yamlmarks import load_yaml

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "examples" / "baufix" / "plans" / "fig3-18b.txt"
SCENE = ROOT / "examples" / "baufix" / "scene-01.png"
TRUTH = ROOT / "examples" / "baufix" / "scene-01.truth.json"


def one_line_error(capfd, argv, status=2):
    """Run the CLI; assert the exit status and that stderr is exactly one line; return it."""
    assert main([str(a) for a in argv]) == status
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert "internal error" not in err and "Traceback" not in err
    return err.strip()


# --------------------------------------------------------------------------- YAML
@pytest.mark.parametrize("text,where,words", [
    ("a: !!int abc\n", ":1:4:", "bad !!int value 'abc'"),
    ("a: !!float x\n", ":1:4:", "bad !!float value"),
    ("a: !!timestamp 2001-13-45\n", ":1:4:", "bad !!timestamp value"),
    ("a: !!timestamp hello\n", ":1:4:", "bad !!timestamp value"),      # (AttributeError in PyYAML)
    ("!!timestamp 2001-13-45\nscene: x\n", ":1:1:", "bad !!timestamp value"),
    ("? !!set {a, b}\n: 1\n", ":1:3:", "mapping key must be a scalar"),
    ("!foo x: 1\n", ":1:1:", "unknown YAML tag '!foo'"),
    ("a: !foo x\n", ":1:4:", "unknown YAML tag '!foo'"),
    ("a: !foo {b: 1}\n", ":1:4:", "not supported"),
    ("a: !!binary aGVsbG8=\n", ":1:4:", "binary"),
    ("a: \x07b\n", ":1:4:", "U+0007 is not allowed"),
    ("a: " + "[" * 5000 + "]" * 5000 + "\n", ":1:", "nested too deeply"),
    ("".join("  " * i + "k:\n" for i in range(300)), ":65:", "nested too deeply"),
    ("a: &x [*x]\n", ":1:8:", "recursive alias *x"),
    ("a: *nope\n", ":1:4:", "undefined alias *nope"),
    ("a: 1\n---\nb: 2\n", ":2:1:", "more than one YAML document"),
    ("a: 1\na: 2\n", ":2:1:", "duplicate key 'a'"),
], ids=lambda v: v[:30] if isinstance(v, str) else None)
def test_yaml_problems_are_one_line(tmp_path, capfd, text, where, words):
    """(ids: the expected message)"""
    kb = tmp_path / "kb.yaml"
    kb.write_text(text, encoding="utf-8")
    line = one_line_error(capfd, ["kb", "check", kb])
    assert f"kb.yaml{where}" in line and words in line, line


def test_yaml_aliases_are_copies_with_the_anchors_positions():
    data, marks = load_yaml("a: &x\n  b: [1, 2]\nc: *x\n")
    assert data == {"a": {"b": [1, 2]}, "c": {"b": [1, 2]}} and data["a"] is not data["c"]
    assert marks.at(("c", "b", 1)) == marks.at(("a", "b", 1)) == (2, 10)
    assert marks.at(("c",)) == (1, 4)   # the anchored node's own position


def test_yaml_billion_laughs_is_refused():
    text = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
    with pytest.raises(InputError, match="document too large"):
        load_yaml(text, "lol.yaml")


def test_yaml_timestamps_stay_text():
    data, _ = load_yaml("when: 2001-12-14\nn: !!int '7'\n")
    assert data == {"when": "2001-12-14", "n": 7}


# --------------------------------------------------------------------------- JSON
@pytest.mark.parametrize("text,words", [
    ("[" * 100000 + "]" * 100000, "nested too deeply"),
    ('{"a": ' * 70 + "1" + "}" * 70, "nested too deeply"),
    ('{"a": NaN}', "NaN is not valid JSON"),
    ('{"a": 1e999}', "out of range"),
    ('{"a": 1,}', "not valid JSON"),
])
def test_json_problems(text, words):
    with pytest.raises(InputError, match=words):
        loads_json(text, "x.json")


# --------------------------------------------------------------------------- expressions
@pytest.mark.parametrize("source,words", [
    ('"\\x"', "bad escape"), ("'\\N{foo}'", "bad escape"), ("'\\q'", "bad escape"),
    ("9**9**9", "too large"), ("10**10**10", "too large"), ("'a'*10**10", "too long"),
    ("'a'*10**9", "too long"), ("[1]*100000*100000", "too long"), ("2**1024", "too large"),
    ("int('9'*4000)", "too large"), ("'%999999999d' % 1", "not supported"),
    ("str([[1]*50000]*3)", "too long"), ("sum([[0]*1000]*1000, [])", "too long"),
    ("(-8)**0.5", "not a real number"), ("0**-1", "negative power"),
    ("-" * 5000 + "1", "nested too deeply"), ("(" * 5000 + "1" + ")" * 5000, "nested too deeply"),
    ("9" * 5000, "too many digits"), ("1" * 500, "too large"),
])
def test_expression_bounds(source, words):
    """Each fails at once (no 30 s, no GiB) with an ExpressionError saying why."""
    with pytest.raises(ExpressionError, match=words):
        compile_expression(source).evaluate({})


@pytest.mark.parametrize("source,value", [
    ("'é\\n'", "é\n"), ('"caf\\u00e9"', "café"), ("'a\\'b'", "a'b"), ('"\\\\"', "\\"),
    ("'\\x41\\t'", "A\t"), ("'ü' + \"ß\"", "üß"), ("2**1023 > 0", True), ("'ab' * 3", "ababab"),
    ("10**300 // 10**299", 10), ("sum([1, 2, 3])", 6), ("sum([[1], [2]], [])", [1, 2]),
    ("str([1, 2])", "[1, 2]"), ("2.0 ** 0.5 > 1.41", True), ("(-8) ** 2", 64),
])
def test_expression_values(source, value):
    assert compile_expression(source).evaluate({}) == value


def test_bad_escape_column():
    with pytest.raises(ExpressionError) as exc:
        compile_expression("x + 'ab\\qc'")
    assert (exc.value.line, exc.value.column) == (1, 8)


@pytest.mark.parametrize("value,words", [
    ([1], "not a list"), (10 ** 400, "huge"), (float("inf"), "not inf"), (float("nan"), "nan"),
    (1.5, "not 1.5"), (-0.1, "not -0.1"), ("0.5", "not a str"), (None, "not a NoneType"),
])
def test_judgments_are_checked(value, words):
    with pytest.raises(ExpressionError, match=words):
        as_judgment(value)
    assert as_judgment(True) == 1.0 and as_judgment(0) == 0.0


def test_judgment_of_an_expression():
    with pytest.raises(ExpressionError, match="judgment '1e999'"):
        compile_expression("1e999").evaluate_judgment({})
    assert compile_expression("0.25 * 2").evaluate_judgment({}) == 0.5


def test_expression_errors_in_a_kb_are_one_line(tmp_path, capfd):
    kb = tmp_path / "kb.yaml"
    kb.write_text("name: t\ngoal: S\nconcepts:\n  S: {parts: [a], judgment: \"'\\\\N{foo}'\"}\n"
                  "  a: {primitive: true}\n", encoding="utf-8")
    line = one_line_error(capfd, ["kb", "check", kb])
    assert "bad escape" in line and "kb.yaml:4:" in line


# --------------------------------------------------------------------------- special files
@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe"
    os.mkfifo(path)
    yield path
    # a reader that blocked on the FIFO would hang the test; make sure none is left
    fd = os.open(path, os.O_RDWR | os.O_NONBLOCK)
    os.close(fd)


@pytest.mark.parametrize("make_argv", [
    lambda p: ["kb", "check", p],
    lambda p: ["plan", "check", p],
    lambda p: ["plan", "graph", p],
    lambda p: ["match", p, PLAN],
    lambda p: ["segment", p],
    lambda p: ["db", "list", "--db", p],
    lambda p: ["kb", "from-grammar", p],
])
@pytest.mark.parametrize("special", ["fifo", "/dev/zero", "dir"])
def test_special_files_are_refused(tmp_path, capfd, fifo, make_argv, special):
    path = {"fifo": fifo, "/dev/zero": "/dev/zero", "dir": tmp_path}[special]
    result = []
    worker = threading.Thread(target=lambda: result.append(
        main([str(a) for a in make_argv(path)])), daemon=True)
    worker.start()
    worker.join(20)
    assert not worker.is_alive(), "blocked on a special file"
    assert result == [2]
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "internal error" not in err
    assert any(w in err for w in ("regular file", "directory", "no knowledge base file")), err


def test_size_cap(tmp_path):
    big = tmp_path / "big.txt"
    with open(big, "wb") as fh:
        fh.truncate(65 * 1024 * 1024)   # sparse: no real disk use
    with pytest.raises(InputError, match="file too large"):
        read_text(big, "plan file")


def test_nul_bytes_are_not_text(tmp_path):
    p = tmp_path / "x.txt"
    p.write_bytes(b"ASSEMBLY\x00")
    with pytest.raises(InputError, match="NUL"):
        read_text(p)


# --------------------------------------------------------------------------- JSON files (schemas)
def graph_json():
    from baufix_kb.graphs import read_graph
    from baufix_kb.mfg import graph_to_json
    return graph_to_json(read_graph(PLAN))


@pytest.mark.parametrize("change,words", [
    (lambda g: g.update(directed=False), "$.directed: expected true"),
    (lambda g: g.update(multigraph=True), "$.multigraph: expected false"),
    (lambda g: g["nodes"].__setitem__(0, 7), "$.nodes[0]: expected an object, got an integer"),
    (lambda g: g["nodes"][1].__setitem__("id", [1]), "$.nodes[1].id:"),
    (lambda g: g["nodes"][1].__setitem__("xy", ["a", 1]), "$.nodes[1].xy[0]: expected a number"),
    (lambda g: g["nodes"][1].__setitem__("xy", [1, 2, 3]), "$.nodes[1].xy: expected"),
    (lambda g: g["edges"][0].__setitem__("target", "NOPE"), "$.edges[0].target: unknown vertex"),
    (lambda g: g["edges"].append(dict(g["edges"][0])), "second edge"),
    (lambda g: g["edges"][0].__setitem__("target", g["edges"][0]["source"]), "to itself"),
    (lambda g: g["nodes"].append(dict(g["nodes"][0])), "appears twice"),
    (lambda g: g.pop("nodes"), "$: missing 'nodes'"),
    (lambda g: g["edges"].__setitem__(0, {"source": "BOLT2"}), "$.edges[0]: missing 'target'"),
])
def test_graph_json_is_validated(tmp_path, capfd, change, words):
    g = graph_json()
    change(g)
    path = tmp_path / "g.json"
    path.write_text(json.dumps(g))
    line = one_line_error(capfd, ["match", path, PLAN])
    assert line.startswith(f"ernest: {path}: ") and words in line, line


@pytest.mark.parametrize("drop", [(), ("multigraph",), ("directed", "multigraph", "graph")])
def test_graph_json_round_trip(tmp_path, capfd, drop):
    """Also without the keys networkx would default to a multigraph."""
    g = graph_json()
    for key in drop:
        del g[key]
    path = tmp_path / "g.json"
    path.write_text(json.dumps(g))
    assert main(["match", str(path), str(PLAN)]) == 0


def regions_json():
    from baufix_kb.vision.truth import truth_to_regions
    return truth_to_regions(json.loads(TRUTH.read_text()))


@pytest.mark.parametrize("change,words", [
    (lambda d: d["regions"][2].__setitem__("id", {"a": 1}), "$.regions[2].id:"),
    (lambda d: d["regions"][0].__setitem__("confidence", "high"), "$.regions[0].confidence: expected a number"),
    (lambda d: d["regions"][0]["polygon"].append([1]), "$.regions[0].polygon["),
    (lambda d: d["regions"][1].__setitem__("center", "middle"), "$.regions[1].center: expected an array of 2 numbers"),
    (lambda d: d["regions"][1].__setitem__("label", "WHEEL"), "$.regions[1].label: expected one of"),
    (lambda d: d["regions"][0].__setitem__("adjacent", [999]), "$.regions[0].adjacent[0]: unknown region"),
    (lambda d: d.__setitem__("adjacency", [[1, 2, 3]]), "$.adjacency[0]:"),
    (lambda d: d.__setitem__("clusters", [[1, 12345]]), "$.clusters[0][1]: cluster names unknown region"),
    (lambda d: d["regions"].append(dict(d["regions"][0])), "appears twice"),
    (lambda d: d["regions"].__setitem__(0, "BOLT"), "$.regions[0]: expected an object"),
])
def test_regions_are_validated(change, words):
    from baufix_kb.jsonfiles import check_regions
    data = regions_json()
    check_regions(data, "r.json")
    change(data)
    with pytest.raises(InputError) as exc:
        check_regions(data, "r.json")
    assert str(exc.value).startswith("r.json: ") and words in str(exc.value), str(exc.value)


@pytest.mark.parametrize("change,words", [
    (lambda t: t["parts"][0].__setitem__("polygon", [[1, 2], [3]]), "$.parts[0].polygon[1]:"),
    (lambda t: t["parts"][1].__setitem__("id", "two"), "$.parts[1].id: expected an integer"),
    (lambda t: t["image"].__setitem__("width", 10 ** 9), "$.image.width: must be at most"),
    (lambda t: t.__setitem__("parts", {}), "$.parts: expected an array"),
    (lambda t: t["parts"].append(dict(t["parts"][0])), "appears twice"),
])
def test_truth_is_validated(tmp_path, capfd, change, words):
    truth = json.loads(TRUTH.read_text())
    change(truth)
    path = tmp_path / "t.json"
    path.write_text(json.dumps(truth))
    line = one_line_error(capfd, ["segment", "--from-truth", path, "-o", tmp_path / "r.json"])
    assert str(path) in line and words in line, line


def test_published_schemas_are_the_packaged_ones():
    from baufix_kb.jsonfiles import SCHEMAS
    for name in SCHEMAS.values():
        assert (ROOT / "docs" / "schemas" / name).read_text() == \
            (ROOT / "baufix_kb" / "schemas" / name).read_text(), name
    assert all(f"schemas/{n}" in (ROOT / "docs" / "formats.md").read_text() for n in SCHEMAS.values())


def test_bundled_examples_satisfy_the_schemas(tmp_path):
    from baufix_kb.jsonfiles import check_graph, check_regions, check_truth
    for truth in sorted((ROOT / "examples").rglob("*.truth.json")):
        check_truth(json.loads(truth.read_text()), str(truth))
    check_regions(regions_json())
    check_graph(graph_json())


# --------------------------------------------------------------------------- model database
def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_foreign_database_is_left_alone(tmp_path, capfd):
    db = tmp_path / "mine.sqlite"
    with sqlite3.connect(db) as conn:
        conn.execute("CREATE TABLE contacts (name TEXT)")
        conn.execute("INSERT INTO contacts VALUES ('Ada')")
    before = digest(db)
    line = one_line_error(capfd, ["db", "add", "--db", db, PLAN])
    assert "not an ernest model database" in line and "contacts" in line
    assert digest(db) == before


def test_wrong_columns(tmp_path, capfd):
    db = tmp_path / "m.sqlite"
    with sqlite3.connect(db) as conn:
        conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        conn.execute("CREATE TABLE models (id INTEGER PRIMARY KEY, graph TEXT)")
    before = digest(db)
    line = one_line_error(capfd, ["db", "list", "--db", db])
    assert "table 'models' should have the columns" in line
    assert digest(db) == before


@pytest.mark.parametrize("graph,words", [
    ("not json", "not valid JSON"), (b"\x00\x01", "not JSON text"),
    ('{"nodes": [], "edges": [], "directed": false}', "$.directed"),
    ('{"nodes": [{"id": 1}], "edges": [{"source": 1, "target": 2}]}', "unknown vertex"),
])
def test_garbage_rows(tmp_path, capfd, graph, words):
    db = tmp_path / "m.sqlite"
    assert main(["db", "add", "--db", str(db), str(PLAN)]) == 0
    capfd.readouterr()
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE models SET graph = ?", (graph,))
    line = one_line_error(capfd, ["db", "list", "--db", db])
    assert "model 1: graph:" in line or "model 1: graph is not" in line
    assert words in line, line
    line = one_line_error(capfd, ["db", "recognize", "--db", db, PLAN])
    assert words in line


@pytest.mark.parametrize("ident", ["99999999999999999999", "0", "-3", str(2 ** 63)])
def test_ids_beyond_sqlite(tmp_path, capfd, ident):
    db = tmp_path / "m.sqlite"
    assert main(["db", "add", "--db", str(db), str(PLAN)]) == 0
    capfd.readouterr()
    before = digest(db)
    line = one_line_error(capfd, ["db", "name", "--db", db, ident, "x"])
    assert "no model with id" in line
    assert digest(db) == before


def test_not_a_database(tmp_path, capfd):
    db = tmp_path / "notes.txt"
    db.write_text("my notes\n" * 100)
    before = digest(db)
    one_line_error(capfd, ["db", "add", "--db", db, PLAN])
    assert digest(db) == before


# --------------------------------------------------------------------------- images
def test_damaged_png_is_one_line(tmp_path, capfd):
    data = bytearray(SCENE.read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad = tmp_path / "bad.png"
    bad.write_bytes(bytes(data))
    line = one_line_error(capfd, ["segment", bad])
    assert "damaged" in line and "libpng" in line      # the library's reason, on our line


def test_png_warnings_stay_off_stderr(tmp_path, capfd):
    import struct
    import zlib
    data = SCENE.read_bytes()
    body = b"iCCP" + b"foo\x00\x00" + zlib.compress(b"garbage")
    chunk = struct.pack(">I", len(body) - 4) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    odd = tmp_path / "odd.png"
    odd.write_bytes(data[:33] + chunk + data[33:])
    assert main(["segment", str(odd), "-o", str(tmp_path / "r.json")]) == 0
    assert capfd.readouterr().err == ""


# --------------------------------------------------------------------------- furniture
def test_degenerate_camera_draws():
    from furniture_kb.drawing import look_at, project
    R = look_at([0, 0, 5], [0, 0, 0])           # straight down: no LinAlgError, no NaN
    assert np.isfinite(R).all() and np.allclose(R @ R.T, np.eye(3))
    uv, _ = project(np.zeros((1, 3)), [1, 1, 1], [1, 1, 1])
    assert np.isfinite(uv).all()


@pytest.mark.parametrize("item,words", [
    ("position: [0, 0, 1.0e+300]", "'position' out of range"),
    ("position: [1.0e+20, 0]", "'position' out of range"),
    ("position: [0, 0], size: [1.0e-300, 1, 1]", "'size' out of range"),
    ("position: [0, 0], yaw: 1.0e+300", "'yaw' out of range"),
])
def test_degenerate_scenes(tmp_path, capfd, item, words):
    scene = tmp_path / "s.yaml"
    scene.write_text("items:\n  - {id: t1, type: table1, " + item + "}\n"
                     "  - {id: t2, type: table1, position: [0.0, 0.92]}\n")
    line = one_line_error(capfd, ["analyze", "--kb", "furniture", scene, "--out", tmp_path / "o"])
    assert "s.yaml:2:" in line and words in line, line


def test_scene_far_from_the_origin_is_drawn(tmp_path, capfd):
    scene = tmp_path / "s.yaml"
    scene.write_text("items:\n  - {id: t1, type: table1, position: [9000, 9000, 9000]}\n"
                     "  - {id: t2, type: table1, position: [-9000, -9000]}\n")
    assert main(["analyze", "--kb", "furniture", str(scene), "--out", str(tmp_path / "o")]) in (0, 1)
    assert "internal error" not in capfd.readouterr().err
    assert (tmp_path / "o" / "scene.png").stat().st_size > 1000


def test_every_error_is_an_ernest_error():
    assert issubclass(InputError, ErnestError) and issubclass(ExpressionError, ErnestError)


# --------------------------------------------------------------------------- stereo, segment
STEREO = ROOT / "examples" / "baufix" / "stereo"


@pytest.mark.parametrize("point", [["nan", "0"], ["inf", "1"]])
def test_stereo_principal_point_must_be_finite(capfd, point):
    line = one_line_error(capfd, ["stereo", "--focal", "500", "--baseline", "0.1",
                                  "--principal-point", *point, STEREO / "left.txt", STEREO / "right.txt"])
    assert "principal point" in line or "finite" in line or "--principal-point" in line, line


@pytest.mark.parametrize("image", [np.zeros((4, 4, 3), np.uint8), np.zeros((64, 64), np.uint8),
                                   np.zeros((64, 64, 3), np.float32), "scene.png"])
def test_segment_refuses_what_is_no_bgr_image(image):
    from baufix_kb.vision.segmenter import segment_image
    with pytest.raises(InputError):
        segment_image(image)
