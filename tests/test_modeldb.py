"""The model database (baufix_kb.modeldb, 4.3.1) and the ``ernest db`` commands."""
import json
import sqlite3
import subprocess
import sys

import networkx as nx
import pytest

from ernest.cli import main
from ernest.errors import InputError
from ernest.matching import error_correcting_subgraph_match
from baufix_kb.mfg import MATCH_WEIGHTS, graph_to_json, plan_to_graph
from baufix_kb.modeldb import ModelDB, default_config
from baufix_kb.plans import parse_plan

FULL = ("ASSEMBLY(HighestLevel) BOLT3[red] ASSEMBLY(ComplexNut) BOLT2[red] ASSEMBLY(ComplexMisc) "
        "BOLT1[yellow] BAR1 () (BOLT1,a) () (BOLT2,a) () CUBE2[red] (BOLT1) () () () "
        "CUBE1[yellow] (BOLT2) () (BOLT3) ()")                      # Fig. 4.4 with colours
SUB = ("ASSEMBLY(HighestLevel) BOLT1[yellow] BAR1 () (BOLT1,a) () () () "
       "CUBE2[red] (BOLT1) () () ()")                                # its yellow-bolt part
RECOLOURED = FULL.replace("CUBE2[red]", "CUBE2[green]").replace("BOLT3[red]", "BOLT3[blue]")
OTHER = "ASSEMBLY(HighestLevel) BOLT1[green] RNUT1 (BOLT1)"


def graph(text):
    return plan_to_graph(parse_plan(text))


@pytest.fixture
def db(tmp_path):
    with ModelDB(tmp_path / "models.sqlite") as d:
        yield d


def test_relations(db):
    full, sub = db.add(graph(FULL), name="fig 4.4"), db.add(graph(SUB))
    other = db.add(graph(OTHER))
    ranked = db.recognize(graph(FULL))
    assert [(r.id, r.relation) for r in ranked[:2]] == [(full, "identical"), (sub, "contains")]
    assert ranked[0].name == "fig 4.4" and ranked[0].distance == 0
    ranked = db.recognize(graph(SUB))
    assert [(r.id, r.relation) for r in ranked[:2]] == [(sub, "identical"), (full, "subassembly of")]
    # the recoloured assembly is similar to the full one: distance as computed by the matcher
    ranked = db.recognize(graph(RECOLOURED))
    want = {m.id: error_correcting_subgraph_match(m.graph, graph(RECOLOURED),
                                                  weights=MATCH_WEIGHTS).distance
            for m in db.models()}
    assert all(r.relation == "similar" for r in ranked)
    assert [(r.id, r.distance) for r in ranked] == sorted(want.items(), key=lambda t: (t[1], t[0]))
    assert ranked[0].id in (full, sub) and ranked[0].distance > 0
    assert other in [r.id for r in ranked]


def test_recognition_sees_every_change(db, tmp_path):
    """The models read for recognition are kept between calls, but never outlive a change:
    this connection's additions and names, and another connection's commits."""
    full = db.add(graph(FULL))
    assert [r.relation for r in db.recognize(graph(SUB))] == ["subassembly of"]
    sub = db.add(graph(SUB))
    assert [(r.id, r.relation) for r in db.recognize(graph(SUB))] == \
        [(sub, "identical"), (full, "subassembly of")]
    db.name(sub, "yellow part")
    assert db.recognize(graph(SUB))[0].name == "yellow part"
    with ModelDB(tmp_path / "models.sqlite") as other:   # a second writer
        other_id = other.add(graph(OTHER))
        other.name(full, "renamed elsewhere")
    ranked = db.recognize(graph(OTHER))
    assert ranked[0].id == other_id and ranked[0].relation == "identical"
    assert {r.id: r.name for r in db.recognize(graph(SUB))}[full] == "renamed elsewhere"


def test_top_k_with_bounds_matches_exhaustive(db):
    plans = [FULL, SUB, RECOLOURED, OTHER,
             "ASSEMBLY(HighestLevel) BOLT1[red] CUBE1[yellow] (BOLT1) () () ()",
             "ASSEMBLY(HighestLevel) BOLT1[red] BAR1 (BOLT1,a) () () RNUT1 (BOLT1)"]
    for text in plans:
        db.add(graph(text))
    probe = graph(FULL.replace("BOLT1[yellow]", "BOLT1[red]"))
    every = sorted((error_correcting_subgraph_match(m.graph, probe, weights=MATCH_WEIGHTS).distance,
                    m.id) for m in db.models())
    for top in (1, 2, 3, 6):
        got = [(r.distance, r.id) for r in db.recognize(probe, top=top)]
        assert [d for d, _ in got] == [d for d, _ in every[:top]]
    assert all(r.distance <= 2 for r in db.recognize(probe, max_distance=2))


def test_learn_and_name(db):
    learned, r = db.learn(graph(FULL), name="first")
    assert learned and r.id == 1
    learned, r = db.learn(graph(FULL))
    assert not learned and r.relation == "identical" and r.name == "first"
    learned, r = db.learn(graph(RECOLOURED))           # not identical: a new model
    assert learned and r.id == 2
    learned, r = db.learn(graph(SUB))                  # a subassembly is a new assembly too
    assert learned and r.id == 3
    d = error_correcting_subgraph_match(graph(FULL), graph(FULL.replace("BOLT3[red]", "BOLT3[green]")),
                                        weights=MATCH_WEIGHTS).distance
    learned, r = db.learn(graph(FULL.replace("BOLT3[red]", "BOLT3[green]")), threshold=d)
    assert not learned and r.relation == "similar" and r.distance == d
    db.name(2, "recoloured")
    assert [(m.id, m.name) for m in db.models()] == [(1, "first"), (2, "recoloured"), (3, None)]
    with pytest.raises(InputError):
        db.name(99, "x")


def test_transactions_roll_back_and_survive_a_crash(tmp_path):
    path = tmp_path / "m.sqlite"
    with ModelDB(path) as db:
        db.add(graph(FULL))
        with pytest.raises(RuntimeError):
            with db._transaction() as conn:
                db._insert(conn, graph(SUB), "half", None)
                raise RuntimeError("crash")
        assert len(db) == 1
    script = (
        "import os, sys\n"
        "from baufix_kb.modeldb import ModelDB\n"
        "from baufix_kb.mfg import plan_to_graph\n"
        "from baufix_kb.plans import parse_plan\n"
        "db = ModelDB(sys.argv[1])\n"
        f"db.add(plan_to_graph(parse_plan({SUB!r})), name='committed')\n"
        "tx = db._transaction(); conn = tx.__enter__()\n"
        f"db._insert(conn, plan_to_graph(parse_plan({OTHER!r})), 'lost', None)\n"
        "os._exit(1)\n")
    out = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True, text=True)
    assert out.returncode == 1, out.stderr
    with ModelDB(path) as db:
        assert [m.name for m in db.models()] == [None, "committed"]
        assert db.conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_not_a_database(tmp_path):
    bad = tmp_path / "bad.sqlite"
    bad.write_text("this is not sqlite " * 100)
    with pytest.raises(InputError) as exc:
        ModelDB(bad)
    assert str(bad) in str(exc.value)


def test_cli(tmp_path, capsys):
    plan = tmp_path / "full.txt"
    plan.write_text(FULL + "\n")
    sub = tmp_path / "sub.txt"
    sub.write_text(SUB + "\n")
    gjson = tmp_path / "sub.json"
    gjson.write_text(json.dumps(graph_to_json(graph(SUB))))
    db = str(tmp_path / "db.sqlite")
    assert main(["db", "add", str(plan), "--db", db, "--name", "fig 4.4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"version": 1, "id": 1, "name": "fig 4.4"}
    assert main(["db", "learn", str(gjson), "--db", db, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["learned"] and out["id"] == 2
    assert main(["db", "learn", str(sub), "--db", db]) == 0
    assert "recognised model 2: identical" in capsys.readouterr().out
    assert main(["db", "recognize", str(sub), "--db", db, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [(m["id"], m["relation"]) for m in out["matches"]] == [(2, "identical"), (1, "subassembly of")]
    assert main(["db", "name", "2", "yellow bolt part", "--db", db]) == 0
    capsys.readouterr()
    assert main(["db", "list", "--db", db, "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["models"]
    assert [(m["id"], m["name"]) for m in listed] == [(1, "fig 4.4"), (2, "yellow bolt part")]
    # errors: one line, exit 2
    assert main(["db", "name", "7", "x", "--db", db]) == 2
    assert main(["db", "add", str(tmp_path / "missing.txt"), "--db", db]) == 2
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    assert main(["db", "learn", str(empty), "--db", db]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "missing.txt" in err[1] and "empty.txt" in err[2]
    # an empty database recognises nothing: exit 1
    assert main(["db", "recognize", str(sub), "--db", str(tmp_path / "new.sqlite")]) == 1


def test_different_plans_of_one_assembly_are_one_model(db):
    from pathlib import Path
    from baufix_kb.graphs import read_graph
    plans = Path(__file__).resolve().parent.parent / "examples" / "baufix" / "plans"
    for stem in ("fig2-1-structure", "fig3-1b-structure"):
        files = sorted(plans.glob(f"{stem}-*.txt"))
        assert len(files) == 5
        outcomes = [db.learn(read_graph(f)) for f in files]
        assert outcomes[0][0] and not any(learned for learned, _ in outcomes[1:])
        assert {r.id for _, r in outcomes} == {outcomes[0][1].id}
    assert len(db) == 2


def test_colour_weight_zero_makes_recoloured_assemblies_identical(db):
    # Table 4.1 / 4.3.1: colour differences are errors only as long as colour has a weight
    from ernest.matchconfig import MatchConfig
    full = db.add(graph(FULL))
    assert db.recognize(graph(RECOLOURED))[0].relation == "similar"
    colourblind = MatchConfig(weights={"xy": 0, "color": 0})
    best = db.recognize(graph(RECOLOURED), colourblind)[0]
    assert (best.id, best.relation, best.distance) == (full, "identical", 0.0)


def test_default_path_in_user_data_dir(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert main(["db", "list", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"version": 1, "models": []}
    assert (tmp_path / "data" / "ernest" / "models.sqlite").exists()


def _random_graph(rng, n):
    g = nx.DiGraph()
    for i in range(n):
        g.add_node(f"v{i}", feature=rng.choice("HB"), object=rng.choice("XY"),
                   color=rng.choice("rg"))
    for i in range(n):
        for j in range(n):
            if i != j and rng.random() < 0.35:
                g.add_edge(f"v{i}", f"v{j}", relation=rng.choice("ab"))
    return g


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("free_insertion", [False, True])
def test_ranking_equals_brute_force(seed, free_insertion):
    """Bounds first, exact distances only where a model can still enter the top k: the
    ranking equals brute force (every partial injection) over small random databases;
    with a node budget every reported interval still holds the true distance. Free edge
    insertion: distance 0 no longer means an induced subgraph, so a failed VF2 test must
    not raise a model's bound."""
    import dataclasses
    import random
    from ernest.matching import EditCosts, brute_force_subgraph_match
    rng = random.Random(seed)
    db = ModelDB(":memory:")
    for _ in range(8):
        db.add(_random_graph(rng, rng.randint(1, 4)))
    probe = _random_graph(rng, rng.randint(2, 5))
    config = default_config()
    if free_insertion:
        config = dataclasses.replace(config, costs=EditCosts(edge_insertion=0.0))
    truth = {m.id: brute_force_subgraph_match(m.graph, probe, **config.options())
             for m in db.models()}
    for top in (1, 3, 8):
        ranked = db.recognize(probe, config, top=top)
        assert len(ranked) == min(top, len(truth))
        for r in ranked:
            assert r.exact and r.lower_bound == r.distance
            assert r.distance == (0.0 if r.relation != "similar" else truth[r.id])
        # the same distances as brute force (models tied at the cut may be others)
        similar = [r.distance for r in ranked if r.relation == "similar"]
        others = sorted(d for i, d in truth.items()
                        if i not in {r.id for r in ranked if r.relation != "similar"})
        assert similar == others[:len(similar)]
        for r in db.recognize(probe, config, top=top, max_nodes=2):
            if r.relation == "similar":
                assert r.lower_bound - 1e-9 <= truth[r.id] <= r.distance + 1e-9
                assert r.exact == (not r.partial)
    limited = db.recognize(probe, config, top=8, max_distance=2)
    assert all(r.distance <= 2 for r in limited)
    assert {r.id for r in limited if r.relation == "similar"} == \
        {i for i, d in truth.items() if d <= 2} - {r.id for r in limited if r.relation != "similar"}


def _assembly_graph(bolts, seed):
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    return plan_to_graph(parse_plan(assembly_plan(random_assembly(bolts, seed=seed))))


def test_ranking_of_assemblies_equals_exhaustive_matching(db):
    """Assemblies whose distances need several searches each (a model is searched at its
    bound, then again at the raised bound): the distances equal those of matching every
    model, where those searches are proven enough to decide the top k."""
    models = [_assembly_graph(2 + k % 2, 500 + k) for k in range(12)]
    for g in models:
        db.add(g)
    probe = _assembly_graph(5, 7)
    every = [error_correcting_subgraph_match(m, probe, weights=MATCH_WEIGHTS, max_nodes=3000)
             for m in models]
    exact = sorted(r.distance for r in every if not r.partial)
    unproven = min([r.lower_bound for r in every if r.partial], default=float("inf"))
    for top in (1, 3, 5):
        assert exact[top - 1] <= unproven  # the oracle decides this top
        ranked = db.recognize(probe, top=top)
        assert all(r.relation == "similar" and r.exact for r in ranked)
        assert [r.distance for r in ranked] == exact[:top]


def test_node_budget_is_per_model_over_all_its_searches(db, monkeypatch):
    """A model searched more than once (at rising bounds) gets what is left of its node
    budget each time, never the whole budget again."""
    from ernest.matching import MatchProblem
    for k in range(8):
        db.add(_assembly_graph(2 + k % 2, 500 + k))
    calls = []
    match = MatchProblem.match

    def recording(self, **kwargs):
        calls.append((id(self), self.nodes, kwargs["max_nodes"]))
        return match(self, **kwargs)

    monkeypatch.setattr(MatchProblem, "match", recording)
    db.recognize(_assembly_graph(5, 7), top=5, max_nodes=40)
    assert len({c[0] for c in calls}) < len(calls)  # some model was searched again
    for _, spent, allowed in calls:
        assert allowed == max(0, 40 - spent)


def test_cli_recognize_reports_budget(tmp_path, capsys):
    """``--max-nodes`` reaches the search: with one node an unrelated model is cut short
    and reported with a lower bound and ``exact: false``."""
    db = str(tmp_path / "m.sqlite")
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text(FULL)
    b.write_text(OTHER)
    assert main(["db", "add", str(b), "--db", db]) == 0
    capsys.readouterr()
    assert main(["db", "recognize", str(a), "--db", db, "--json", "--max-nodes", "1"]) == 0
    (m,) = json.loads(capsys.readouterr().out)["matches"]
    assert m["relation"] == "similar" and m["lower_bound"] <= m["distance"]
    assert m["exact"] is (not m["partial"])
    assert main(["db", "recognize", str(a), "--db", db, "--json"]) == 0
    (full,) = json.loads(capsys.readouterr().out)["matches"]
    assert full["exact"] and full["lower_bound"] == full["distance"] <= m["distance"]


# --------------------------------------------------------------------------- summaries
def _v1_database(path, graphs):
    """A database as schema version 1 wrote it (no summaries table)."""
    with sqlite3.connect(path) as conn:
        conn.executescript(
            "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
            "CREATE TABLE models (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT, "
            "graph TEXT NOT NULL, vertices INTEGER NOT NULL, edges INTEGER NOT NULL, "
            "source TEXT, created TEXT NOT NULL);"
            "INSERT INTO meta VALUES ('schema_version', '1');")
        for g in graphs:
            conn.execute("INSERT INTO models (name, graph, vertices, edges, created) "
                         "VALUES (NULL, ?, ?, ?, 'then')",
                         (json.dumps(graph_to_json(g), sort_keys=True), len(g),
                          g.number_of_edges()))


def _ranking(db, g):
    return [(r.id, r.relation, r.distance) for r in db.recognize(g, default_config(), top=10)]


def test_summaries_give_what_the_graphs_give():
    import doctest
    from baufix_kb import modeldb
    from baufix_kb.generate import random_assembly
    from baufix_kb.andor import assembly_plan
    assert doctest.testmod(modeldb).failed == 0
    odd = nx.DiGraph()
    odd.add_node("a", object="BOLT", holes=3, xy=[1.0, 2.0], extra={"k": 1})
    odd.add_node("b", object="BAR", holes=None, flag=True)
    odd.add_edge("a", "b", relation="CHAIN", w=[1])
    graphs = [graph(FULL), graph(SUB), odd] + [
        plan_to_graph(parse_plan(assembly_plan(random_assembly(b, seed=s))))
        for b, s in ((2, 1), (5, 2), (8, 3))]
    config = default_config()
    for g in graphs:
        data = json.loads(json.dumps(graph_to_json(g), sort_keys=True))
        plain = modeldb._Stored(1, None, data)
        summed = modeldb._Stored(1, None, text=json.dumps(data),
                                 summary=modeldb._summary_read(
                                     json.dumps(modeldb.graph_summary(data))))
        assert summed.number_of_nodes() == len(g) and summed.number_of_edges() == g.number_of_edges()
        assert summed.max_degree() == plain.max_degree()
        for vertices in (True, False):
            assert summed.keys(vertices) == plain.keys(vertices)
        scalar = ([], ["object"], ["object", "holes", "color", "flag"])
        for names in scalar + (["xy"], ["extra", "id"]):
            for enames in ([], ["relation"]) + ((["w"],) if names not in scalar else ()):
                assert summed.signatures(names, enames) == plain.signatures(names, enames)
                if names in scalar:  # the summary was enough: the graph not parsed
                    assert summed._text is not None
        assert summed.graph.nodes(data=True) == plain.graph.nodes(data=True)


def test_version_1_database_gains_summaries(tmp_path):
    path = tmp_path / "old.sqlite"
    graphs = [graph(FULL), graph(SUB), graph(OTHER)]
    _v1_database(path, graphs)
    fresh = tmp_path / "new.sqlite"
    with ModelDB(fresh) as db:
        for g in graphs:
            db.add(g)
        want = [_ranking(db, g) for g in graphs]
        assert db.conn.execute("SELECT COUNT(*) FROM summaries").fetchone()[0] == 3
    with ModelDB(path) as db:
        assert db.conn.execute("SELECT value FROM meta").fetchone()[0] == "2"
        assert [_ranking(db, g) for g in graphs] == want   # computed, and written back
        assert db.conn.execute("SELECT COUNT(*) FROM summaries").fetchone()[0] == 3
    with ModelDB(path) as db:                                # read from the summaries
        assert [_ranking(db, g) for g in graphs] == want
        assert all(m._text is not None or m._data is not None for m in db._stored())


def test_changed_or_damaged_summary_is_recomputed(tmp_path):
    path = tmp_path / "m.sqlite"
    with ModelDB(path) as db:
        db.add(graph(SUB))
        db.add(graph(OTHER))
        assert _ranking(db, graph(SUB))[0] == (1, "identical", 0.0)
    with sqlite3.connect(path) as conn:   # another program changes a graph, not its summary
        conn.execute("UPDATE models SET graph = ? WHERE id = 1",
                     (json.dumps(graph_to_json(graph(FULL)), sort_keys=True),))
        conn.execute("UPDATE summaries SET summary = 'damaged' WHERE id = 2")
    with ModelDB(path) as db:
        ranked = _ranking(db, graph(SUB))
        assert ranked[0] == (1, "subassembly of", 0.0)
        assert _ranking(db, graph(OTHER))[0] == (2, "identical", 0.0)
        fixed = db.conn.execute("SELECT summary FROM summaries WHERE id = 2").fetchone()[0]
        assert json.loads(fixed)["vertices"] == len(graph(OTHER))
