"""The visual memory (thesis chapter 5): comparison functions, the procedure of 5.1, the
SQLite file under kill -9 and concurrent readers, bad files."""
import json
import os
import signal
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from baufix_kb.plans import parse_plan
from baufix_kb.temporal.memory import VisualMemory
from baufix_kb.temporal.points import (cluster_vector, gradient_descent_match, hausdorff_match,
                                       interest_points, same_cluster, type_count_match, vote)
from ernest.cli import main
from ernest.errors import InputError
from cli_schemas import check_schema

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIG321 = ("ASSEMBLY(HighestLevel) BOLT1[orange] RING1 (BOLT1) BAR1 (BOLT1,a) () () "
          "ASSEMBLY(ComplexNut) BOLT2[blue] CUBE1 (BOLT2) () (BOLT1) ()")


def cluster_of(plan, seed):
    from baufix_kb.vision import render_scene, truth_to_regions
    _img, truth = render_scene([plan], seed=seed, loose=0)
    d = truth_to_regions(truth)
    by = {str(r["id"]): r for r in d["regions"]}
    return [by[str(i)] for i in max(d["clusters"], key=len)]


def test_cluster_rule_is_thirty_percent_of_the_larger_value():
    assert same_cluster([10, 3, 0.5, 0.5], [7, 3, 0.5, 0.5])        # 3 <= 0.3 * 10
    assert not same_cluster([10, 3, 0.5, 0.5], [6.9, 3, 0.5, 0.5])
    assert not same_cluster([10, 3, 0.5, 0.5], [10, 3, 0.5, 0.34])


def test_point_cues_on_a_moved_turned_scaled_copy_and_on_other_types():
    rng = np.random.default_rng(0)
    P = [((float(x), float(y)), t) for (x, y), t in zip(rng.uniform(0, 100, (12, 2)),
                                                        ["BOLT-HEAD", "BAR-HOLE", "CUBE-CENTER"] * 4)]
    c, s = np.cos(0.7) * 1.8, np.sin(0.7) * 1.8
    Q = [((c * x - s * y + 40, s * x + c * y - 7), t) for (x, y), t in P[:-1]]   # one point missing
    assert gradient_descent_match(P, Q)[0] and hausdorff_match(P, Q)[0] and type_count_match(P, Q)[0]
    R = [((x, y), "RING-HOLE") for (x, y), _t in P]
    assert not type_count_match(P, R)[0] and not hausdorff_match(P, R)[0]
    assert not vote(P, R)["same"]
    assert type_count_match(P, P[:9])[1] == 1.0


def test_interest_points_of_a_rendered_cluster():
    regs = cluster_of(FIG321, 1)
    P = interest_points(regs)
    types = sorted(t for _xy, t in P)
    assert types == ["BAR-HOLE"] * 3 + ["BOLT-HEAD"] * 2 + ["CUBE-CENTER", "RING-HOLE"]
    assert cluster_vector(regs)[:2] == [5.0, 4.0]


def test_recognition_follows_the_procedure_of_5_1():
    mem = VisualMemory(":memory:")
    plan = parse_plan(FIG321)
    calls = []

    def analyze():
        calls.append(1)
        return plan
    a, b = cluster_of(FIG321, 1), cluster_of(FIG321, 2)
    r = mem.recognize(a, analyze=analyze)
    assert r["hit"] is None and calls == [1] and set(r["entries"]) == {"clusters", "points", "plans", "graphs"}
    mem.name(r["entries"]["clusters"], "clusters", "HECK")
    # the same cluster again: a hit in the lowest dimension, no parse
    r = mem.recognize(a, analyze=analyze)
    assert (r["hit"], r["name"], calls) == ("clusters", "HECK", [1])
    # another view: found at the cluster or the interest points, still no new parse
    r = mem.recognize(b, analyze=analyze)
    assert r["hit"] in ("clusters", "points") and r["name"] == "HECK" and calls == [1]
    # a different assembly is registered and analysed
    other = "ASSEMBLY(HighestLevel) BOLT1[red] CUBE1[yellow] (BOLT1) () () ()"
    r = mem.recognize(cluster_of(other, 3), analyze=lambda: parse_plan(other))
    assert r["hit"] is None and r["name"] is None and r["analysed"]


def test_cli_flow_and_bad_files(tmp_path, capsys):
    from baufix_kb.vision import render_scene
    from baufix_kb.vision.imageio import write_image
    img, _t = render_scene([FIG321], seed=3, loose=1)
    path = tmp_path / "a.png"
    write_image(str(path), img)
    mem = tmp_path / "m.sqlite"
    assert main(["memory", "add", str(path), "--memory", str(mem), "--json"]) == 0
    added = check_schema("memory-add", json.loads(capsys.readouterr().out))["added"]
    assert len(added) == 1 and added[0]["plan"]
    assert main(["memory", "name", added[0]["entries"]["plans"], "HECK", "--memory", str(mem), "--json"]) == 0
    assert check_schema("memory-name", json.loads(capsys.readouterr().out))["id"] == "n1"
    assert main(["memory", "recognize", str(path), "--memory", str(mem), "--json"]) == 0
    (rec,) = check_schema("memory-recognize", json.loads(capsys.readouterr().out))["recognized"]
    assert rec["hit"] == "clusters" and rec["name"] == "HECK" and not rec["analysed"]
    assert main(["memory", "list", "--memory", str(mem), "--json"]) == 0
    dims = check_schema("memory-list", json.loads(capsys.readouterr().out))["dimensions"]
    assert [len(dims[d]) for d in ("clusters", "points", "plans", "graphs", "names")] == [1, 1, 1, 1, 1]
    assert main(["memory", "show", "n1", "--memory", str(mem), "--json"]) == 0
    assert check_schema("memory-show", json.loads(capsys.readouterr().out))["linked_below"] == \
        ["g1", "s1", "i1", "c1"]
    # bad files: one line, exit 2, nothing changed
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database at all" * 10)
    foreign = tmp_path / "foreign.sqlite"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE users (name TEXT)")
    con.commit()
    con.close()
    before = foreign.read_bytes()
    for bad in (junk, foreign):
        assert main(["memory", "list", "--memory", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(bad) in err[0] and "not a visual memory" in err[0]
    assert foreign.read_bytes() == before
    assert main(["memory", "show", "c99", "--memory", str(mem)]) == 2
    assert main(["memory", "list", "--memory", str(tmp_path / "missing.sqlite")]) == 2
    capsys.readouterr()


WRITER = r"""
import sys
from baufix_kb.temporal.memory import VisualMemory
m = VisualMemory(sys.argv[1])
k = 0
while True:
    k += 1
    regs = [{"id": 1, "label": "BOLT", "center": [k % 97, 3], "features": {"head": [k % 97, 1]},
             "polygon": [[0, 0], [4 + k % 50, 0], [4 + k % 50, 6], [0, 6]]}] + \
           [{"id": 2 + j, "label": "BAR", "center": [j * 9, 9],
             "features": {"hole_positions": [[j * 9 + q, 9] for q in range(k % 5 + 1)]},
             "polygon": [[j * 9, 8], [j * 9 + 8, 8], [j * 9 + 8, 10 + k % 7], [j * 9, 10 + k % 7]]}
            for j in range(k % 9 + 1)]
    m.add(regs, None, source=f"w{k}")
    print(k, flush=True)
"""

READER = r"""
import sys
from baufix_kb.temporal.memory import VisualMemory
last = 0
for _ in range(int(sys.argv[2])):
    m = VisualMemory(sys.argv[1], create=False)
    e = m.entries()
    n = len(e["clusters"])
    assert n >= last, (n, last)
    assert all(c["up"] is not None for c in e["clusters"])
    last = n
    m.close()
print(last, flush=True)
"""


def _py(code, *args):
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def test_survives_kill_9_and_serves_readers_while_writing(tmp_path):
    path = tmp_path / "mem.sqlite"
    VisualMemory(path).close()
    w = _py(WRITER, path)
    try:
        assert int(w.stdout.readline()) == 1                   # the writer is writing
        readers = [_py(READER, path, 12) for _ in range(2)]
        for r in readers:
            out, err = r.communicate(timeout=120)
            assert r.returncode == 0, err
            assert int(out) >= 1
        for _ in range(20):                                      # more commits, then kill -9
            w.stdout.readline()
        w.send_signal(signal.SIGKILL)
        w.wait(timeout=30)
    finally:
        if w.poll() is None:
            w.kill()
    m = VisualMemory(path, create=False)
    assert m.integrity() == "ok"
    e = m.entries()
    assert len(e["clusters"]) >= 21
    assert all(c["up"] is not None for c in e["clusters"])    # no half-written registration
    m.close()


def test_doctests():
    import doctest
    from baufix_kb.temporal import memory, points
    for mod in (memory, points):
        assert doctest.testmod(mod).failed == 0, mod.__name__


def test_analyze_with_memory_does_not_parse_a_known_cluster_again(tmp_path, capsys):
    from baufix_kb.vision import render_scene
    from baufix_kb.vision.imageio import write_image
    img, _t = render_scene([FIG321], seed=3, loose=1)
    path = tmp_path / "a.png"
    write_image(str(path), img)
    mem = tmp_path / "m.sqlite"
    assert main(["analyze", str(path), "--kb", "baufix", "--memory", str(mem), "--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    (found,) = [c for c in first["clusters"] if c["assemblies"]]
    assert [m["hit"] for m in first["memory"]] == [None]
    # exit 0: no cluster was parsed, but the assembly recalled from the memory counts
    assert main(["analyze", str(path), "--kb", "baufix", "--memory", str(mem), "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert found["index"] not in [c["index"] for c in second["clusters"]]      # not analysed
    (m,) = second["memory"]
    assert m["hit"] == "clusters" and m["cluster"] == found["index"]
    assert m["plan"] == found["assemblies"][0]["plan"]
    bad = tmp_path / "junk.sqlite"
    bad.write_text("no database")
    assert main(["analyze", str(path), "--kb", "baufix", "--memory", str(bad)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
