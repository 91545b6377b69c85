"""Hostile inputs for the CLI, made by mutating the bundled examples (shared by
``tests/test_fuzz.py`` and ``benchmarks/fuzz.py``).

:func:`make_case` turns a family name and a seed into the files of one case (written under
a work directory) and the ``ernest`` command line that reads them. Every family mutates
real inputs -- knowledge bases, plans, regions.json, graph JSON, truth.json, scene files,
images, model databases -- or hands over special files and odd option values; the same
family and seed always give the same case.
"""
from __future__ import annotations

import copy
import json
import os
import random
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
KBS = ROOT / "knowledge_bases"
PLANS = sorted((EXAMPLES / "baufix" / "plans").glob("*.txt"))
SCENES = sorted((EXAMPLES / "furniture").glob("*.yaml"))
TRUTHS = sorted((EXAMPLES / "baufix").rglob("*.truth.json"))
IMAGES = [EXAMPLES / "baufix" / "scene-01.png"]
GRAMMAR = "S -> NP VP\nNP -> det n | n\nVP -> v NP | v\n"
TOKENS = ("det", "n", "v")

#: Values that break naive readers, for structural mutation of JSON and YAML data.
HOSTILE_VALUES = [None, True, False, 0, -1, 1, 2 ** 63, 10 ** 30, -10 ** 30, 1e308, -1e308,
                  0.5, 1.5, -0.0, "", "x", "é\n", "\u202e", "\x00", "9" * 50, "a" * 2000,
                  [], {}, [1], [1, 2, 3], [[1, 2], [3]], [["a", 1]], {"a": 1}, {"id": [1]},
                  [None, None], ["BOLT", 2.0], [[0, 0], [0, 0]], [[1e308, -1e308]]]
#: Snippets that break naive YAML handling.
YAML_SNIPPETS = ["!!int abc", "!!float x", "!!timestamp 2001-13-45", "? !!set {a, b}\n: 1",
                 "!foo x: 1", "a: !foo x", "\x07", "\x00", "&a [*a]", "*nope", "[" * 200,
                 "{" * 200, "!!binary aGk=", "!!python/object/apply:os.system ['true']",
                 "<<: *x", "? [a]\n: b", "\ufeff", "- - - - - -", "key: 'unterminated",
                 "\t\t- x", "x: 1\nx: 2", "%YAML 9.9\n---", "--- |\n  x"]
#: Expressions that attack the evaluator.
EXPRESSIONS = ["9**9**9", "10**10**10", "'a'*10**10", "'a'*10**9", "'é\\n'", '"\\x"',
               "'\\N{foo}'", "1e999", "-1e999", "[1]", "[1]*10**6*10**6", "2**1024", "(-8)**0.5",
               "'%999999999d' % 1", "sum([[0]*1000]*1000, [])", "str([[1]*50000]*3)",
               "1/0", "0**-1", "int('9'*5000)", "float('nan')", "float('inf')", "'x'", "null",
               "[[[[[[[[1]]]]]]]]", "-" * 300 + "1", "(" * 300 + "1" + ")" * 300, "9" * 5000,
               "exp(1000)", "log(0)", "sqrt(-1)", "round(1e308, -400)", "floor(1e308)",
               "len(10)", "max()", "sorted([1, 'a'])", "unique([[1]])", "distance([1], [1, 2])",
               "a.b.c", "undefined_name", "x[10**30]", "'a' in 1", "not", "1 if 2", "true and",
               "'\\uD800'", "'\\U00110000'", "count(1)", "mean(['a'])", "get(1, 'x')", "2 ** -2000"]
#: Odd option values.
NUMBERS = ["-1", "0", "1", "99999999999999999999", "1e99", "nan", "inf", "-inf", "", "x",
           "0x10", "1_000", "３", "0.5", "-0", "1e-300", "2147483648"]


@dataclass
class Case:
    family: str
    seed: int
    argv: list = field(default_factory=list)
    files: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)   # how the case was made, where that matters

    def command_line(self) -> str:
        import shlex
        return "ernest " + " ".join(shlex.quote(str(a)) for a in self.argv)


# --------------------------------------------------------------------------- mutators
def mutate_bytes(data: bytes, rng: random.Random, n: int | None = None) -> bytes:
    """Flip, delete, insert, duplicate or truncate a few bytes."""
    b = bytearray(data)
    for _ in range(n or rng.randint(1, 4)):
        if not b:
            b.extend(rng.randbytes(rng.randint(1, 8)))
            continue
        i = rng.randrange(len(b))
        op = rng.randrange(6)
        if op == 0:
            b[i] ^= 1 << rng.randrange(8)
        elif op == 1:
            del b[i:i + rng.randint(1, 16)]
        elif op == 2:
            b[i:i] = rng.randbytes(rng.randint(1, 8))
        elif op == 3:
            j = rng.randrange(len(b))
            b[i:i] = b[j:j + rng.randint(1, 64)]
        elif op == 4:
            del b[rng.randrange(len(b)):]
        else:
            b[i] = rng.choice(b"\x00\xff{}[]:,\"'\\\n\t#&*!|>-?%@`")
    return bytes(b)


def mutate_text(text: str, rng: random.Random) -> str:
    """Line-level mutations plus hostile snippets; sometimes byte-level ones."""
    lines = text.splitlines(keepends=True) or [""]
    for _ in range(rng.randint(1, 3)):
        i = rng.randrange(len(lines))
        op = rng.randrange(7)
        if op == 0:
            del lines[i]
            lines = lines or [""]
        elif op == 1:
            lines.insert(i, lines[rng.randrange(len(lines))])
        elif op == 2:
            indent = len(lines[i]) - len(lines[i].lstrip())
            lines.insert(i, " " * indent + rng.choice(YAML_SNIPPETS) + "\n")
        elif op == 3:
            line = lines[i]
            tokens = line.split(" ")
            k = rng.randrange(len(tokens))
            tokens[k] = rng.choice(YAML_SNIPPETS + EXPRESSIONS + NUMBERS + ["", "BOLT", "-"])
            lines[i] = " ".join(tokens)
        elif op == 4:
            lines[i], lines[-1 - i] = lines[-1 - i], lines[i]
        elif op == 5:
            lines.insert(i, " " * rng.randint(0, 8) + "x" * rng.randint(0, 3) + ":\n")
        else:
            return mutate_bytes("".join(lines).encode("utf-8"), rng).decode("utf-8", "replace")
    return "".join(lines)


def _paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data[:50]):
            yield from _paths(v, prefix + (i,))


def _get(data, path):
    for p in path:
        data = data[p]
    return data


def _similar(value, rng: random.Random):
    """A value of the same JSON type: gets past a schema, into the code behind it."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return type(value)(rng.choice([0, 1, -1, 2, 3, 7, 100, 10 ** 6, -10 ** 6])) if isinstance(value, int) \
            else rng.choice([0.0, 0.5, 1.0, -1.0, 1e-9, 1e6, -1e6, value * 2, value + 0.5])
    if isinstance(value, str):
        return rng.choice(["", "BOLT", "BAR", "CUBE", "RNUT", "RING", "SHADOW", "red", "x", value + value, value[:1]])
    if isinstance(value, list):
        if value and rng.random() < 0.5:
            return value[:rng.randrange(len(value))]
        return value + copy.deepcopy(value[:rng.randint(1, 3)])
    if isinstance(value, dict) and value:
        out = dict(value)
        del out[rng.choice(sorted(out, key=str))]
        return out
    return value


def mutate_data(data, rng: random.Random, gentle: bool | None = None):
    """Structural mutations of JSON-like data: replace, delete, add, duplicate, nest; or,
    ``gentle``, one value replaced by another of its type (half the time when None)."""
    data = copy.deepcopy(data)
    if gentle is None:
        gentle = rng.random() < 0.5
    if gentle:
        paths = [p for p in _paths(data) if p]
        for _ in range(rng.randint(1, 2)):
            if not paths:
                break
            path = rng.choice(paths)
            parent = _get(data, path[:-1])
            parent[path[-1]] = _similar(parent[path[-1]], rng)
            paths = [p for p in _paths(data) if p]
        return data
    for _ in range(rng.randint(1, 3)):
        paths = list(_paths(data))
        path = rng.choice(paths)
        op = rng.randrange(6)
        if not path:
            if op == 0:
                data = rng.choice(HOSTILE_VALUES)
            continue
        parent, key = _get(data, path[:-1]), path[-1]
        if op in (0, 1):
            parent[key] = copy.deepcopy(rng.choice(HOSTILE_VALUES))
        elif op == 2:
            del parent[key]
        elif op == 3 and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(parent[key]))
        elif op == 3:
            parent[rng.choice(["id", "extra", "nodes", "label", "xy", "polygon", "%"])] = \
                copy.deepcopy(rng.choice(HOSTILE_VALUES))
        elif op == 4:
            value = parent[key]
            for _ in range(rng.choice([2, 10, 70, 300])):
                value = [value]
            parent[key] = value
        else:
            other = _get(data, rng.choice(paths))
            parent[key] = copy.deepcopy(other) if other is not data else None
    return data


def dump_json(data, rng: random.Random) -> str:
    text = json.dumps(data, ensure_ascii=rng.random() < 0.5, default=str)
    if rng.random() < 0.15:
        text = mutate_bytes(text.encode(), rng).decode("utf-8", "replace")
    return text


# --------------------------------------------------------------------------- base inputs
_CACHE: dict = {}


def _regions() -> dict:
    if "regions" not in _CACHE:
        from baufix_kb.vision.truth import truth_to_regions
        _CACHE["regions"] = truth_to_regions(json.loads(TRUTHS[0].read_text()))
    return _CACHE["regions"]


def _graph(plan: Path) -> dict:
    key = ("graph", plan)
    if key not in _CACHE:
        from baufix_kb.graphs import read_graph
        from baufix_kb.mfg import graph_to_json
        _CACHE[key] = graph_to_json(read_graph(plan))
    return _CACHE[key]


def _write(work: Path, name: str, content) -> Path:
    path = work / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8", errors="surrogatepass")
    return path


def _tiny_kb(expr_where: str, expr: str) -> str:
    """The det/n/v KB with one expression put into a judgment, attribute or restriction."""
    quoted = json.dumps(expr)
    extra = {"judgment": f"    judgment: {quoted}\n",
             "attribute": f"    attributes: {{x: {quoted}}}\n    judgment: \"0.5 if x else 1\"\n",
             "restriction": f"    restrictions: {{r: {quoted}}}\n"}[expr_where]
    return ("name: tiny\ngoal: S\nconcepts:\n  S:\n    parts: [NP, VP]\n    ordered: true\n" + extra +
            "  NP:\n    modalities:\n      - {parts: [det, n], ordered: true}\n      - {parts: [n]}\n"
            "  VP:\n    modalities:\n      - {parts: [v, NP], ordered: true}\n      - {parts: [v]}\n"
            "  det: {primitive: true}\n  n: {primitive: true}\n  v: {primitive: true}\n")


# --------------------------------------------------------------------------- families
def _kb(rng, work, meta):
    src = rng.choice(sorted(KBS.glob("*.yaml")))
    kb = _write(work, "kb.yaml", mutate_text(src.read_text(), rng))
    if rng.random() < 0.6 or src.stem == "baufix":
        return ["kb", "check", kb] if rng.random() < 0.8 else ["kb", "to-grammar", kb]
    scene = rng.choice(SCENES)
    return ["analyze", "--kb", kb, scene, "--max-nodes", "300", "--max-seconds", "5"]


def _expression(rng, work, meta):
    expr = rng.choice(EXPRESSIONS) if rng.random() < 0.7 else mutate_text(rng.choice(EXPRESSIONS), rng)
    meta["where"] = rng.choice(["judgment", "attribute", "restriction"])
    kb = _write(work, "kb.yaml", _tiny_kb(meta["where"], expr))
    tokens = [rng.choice(TOKENS) for _ in range(rng.randint(1, 4))]
    return ["parse-tokens", "--kb", kb, "--max-nodes", "500", *tokens]


def _primitives(rng, work, meta):
    """The engine's generic input (a primitives file) for the det/n/v KB."""
    kb = _write(work, "kb.yaml", _tiny_kb("judgment", rng.choice(["1", "0.5", "0.9 if true else 0"])))
    prims = {"primitives": [{"id": str(i), "concept": rng.choice(TOKENS), "size": i}
                            for i in range(rng.randint(1, 5))], "meta": {"source": "fuzz"}}
    data = mutate_data(prims, rng) if rng.random() < 0.8 else prims
    text = dump_json(data, rng) if rng.random() < 0.5 else mutate_text(dump_json(data, rng), rng)
    path = _write(work, "primitives" + rng.choice([".json", ".yaml"]), text)
    return ["analyze", "--kb", kb, path, "--max-nodes", "500"]


def _grammar(rng, work, meta):
    text = GRAMMAR if rng.random() < 0.2 else mutate_text(GRAMMAR * rng.randint(1, 3), rng)
    g = _write(work, "g.txt", text)
    return ["kb", "from-grammar", g, "-o", work / "out.yaml"]


def _plan(rng, work, meta):
    text = rng.choice(PLANS).read_text()
    plan = _write(work, "plan.txt", mutate_text(text, rng) if rng.random() < 0.9 else text)
    sub = rng.choice(["check", "graph", "count", "andor", "match", "db", "structures",
                      "learn-grammar", "render"])
    if sub == "learn-grammar":
        return ["learn-grammar", plan, rng.choice(PLANS), "-o", work / "learned.yaml"]
    if sub == "render":
        return ["render", plan, "-o", work / "scene.png", "--truth", work / "truth.json",
                "--seed", str(rng.randrange(100))]
    if sub == "match":
        return ["match", plan, rng.choice(PLANS), "--time-budget", "3"]
    if sub == "db":
        return ["db", "add", "--db", work / "m.sqlite", plan]
    if sub == "structures":
        return ["plan", "structures", "--limit", "50", plan]
    return ["plan", sub, plan]


def _regions_json(rng, work, meta):
    data = mutate_data(_regions(), rng)
    path = _write(work, "regions.json", dump_json(data, rng))
    return ["analyze", "--kb", "baufix", path, "--max-nodes", "300", "--max-seconds", "5"]


def _graph_json(rng, work, meta):
    plans = PLANS + [EXAMPLES / "baufix" / "stereo" / "left.txt"]
    data = mutate_data(_graph(rng.choice(plans)), rng)
    g = _write(work, "g.json", dump_json(data, rng))
    other = rng.choice(plans)
    kind = rng.randrange(4)
    if kind == 0:
        return ["match", g, other, "--time-budget", "3"]
    if kind == 1:
        return ["match", other, g, "--time-budget", "3"]
    if kind == 2:
        return ["stereo", "--focal", "500", "--baseline", "0.1", "--time-budget", "3",
                EXAMPLES / "baufix" / "stereo" / "left.txt", g]
    return ["db", "learn", "--db", work / "m.sqlite", "--time-budget", "3", g]


def _truth(rng, work, meta):
    data = mutate_data(json.loads(rng.choice(TRUTHS).read_text()), rng)
    t = _write(work, "truth.json", dump_json(data, rng))
    return ["segment", "--from-truth", t, "-o", work / "regions.json"]


def _scene(rng, work, meta):
    src = rng.choice(SCENES)
    if rng.random() < 0.5:
        text = mutate_text(src.read_text(), rng)
    else:
        from ernest.yamlmarks import load_yaml
        data, _ = load_yaml(src.read_text())
        text = dump_json(mutate_data(data, rng), rng)
    scene = _write(work, "scene.yaml", text)
    kb = "room" if "room" in src.stem else "furniture"
    argv = ["analyze", "--kb", kb, scene, "--max-nodes", "2000", "--max-seconds", "10"]
    if rng.random() < 0.3:
        argv += ["--out", work / "out"]
    return argv


def _image(rng, work, meta):
    data = rng.choice(IMAGES).read_bytes()
    op = rng.randrange(5)
    if op == 0:
        data = mutate_bytes(data, rng, rng.randint(1, 20))
    elif op == 1:
        data = data[:rng.randrange(len(data))]
    elif op == 2:  # claim a huge size in the header
        import struct
        data = data[:16] + struct.pack(">II", rng.choice([0, 1, 9000, 2 ** 31 - 1]),
                                       rng.choice([0, 7, 480, 65535])) + data[24:]
    elif op == 3:
        import cv2
        import numpy as np
        h, w = rng.choice([(1, 1), (8, 8), (7, 9000), (64, 48), (480, 640)])
        arr = np.random.default_rng(rng.randrange(2 ** 32)).integers(0, 256, (h, w, 3), dtype=np.uint8)
        ext = rng.choice([".png", ".jpg", ".bmp", ".tif"])
        ok, buf = cv2.imencode(ext, arr)
        data = mutate_bytes(buf.tobytes(), rng) if rng.random() < 0.5 else buf.tobytes()
    else:
        data = rng.randbytes(rng.randint(0, 4096))
    img = _write(work, "image" + rng.choice([".png", ".jpg", ""]), data)
    if rng.random() < 0.5:
        return ["segment", img, "-o", work / "regions.json"]
    return ["analyze", "--kb", "baufix", img, "--max-nodes", "300", "--max-seconds", "5"]


def _database(rng, work, meta):
    from baufix_kb.graphs import read_graph
    from baufix_kb.modeldb import ModelDB
    db = work / "m.sqlite"
    with ModelDB(db) as models:
        for plan in rng.sample(PLANS, 3):
            models.add(read_graph(plan), name=plan.stem, source=str(plan))
    op = rng.randrange(4)
    if op == 0:
        db.write_bytes(mutate_bytes(db.read_bytes(), rng, rng.randint(1, 30)))
    else:
        conn = sqlite3.connect(db)
        statement = rng.choice([
            "UPDATE models SET graph = ? WHERE id = 1", "UPDATE models SET name = ? WHERE id = 2",
            "UPDATE models SET vertices = ?", "UPDATE meta SET value = ?",
            "INSERT INTO models (name, graph, vertices, edges, created) VALUES ('x', ?, 1, 1, 'now')",
            "DROP TABLE meta", "ALTER TABLE models ADD COLUMN extra", "CREATE TABLE mine (a)",
            "UPDATE models SET id = 9223372036854775807 WHERE id = 3", "DELETE FROM models"])
        value = rng.choice(["not json", b"\x00\xff", "{}", json.dumps(mutate_data(_graph(PLANS[0]), rng)),
                            "7", 3.5, None])
        try:
            conn.execute(statement, (value,)) if "?" in statement else conn.execute(statement)
            conn.commit()
        except sqlite3.DatabaseError:
            pass
        conn.close()
    plan = rng.choice(PLANS)
    sub = rng.choice(["list", "recognize", "learn", "add", "name"])
    if sub == "list":
        return ["db", "list", "--db", db]
    if sub == "name":
        return ["db", "name", "--db", db, rng.choice(["1", "2", "0", "99999999999999999999", "-1"]), "n"]
    extra = ["--time-budget", "3"] if sub in ("recognize", "learn") else []
    return ["db", sub, "--db", db, *extra, plan]


def _special(rng, work, meta):
    kind = rng.choice(["fifo", "/dev/zero", "/dev/null", "dir", "missing", "loop", "/dev/urandom"])
    if kind == "fifo":
        path = work / "fifo"
        os.mkfifo(path)
    elif kind == "dir":
        path = work / "d"
        path.mkdir()
    elif kind == "missing":
        path = work / "no-such-file"
    elif kind == "loop":
        path = work / "loop"
        os.symlink(path, path)
    else:
        path = Path(kind)
    good_kb, plan = KBS / "furniture.yaml", PLANS[0]
    argv = rng.choice([
        ["kb", "check", path], ["kb", "to-grammar", path], ["kb", "from-grammar", path],
        ["analyze", "--kb", path, SCENES[0]], ["analyze", "--kb", good_kb, path],
        ["analyze", "--kb", "baufix", path], ["plan", "check", path], ["plan", "graph", path],
        ["match", path, plan], ["match", plan, path], ["learn-grammar", path],
        ["stereo", "--focal", "1", "--baseline", "1", path, plan], ["segment", path],
        ["segment", "--from-truth", path], ["db", "list", "--db", path],
        ["db", "add", "--db", work / "m.sqlite", path], ["match", "--costs", path, plan, plan],
        ["parse-tokens", "--kb", path, "n", "v"], ["render", path, "-o", work / "x.png"],
        ["analyze", "--kb", _write(work, "tiny.yaml", _tiny_kb("judgment", "1")), path],
        ["analyze", "--kb", good_kb, SCENES[0], "--module", path],
    ])
    return argv


def _options(rng, work, meta):
    n = rng.choice(NUMBERS)
    plan, scene = rng.choice(PLANS), rng.choice(SCENES)
    return rng.choice([
        ["analyze", "--kb", "furniture", scene, "--max-nodes", n],
        ["analyze", "--kb", "furniture", scene, "--max-seconds", n],
        ["analyze", "--kb", "furniture", scene, "--k-best", n],
        ["analyze", "--kb", "furniture", scene, "--strategy", rng.choice(["nonsense", "", "linear"])],
        ["plan", "structures", "--limit", n, plan],
        ["plan", "random", "--bolts", rng.choice(["-1", "0", "1", "2", "x", "99999999999999999999"]),
         "--count", rng.choice(["1", "0", "-1", "3"]), "--seed", n],
        ["match", plan, plan, "--vertex-deletion", n],
        ["match", plan, plan, "--weight", f"xy={n}"],
        ["match", plan, plan, "--time-budget", n],
        ["stereo", "--focal", n, "--baseline", "0.1", plan, plan],
        ["db", "recognize", "--db", work / "m.sqlite", "--top", n, plan],
        ["db", "name", "--db", work / "m.sqlite", n, "x"],
        ["parse-tokens", "--kb", "furniture", "--max-nodes", n, "a"],
        ["render", plan, "-o", work / "x.png", "--size", rng.choice(["0x0", "640x480", "1x99999", "x", "-5x5"]),
         "--seed", rng.choice(["1", "-1", "x"])],
        ["render", plan, "-o", work / "x.png", "--jpeg", n],
        ["render", "-o", work / "x.png", "--loose", rng.choice(["2xBOLT", "0xCUBE", "xBOLT", "3xWHEEL", ""])],
    ])


FAMILIES = {"kb": _kb, "expression": _expression, "primitives": _primitives,
            "grammar": _grammar, "plan": _plan,
            "regions": _regions_json, "graph": _graph_json, "truth": _truth, "scene": _scene,
            "image": _image, "database": _database, "special": _special, "options": _options}


def make_case(family: str, seed: int, work: Path) -> Case:
    """The case ``(family, seed)``: its files written under ``work`` and its command line."""
    rng = random.Random(f"{family}:{seed}")
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    meta: dict = {}
    argv = [str(a) for a in FAMILIES[family](rng, work, meta)]
    return Case(family, seed, argv, sorted(str(p) for p in work.iterdir()), meta)
