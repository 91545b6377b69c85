"""The visual memory of thesis chapter 5, in one SQLite file (schema: ``docs/temporal.md``).

Five dimensions, from the lowest (image data) to the highest (symbols): region
``clusters``, ``points`` (interest points), ``plans`` (syntactic structures), ``graphs``
(mating feature graphs -- the dimension the thesis postponed) and ``names``. Each has its
comparison function (:mod:`.points` for the image dimensions, canonical text for plans,
graph isomorphism by the project's error-correcting subgraph matching for graphs, equality
for names); entries of one assembly are linked upward (cluster → points → plan → graph →
name), several lower entries may point to one higher one (a cluster of a rearranged
assembly and the first cluster both point to its interest points).

Recognition (:meth:`VisualMemory.recognize`) follows the procedure of 5.1: compute the
lowest kind of data and look for similar data in the lowest dimension; on a hit trace the
pointers to the highest dimension and stop; otherwise register it and go on with the next
step of processing, linking each new entry to the one registered below it.

The file is in WAL mode; every registration is one transaction, so a writer killed
mid-write leaves the file as it was before that transaction, and readers read while one
process writes.

>>> from baufix_kb.plans import parse_plan
>>> mem = VisualMemory(":memory:")
>>> regs = [{"id": 1, "label": "BOLT", "center": [10, 10], "features": {"head": [5, 10]},
...          "polygon": [[0, 5], [20, 5], [20, 15], [0, 15]]},
...         {"id": 2, "label": "CUBE", "center": [30, 10], "polygon": [[20, 0], [40, 0], [40, 20], [20, 20]]}]
>>> plan = parse_plan("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () ()")
>>> r = mem.recognize(regs, analyze=lambda: plan)
>>> r["hit"], r["analysed"], sorted(r["entries"])
(None, True, ['clusters', 'graphs', 'plans', 'points'])
>>> mem.name(r["entries"]["graphs"], "graphs", "SCHRAUBE")
'n1'
>>> r = mem.recognize(regs, analyze=lambda: 1 / 0)     # no new parse: the cluster is known
>>> r["hit"], r["name"], r["analysed"]
('clusters', 'SCHRAUBE', False)
"""
from __future__ import annotations

import json
import os
import sqlite3
import stat
import time
from contextlib import contextmanager
from pathlib import Path

from ernest.errors import InputError

from .points import CALIBRATED, cluster_vector, interest_points, same_cluster, vote

__all__ = ["VisualMemory", "parse_id", "DIMENSIONS", "PREFIX", "CALIBRATED", "FORMAT"]

FORMAT = "ernest-visual-memory"
SCHEMA_VERSION = 1
DIMENSIONS = ("clusters", "points", "plans", "graphs", "names")
PREFIX = {"clusters": "c", "points": "i", "plans": "s", "graphs": "g", "names": "n"}
UP = {"clusters": ("points_id", "points"), "points": ("plan_id", "plans"),
      "plans": ("graph_id", "graphs"), "graphs": ("name_id", "names")}

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS names (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS graphs (
    id INTEGER PRIMARY KEY, graph TEXT NOT NULL, vertices INTEGER NOT NULL, edges INTEGER NOT NULL,
    name_id INTEGER REFERENCES names(id), created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS plans (
    id INTEGER PRIMARY KEY, plan TEXT NOT NULL UNIQUE,
    graph_id INTEGER REFERENCES graphs(id), created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS points (
    id INTEGER PRIMARY KEY, points TEXT NOT NULL, n INTEGER NOT NULL,
    plan_id INTEGER REFERENCES plans(id), created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS clusters (
    id INTEGER PRIMARY KEY, vector TEXT NOT NULL, labels TEXT NOT NULL, source TEXT,
    points_id INTEGER REFERENCES points(id), created REAL NOT NULL)
"""
TABLES = ("meta", "names", "graphs", "plans", "points", "clusters")


def parse_id(text: str) -> tuple:
    """``"c12"`` → ("clusters", 12)."""
    for dim, p in PREFIX.items():
        if text[:1] == p and text[1:].isdigit():
            return dim, int(text[1:])
    raise InputError(f"not a memory entry id: {text!r} (c12, i3, s4, g5 or n1)")


class VisualMemory:
    """A visual memory in the SQLite file ``path`` (created if missing; ``":memory:"``)."""

    def __init__(self, path, create: bool = True, thresholds: dict | None = None):
        self.path = str(path)
        self.thresholds = thresholds
        if self.path != ":memory:":
            try:
                st = os.stat(self.path)
            except FileNotFoundError:
                st = None
                if not create:
                    raise InputError("no such memory file", self.path) from None
            except OSError as exc:
                raise InputError(f"cannot open: {exc.strerror or exc}", self.path) from None
            if st is not None and not stat.S_ISREG(st.st_mode):
                raise InputError("not a regular file, cannot use it as a visual memory", self.path)
            if st is not None and st.st_size:
                with open(self.path, "rb") as fh:
                    if fh.read(16) != b"SQLite format 3\x00":
                        raise InputError("not a visual memory (not an SQLite file); left unchanged", self.path)
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        try:
            self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=30)
            self._check_tables()
            if self.path != ":memory:":
                self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")
            self.conn.execute("PRAGMA foreign_keys=ON")
            with self.transaction():
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self.conn.execute(statement)
                row = self.conn.execute("SELECT value FROM meta WHERE key='format'").fetchone()
                if row is None:
                    self.conn.execute("INSERT INTO meta VALUES ('format', ?), ('schema_version', ?)",
                                      (FORMAT, str(SCHEMA_VERSION)))
                else:
                    v = self.conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
                    if row[0] != FORMAT or v is None or v[0] != str(SCHEMA_VERSION):
                        raise InputError("not a visual memory of this version; left unchanged", self.path)
        except sqlite3.DatabaseError as exc:
            raise InputError(f"not a visual memory: {exc}", self.path) from None
        self._cache = {}

    def _check_tables(self):
        tables = {n for (n,) in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type='table' AND name NOT LIKE 'sqlite_%'")}
        if tables and tables != set(TABLES):
            shown = ", ".join(sorted(tables)[:5])
            raise InputError(f"not a visual memory (it has the tables {shown}); left unchanged", self.path)
        if tables:
            row = self.conn.execute("SELECT value FROM meta WHERE key='format'").fetchone()
            if row is None or row[0] != FORMAT:
                raise InputError("not a visual memory (no format mark); left unchanged", self.path)

    def close(self):
        self.conn.close()

    @contextmanager
    def transaction(self):
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        self.conn.execute("COMMIT")

    def _rows(self, sql, args=()):
        try:
            return self.conn.execute(sql, args).fetchall()
        except sqlite3.DatabaseError as exc:
            raise InputError(f"cannot read the visual memory: {exc}", self.path) from None

    # -------------------------------------------------------------- the dimensions
    def count(self, dim: str) -> int:
        return self._rows(f"SELECT COUNT(*) FROM {dim}")[0][0]

    def _insert(self, dim: str, values: dict) -> int:
        values = dict(values, created=time.time())
        cols = ", ".join(values)
        marks = ", ".join("?" for _ in values)
        cur = self.conn.execute(f"INSERT INTO {dim} ({cols}) VALUES ({marks})", tuple(values.values()))
        return int(cur.lastrowid)

    def _link(self, dim: str, row: int, up: int | None):
        col, _ = UP[dim]
        self.conn.execute(f"UPDATE {dim} SET {col} = ? WHERE id = ?", (up, row))

    def trace(self, dim: str, row: int) -> dict:
        """The entries linked above ``dim``/``row``: {dimension: id}."""
        out = {dim: row}
        while dim in UP:
            col, up = UP[dim]
            r = self._rows(f"SELECT {col} FROM {dim} WHERE id = ?", (row,))
            if not r or r[0][0] is None:
                break
            dim, row = up, r[0][0]
            out[dim] = row
        return out

    def _find_cluster(self, v):
        for rid, vec in self._rows("SELECT id, vector FROM clusters ORDER BY id"):
            if same_cluster(v, json.loads(vec)):
                return rid
        return None

    def _find_points(self, P):
        n = len(P)
        for rid, text in self._rows("SELECT id, points FROM points WHERE n BETWEEN ? AND ? ORDER BY id",
                                    (int(0.7 * n), int(n / 0.7) + 1)):
            Q = [((x, y), t) for x, y, t in json.loads(text)]
            if vote(Q, P, self.thresholds)["same"]:
                return rid
        return None

    def _find_plan(self, text):
        r = self._rows("SELECT id FROM plans WHERE plan = ?", (text,))
        return r[0][0] if r else None

    def _find_graph(self, g):
        from ernest.matching import error_correcting_subgraph_match
        from ..mfg import MATCH_WEIGHTS, graph_from_json
        for rid, text, nv, ne in self._rows("SELECT id, graph, vertices, edges FROM graphs ORDER BY id"):
            if nv != g.number_of_nodes() or ne != g.number_of_edges():
                continue
            h = graph_from_json(json.loads(text))
            m = error_correcting_subgraph_match(h, g, weights=MATCH_WEIGHTS, max_nodes=200)
            if m is not None and m.exact and not m.partial:   # same size: isomorphic
                return rid
        return None

    # -------------------------------------------------------------- recognition (5.1)
    def recognize(self, regions: list, analyze=None, register: bool = True, source: str | None = None) -> dict:
        """The procedure of 5.1 for one cluster's regions. ``analyze()`` gives the plan (a
        parsed plan, or None) when analysis is needed. Returns {hit, entries, name, plan,
        analysed, steps}."""
        from ..mfg import graph_to_json, plan_to_graph
        from ..plans import format_plan
        steps, entries = [], {}
        labels = sorted(r["label"] for r in regions)
        v = cluster_vector(regions)
        hit = self._find_cluster(v)
        steps.append(("clusters", hit))
        if hit is not None:
            return self._report("clusters", hit, steps, analysed=False)
        with self.transaction():
            cid = self._insert("clusters", {"vector": json.dumps(v), "labels": json.dumps(labels),
                                            "source": source}) if register else None
        entries["clusters"] = cid
        P = interest_points(regions)
        hit = self._find_points(P) if P else None
        steps.append(("points", hit))
        if hit is not None:
            if cid is not None:
                with self.transaction():
                    self._link("clusters", cid, hit)
            return self._report("points", hit, steps, analysed=False, below=entries)
        with self.transaction():
            pid = self._insert("points", {"points": json.dumps([[x, y, t] for (x, y), t in P]),
                                          "n": len(P)}) if register else None
            if cid is not None:
                self._link("clusters", cid, pid)
        entries["points"] = pid
        plan = analyze() if analyze is not None else None
        if plan is None:
            return {"hit": None, "entries": entries, "name": None, "plan": None, "analysed": True,
                    "steps": steps}
        text = format_plan(plan)
        hit = self._find_plan(text)
        steps.append(("plans", hit))
        if hit is not None:
            if pid is not None:
                with self.transaction():
                    self._link("points", pid, hit)
            return self._report("plans", hit, steps, analysed=True, below=entries)
        g = plan_to_graph(plan)
        ghit = self._find_graph(g)
        steps.append(("graphs", ghit))
        with self.transaction():
            sid = self._insert("plans", {"plan": text}) if register else None
            if pid is not None:
                self._link("points", pid, sid)
            if ghit is None and register:
                ghit_new = self._insert("graphs", {"graph": json.dumps(graph_to_json(g)),
                                                   "vertices": g.number_of_nodes(),
                                                   "edges": g.number_of_edges()})
            else:
                ghit_new = None
            if sid is not None:
                self._link("plans", sid, ghit if ghit is not None else ghit_new)
        entries["plans"] = sid
        if ghit is not None:
            return self._report("graphs", ghit, steps, analysed=True, below=entries, plan=text)
        entries["graphs"] = ghit_new
        return {"hit": None, "entries": {k: v for k, v in entries.items() if v is not None},
                "name": None, "plan": text, "analysed": True, "steps": steps}

    def add(self, regions: list, plan=None, source: str | None = None) -> dict:
        """Store a cluster with the results of a full analysis (step 1 of 5.1): its cluster
        entry, interest points, plan and graph -- each found if the memory holds it already,
        else registered -- linked upward."""
        from ..mfg import graph_to_json, plan_to_graph
        from ..plans import format_plan
        labels = sorted(r["label"] for r in regions)
        v = cluster_vector(regions)
        P = interest_points(regions)
        steps = []
        with self.transaction():
            cid = self._insert("clusters", {"vector": json.dumps(v), "labels": json.dumps(labels),
                                            "source": source})
            pid = self._find_points(P) if P else None
            steps.append(("points", pid))
            if pid is None:
                pid = self._insert("points", {"points": json.dumps([[x, y, t] for (x, y), t in P]),
                                              "n": len(P)})
            self._link("clusters", cid, pid)
            text = None
            if plan is not None:
                text = format_plan(plan)
                sid = self._find_plan(text)
                steps.append(("plans", sid))
                if sid is None:
                    sid = self._insert("plans", {"plan": text})
                    g = plan_to_graph(plan)
                    gid = self._find_graph(g)
                    steps.append(("graphs", gid))
                    if gid is None:
                        gid = self._insert("graphs", {"graph": json.dumps(graph_to_json(g)),
                                                      "vertices": g.number_of_nodes(),
                                                      "edges": g.number_of_edges()})
                    self._link("plans", sid, gid)
                self._link("points", pid, sid)
        rep = self._report("clusters", cid, steps, analysed=True, plan=text)
        rep["hit"] = None
        return rep

    def _report(self, dim, row, steps, analysed, below=None, plan=None):
        up = self.trace(dim, row)
        entries = {k: v for k, v in (below or {}).items() if v is not None}
        entries.update(up)
        name = None
        if "names" in up:
            name = self._rows("SELECT name FROM names WHERE id = ?", (up["names"],))[0][0]
        if plan is None and "plans" in up:
            plan = self._rows("SELECT plan FROM plans WHERE id = ?", (up["plans"],))[0][0]
        return {"hit": dim, "entries": entries, "name": name, "plan": plan, "analysed": analysed,
                "steps": steps}

    # -------------------------------------------------------------- names, listing
    def name(self, row: int, dim: str, name: str) -> str:
        """Give the assembly of entry ``dim``/``row`` a name (stored at its graph; a name
        that exists already gets another prototype). Returns the name's id."""
        up = self.trace(dim, row)
        if "graphs" not in up:
            raise InputError(f"{PREFIX[dim]}{row}: no graph linked above it to name "
                             "(analyse the assembly first)")
        with self.transaction():
            r = self.conn.execute("SELECT id FROM names WHERE name = ?", (name,)).fetchone()
            nid = r[0] if r else self._insert("names", {"name": name})
            self._link("graphs", up["graphs"], nid)
        return f"n{nid}"

    def exists(self, dim: str, row: int) -> bool:
        return bool(self._rows(f"SELECT 1 FROM {dim} WHERE id = ?", (row,)))

    def entries(self) -> dict:
        out = {}
        for dim in DIMENSIONS:
            col = UP.get(dim, (None,))[0]
            sel = f"id, {col}" if col else "id, NULL"
            out[dim] = [{"id": f"{PREFIX[dim]}{rid}",
                         "up": None if up is None else f"{PREFIX[UP[dim][1]]}{up}"}
                        for rid, up in self._rows(f"SELECT {sel} FROM {dim} ORDER BY id")]
        return out

    def show(self, dim: str, row: int) -> dict:
        if not self.exists(dim, row):
            raise InputError(f"no memory entry {PREFIX[dim]}{row}")
        cols = [c[1] for c in self._rows(f"PRAGMA table_info({dim})")]
        values = dict(zip(cols, self._rows(f"SELECT * FROM {dim} WHERE id = ?", (row,))[0]))
        for k in ("vector", "labels", "points", "graph"):
            if k in values and isinstance(values[k], str):
                values[k] = json.loads(values[k])
        linked = {d: f"{PREFIX[d]}{i}" for d, i in self.trace(dim, row).items()}
        below = self._below(dim, row)
        return {"id": f"{PREFIX[dim]}{row}", "dimension": dim, "data": values, "linked_above": linked,
                "linked_below": below}

    def _below(self, dim, row) -> list:
        out = []
        for lower, (col, up) in UP.items():
            if up == dim:
                for (rid,) in self._rows(f"SELECT id FROM {lower} WHERE {col} = ? ORDER BY id", (row,)):
                    out.append(f"{PREFIX[lower]}{rid}")
                    out.extend(self._below(lower, rid))
        return out

    def integrity(self) -> str:
        return self._rows("PRAGMA integrity_check")[0][0]
