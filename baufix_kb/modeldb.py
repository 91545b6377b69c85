"""A database of assembly models: recognition by graph matching and autonomous learning.

Bauckhage (2002), 4.3.1: mating feature graphs derived from plans are matched against a
database of known graphs; an input that matches none is inserted as a new model ("an
autonomously learning vision system"), and names can be given to models later.

Storage is SQLite (schema in ``docs/matching.md``); every write is one transaction, so a crash
mid-write loses nothing that was committed. Recognition ranks the models by their relation
to the input:

``identical``
    the model is isomorphic to the input (distance 0);
``subassembly of``
    the input is isomorphic to an induced subgraph of the model (the input is a subassembly
    of the model);
``contains``
    the model is isomorphic to an induced subgraph of the input (the input contains the
    model);
``similar``
    otherwise, with the subgraph distance of the model to the input (error-correcting
    subgraph isomorphism, 4.3).

Examples
--------
>>> from baufix_kb.plans import parse_plan
>>> from baufix_kb.mfg import plan_to_graph
>>> db = ModelDB(":memory:")
>>> g = plan_to_graph(parse_plan("ASSEMBLY(HighestLevel) BOLT1[red] CUBE1[yellow] (BOLT1) () () ()"))
>>> db.add(g, name="red bolt in yellow cube")
1
>>> [(m.id, m.relation, m.distance) for m in db.recognize(g)]
[(1, 'identical', 0.0)]
"""
from __future__ import annotations

import json
import math
import os
import sqlite3
import stat
import time
import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx

from ernest.errors import InputError
from ernest.textfiles import loads_json
from ernest.matchconfig import MatchConfig

from .mfg import MATCH_WEIGHTS, graph_from_json, graph_to_json

# ernest.matching (numpy, scipy.optimize) and the JSON Schema checks are imported where they
# are needed: ``ernest db add``, ``name`` and ``list`` do without them (start-up cost).

__all__ = ["ModelDB", "Model", "Recognition", "default_db_path", "default_config",
           "RELATIONS_ORDER", "DEFAULT_MAX_NODES"]

SCHEMA_VERSION = 2
#: Search nodes per model that ``ernest db recognize`` and ``db learn`` allow by default
#: (``--max-nodes``): enough for every related model, a fraction of a second for an
#: unrelated one, whose exact distance can take minutes.
DEFAULT_MAX_NODES = 100
RELATIONS_ORDER = ("identical", "subassembly of", "contains", "similar")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS models (
    id       INTEGER PRIMARY KEY AUTOINCREMENT,
    name     TEXT,
    graph    TEXT NOT NULL,
    vertices INTEGER NOT NULL,
    edges    INTEGER NOT NULL,
    source   TEXT,
    created  TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS summaries (
    id       INTEGER PRIMARY KEY,
    checksum INTEGER NOT NULL,
    summary  TEXT NOT NULL
);
"""

#: The columns of each table (name, declared type), as :data:`_SCHEMA` creates them.
_COLUMNS = {"meta": [("key", "TEXT"), ("value", "TEXT")],
            "models": [("id", "INTEGER"), ("name", "TEXT"), ("graph", "TEXT"),
                       ("vertices", "INTEGER"), ("edges", "INTEGER"), ("source", "TEXT"),
                       ("created", "TEXT")],
            "summaries": [("id", "INTEGER"), ("checksum", "INTEGER"), ("summary", "TEXT")]}
#: The tables of schema version 1 (opening such a database adds ``summaries``).
_TABLES_V1 = {"meta", "models"}
#: How long a write waits for another connection's lock (seconds).
BUSY_SECONDS = 30
#: Model ids are SQLite integers: 1 .. 2**63 - 1.
MAX_ID = 2 ** 63 - 1


def default_db_path() -> Path:
    """``models.sqlite`` in the user data directory (``platformdirs.user_data_dir('ernest')``)."""
    import platformdirs
    return Path(platformdirs.user_data_dir("ernest")) / "models.sqlite"


def default_config() -> MatchConfig:
    """The thesis' costs (1, 1, 10) and weights (1; image coordinates 0)."""
    return MatchConfig(weights=dict(MATCH_WEIGHTS))


@dataclass
class Model:
    """A stored model: its id, name (or None), graph and where it came from."""

    id: int
    name: str | None
    graph: nx.DiGraph
    source: str | None = None
    created: str | None = None

    def to_dict(self) -> dict:
        return {"id": self.id, "name": self.name, "vertices": self.graph.number_of_nodes(),
                "edges": self.graph.number_of_edges(), "source": self.source,
                "created": self.created}


@dataclass
class Recognition:
    """One model's relation to an input graph."""

    id: int
    name: str | None
    relation: str
    distance: float
    mapping: dict = field(default_factory=dict)
    partial: bool = False
    lower_bound: float | None = None

    def __post_init__(self):
        if self.lower_bound is None:
            self.lower_bound = self.distance

    @property
    def exact(self) -> bool:
        """True if ``distance`` is proven (no budget cut the search short)."""
        return not self.partial

    def to_dict(self) -> dict:
        return {"id": self.id, "name": self.name, "relation": self.relation,
                "distance": self.distance, "lower_bound": self.lower_bound,
                "exact": self.exact, "mapping": self.mapping, "partial": self.partial}


def _names(graphs, vertices: bool, config: MatchConfig, extra=()) -> list:
    from ernest.matching import _weight
    weights = config.weights if vertices else config.edge_weights
    names = set(extra)
    for g in graphs:
        if isinstance(g, _Stored):  # a stored model: the keys of its node-link dicts
            names |= g.keys(vertices)
            continue
        for *_, d in (g.nodes(data=True) if vertices else g.edges(data=True)):
            names.update(d)
    return [a for a in sorted(names, key=str) if _weight(weights, a, config.default_weight)]


_SCALARS = (str, int, float, bool, type(None))


def _label(d, names, hashable) -> tuple:
    out = []
    for a in names:
        v = d.get(a)
        out.append(v if type(v) in _SCALARS else hashable(v))
    return tuple(out)


def _signatures(g, vnames, enames) -> tuple[Counter, Counter]:
    """Multisets of the vertex and edge labels (weighted components only)."""
    from ernest.matching import _hashable
    if isinstance(g, _Stored):
        return g.signatures(vnames, enames)
    return _graph_signatures(g, vnames, enames, _hashable)


def _graph_signatures(g, vnames, enames, _hashable):
    data = getattr(g, "data", None)
    if data is not None:       # a stored model: its node-link dicts as they are
        v = _label_counts(data["nodes"], vnames, ("id",))
        e = _label_counts(data["edges"], enames, ("source", "target"))
        if v is not None and e is not None:
            return v, e
    v = Counter(_label(d, vnames, _hashable) for _, d in g.nodes(data=True))
    e = Counter(_label(d, enames, _hashable) for *_, d in g.edges(data=True))
    return v, e


def _label_counts(items, names, keys) -> Counter | None:
    """The multiset of the labels of node-link dicts, or None where a name is one of the
    dicts' own ``keys`` or a value is not a scalar (the general path handles those)."""
    if any(k in names for k in keys):
        return None
    labels = [tuple(map(d.get, names)) for d in items]
    if not all(type(x) in _SCALARS for t in labels for x in t):
        return None
    return Counter(labels)


def _within(a: Counter, b: Counter) -> bool:
    return all(b[k] >= v for k, v in a.items())


def _excess_cost(model_sig: Counter, input_sig: Counter, names, weights, default_weight,
                 ceiling: float) -> float:
    """Lower bound of what the model's labels without an equal partner in the input cost:
    each at least the cheapest substitution towards an input label (or ``ceiling``, the
    price of getting rid of it otherwise)."""
    from ernest.matching import _weight
    excess = model_sig - input_sig
    if not excess:
        return 0.0
    total = 0.0
    for label, count in excess.items():
        cheapest = ceiling
        for other in input_sig:
            c = sum(_weight(weights, a, default_weight) for a, p, q in zip(names, label, other)
                    if p != q)
            if c < cheapest:
                cheapest = c
        total += count * cheapest
    return total


def _multiset_bound(mg, mv, me, vsig, esig, vnames, enames, graph, config) -> float:
    """A lower bound of the subgraph distance from label multisets alone (no matrices):
    model vertices whose label the input lacks cost at least a substitution or a deletion;
    likewise model edges, at least an edge deletion or substitution, or their share of a
    deleted end's price (vertex deletion / the model's largest degree)."""
    costs = config.costs
    vb = _excess_cost(mv, vsig, vnames, config.weights, config.default_weight,
                      costs.vertex_deletion)
    degree = mg.max_degree() if isinstance(mg, _Stored) else \
        max((d for _, d in mg.degree()), default=1)
    degree = degree or 1
    per_edge = costs.edge_deletion
    if not costs.charge_incident_edges:
        per_edge = min(per_edge, costs.vertex_deletion / degree)
    eb = _excess_cost(me, esig, enames, config.edge_weights, config.default_weight, per_edge)
    return max(vb, eb)


def _is_id(v) -> bool:
    return (isinstance(v, str) and 1 <= len(v) <= 200) or \
        (isinstance(v, int) and not isinstance(v, bool))


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and -1e7 <= v <= 1e7


_NODE_CHECKS = {
    "id": _is_id,
    "object": lambda v: isinstance(v, str),
    "feature": lambda v: isinstance(v, str),
    "holes": lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool)
                                     and 0 <= v <= 1000),
    "color": lambda v: v is None or isinstance(v, str),
    "xy": lambda v: v is None or (isinstance(v, list) and len(v) == 2
                                  and all(_is_num(c) for c in v)),
}


def _plain_graph(data) -> bool:
    """True if ``data`` certainly passes :func:`~baufix_kb.jsonfiles.check_graph` (what
    the database writes does): the same checks as the graph schema, by hand, ~100x faster
    than the generic validator. Anything else goes through ``check_graph`` for its message."""
    if not isinstance(data, dict) or data.get("directed", True) is not True \
            or data.get("multigraph", False) is not False \
            or not isinstance(data.get("graph", {}), dict):
        return False
    nodes, edges = data.get("nodes"), data.get("edges")
    if not isinstance(nodes, list) or not isinstance(edges, list) or len(nodes) > 100000 \
            or len(edges) > 1000000:
        return False
    ids = set()
    for v in nodes:
        if not isinstance(v, dict) or "id" not in v:
            return False
        for key, check in _NODE_CHECKS.items():
            if key in v and not check(v[key]):
                return False
        ids.add(str(v["id"]))
    if len(ids) != len(nodes):
        return False
    pairs = set()
    for e in edges:
        if not isinstance(e, dict) or not _is_id(e.get("source")) or not _is_id(e.get("target")) \
                or ("relation" in e and not isinstance(e["relation"], str)):
            return False
        pair = (str(e["source"]), str(e["target"]))
        if pair[0] not in ids or pair[1] not in ids or pair[0] == pair[1] or pair in pairs:
            return False
        pairs.add(pair)
    return True


def _plain_to_graph(data) -> nx.DiGraph:
    """The graph of node-link data that passed :func:`_plain_graph` (as
    :func:`~baufix_kb.mfg.graph_from_json` builds it: ``xy`` as a tuple)."""
    g = nx.DiGraph()
    g.graph.update(data.get("graph", {}))
    for v in data["nodes"]:
        attrs = {k: x for k, x in v.items() if k != "id"}
        if attrs.get("xy") is not None:
            attrs["xy"] = tuple(attrs["xy"])
        g.add_node(v["id"], **attrs)
    g.add_edges_from((e["source"], e["target"], {k: x for k, x in e.items()
                                                 if k not in ("source", "target")})
                     for e in data["edges"])
    return g


def _label_groups(items, own) -> tuple[list, list, list]:
    """The attribute names of node-link dicts (without their ``own`` keys), those with a
    value that is not a scalar, and the distinct labels of scalar values with their counts
    (``[[[name, value], ...], count]``)."""
    keys, nonscalar, groups = set(), set(), Counter()
    for d in items:
        label = []
        for k, v in d.items():
            if k in own:
                continue
            keys.add(k)
            if type(v) in _SCALARS:
                label.append((k, v))
            else:
                nonscalar.add(k)
        groups[tuple(sorted(label, key=lambda kv: kv[0]))] += 1
    return (sorted(keys), sorted(nonscalar),
            [[[list(kv) for kv in label], n] for label, n in groups.items()])


def graph_summary(data) -> dict:
    """What recognition derives from a stored graph alone, from node-link data that passed
    :func:`_plain_graph`: sizes, largest degree, attribute names and the multisets of the
    scalar labels -- kept in the ``summaries`` table, so that a first recognition need not
    parse and check every model (a model dismissed by its label multisets never is).

    >>> s = graph_summary({"nodes": [{"id": 1, "object": "BOLT"}, {"id": 2, "object": "BOLT"}],
    ...                    "edges": [{"source": 1, "target": 2, "relation": "CHAIN"}]})
    >>> s["vertices"], s["edges"], s["degree"], s["vertex_labels"]
    (2, 1, 1, [[[['object', 'BOLT']], 2]])
    """
    deg = Counter()
    for e in data["edges"]:
        deg[str(e["source"])] += 1
        deg[str(e["target"])] += 1
    vk, vx, vl = _label_groups(data["nodes"], ("id",))
    ek, ex, el = _label_groups(data["edges"], ("source", "target"))
    return {"vertices": len(data["nodes"]), "edges": len(data["edges"]),
            "degree": max(deg.values(), default=1), "vertex_keys": vk, "edge_keys": ek,
            "vertex_nonscalar": vx, "edge_nonscalar": ex, "vertex_labels": vl, "edge_labels": el}


def _checksum(text: str, summary: str) -> int:
    """The crc32 of a graph text and its summary's: a summary is used only with the very
    graph it was made from, and only as it was written."""
    return zlib.crc32(summary.encode("utf-8", "surrogatepass"),
                      zlib.crc32(text.encode("utf-8", "surrogatepass")))


def _is_count(v) -> bool:
    return type(v) is int and 0 <= v <= 10 ** 7


def _summary_read(text) -> dict | None:
    """A summary as :func:`graph_summary` wrote it, its names as sets and labels as dicts;
    None if it is not one. (The checksum covers its text, so the structure is not checked
    value by value: a first recognition reads a thousand.)"""
    try:
        return _summary_of(json.loads(text))
    except (ValueError, RecursionError):
        return None


def _summary_of(s) -> dict | None:
    """:func:`_summary_read` of a summary already parsed (or just made)."""
    try:
        out = dict(s)
        for k in ("vertex_keys", "edge_keys", "vertex_nonscalar", "edge_nonscalar"):
            out[k] = set(s[k])
        for k in ("vertex_labels", "edge_labels"):
            out[k] = [(dict(label), n) for label, n in s[k]]
        if not all(_is_count(s[k]) for k in ("vertices", "edges", "degree")):
            return None
    except (KeyError, TypeError, ValueError, AttributeError):
        return None
    return out


def _summary_row(mid: int, text: str, data) -> tuple:
    """The ``summaries`` row of model ``mid`` (graph ``text``, parsed as ``data``) and the
    summary itself."""
    summary = graph_summary(data)
    dumped = json.dumps(summary)
    return (mid, _checksum(text, dumped), dumped), summary


def _costs_positive(costs) -> bool:
    """True if every edit operation costs something: then subgraph distance 0 is exactly
    a label-preserving induced subgraph isomorphism."""
    return min(costs.vertex_deletion, costs.edge_deletion, costs.edge_insertion) > 0


def _exact_relation(model, graph, model_sigs, input_sigs, labels, in_input: bool = True):
    """``("identical" | "contains" | "subassembly of", mapping)`` between a stored model and
    the input graph, or ``(None, None)``; isomorphisms are only tried where the label
    multisets allow them, and the model is looked for in the input only if ``in_input``
    (False: it is known not to be there)."""
    from ernest.matching import is_isomorphic, subgraph_isomorphisms
    (mv, me), (vsig, esig) = model_sigs, input_sigs
    inside = in_input and _within(mv, vsig) and _within(me, esig)
    if inside and mv == vsig and me == esig and model.number_of_nodes() == graph.number_of_nodes() \
            and model.number_of_edges() == graph.number_of_edges():
        if is_isomorphic(model.graph, graph, **labels):
            return "identical", next(subgraph_isomorphisms(model.graph, graph, **labels))
    if inside:
        mapping = next(subgraph_isomorphisms(model.graph, graph, **labels), None)
        if mapping is not None:
            return "contains", mapping
    if _within(vsig, mv) and _within(esig, me):
        inverse = next(subgraph_isomorphisms(graph, model.graph, **labels), None)
        if inverse is not None:
            return "subassembly of", {m: i for i, m in inverse.items()}
    return None, None


class _Stored:
    """A stored model read for recognition: its labels straight from the JSON, the networkx
    graph built only when a match needs it (most models of a large database are dismissed
    by their label multisets). Offers the few graph methods the bounds use."""

    def __init__(self, mid, name, data=None, graph=None, text=None, summary=None):
        self.id, self.name, self._data, self._graph = mid, name, data, graph
        self._text, self.summary = text, summary  # a checked summary: the text parsed lazily
        self._labels = None
        self._memo: dict = {}  # what recognition derives from the model alone, kept with it

    @property
    def data(self):
        """The node-link data (None for a model read through the generic checks)."""
        if self._data is None and self._text is not None:
            # checked when its summary was made (the checksum covers both texts)
            self._data, self._text = json.loads(self._text), None
        return self._data

    @property
    def graph(self) -> nx.DiGraph:
        if self._graph is None:
            self._graph = _plain_to_graph(self.data)
        return self._graph

    @property
    def labels(self):
        """The model's :class:`~ernest.matching.GraphLabels` (read once)."""
        if self._labels is None:
            from ernest.matching import GraphLabels
            if self.data is not None:  # read from the JSON: the graph only to report a match
                try:
                    self._labels = GraphLabels.from_node_link(self.data, lambda: self.graph)
                except ValueError:
                    pass  # ids that are equal only as text: the graph's own reading
            if self._labels is None:
                self._labels = GraphLabels(self.graph)
        return self._labels

    def keys(self, vertices: bool) -> set:
        """The attribute names of the model's vertices (or edges)."""
        got = self._memo.get(("keys", vertices))
        if got is None and self.summary is not None:
            got = self._memo[("keys", vertices)] = \
                self.summary["vertex_keys" if vertices else "edge_keys"]
        if got is None:
            got = set()
            if self.data is None:
                for *_, d in (self._graph.nodes(data=True) if vertices else self._graph.edges(data=True)):
                    got.update(d)
            else:
                for d in self.data["nodes" if vertices else "edges"]:
                    got.update(d)
                got.difference_update(("id",) if vertices else ("source", "target"))
            self._memo[("keys", vertices)] = got
        return got

    def signatures(self, vnames, enames) -> tuple[Counter, Counter]:
        key = ("signatures", tuple(vnames), tuple(enames))
        got = self._memo.get(key)
        if got is None:
            got = self._summary_signatures(vnames, enames)
        if got is None:
            from ernest.matching import _hashable
            got = _graph_signatures(self, vnames, enames, _hashable)
        self._memo[key] = got
        return got

    def _summary_signatures(self, vnames, enames):
        """The label multisets from the summary, or None where it cannot give them (a
        name with values that are not scalars, or one of the node-link keys)."""
        s = self.summary
        if s is None or any(a in s["vertex_nonscalar"] or a == "id" for a in vnames) \
                or any(a in s["edge_nonscalar"] or a in ("source", "target") for a in enames):
            return None
        out = []
        try:
            for labels, names in ((s["vertex_labels"], vnames), (s["edge_labels"], enames)):
                c = Counter()
                for d, n in labels:
                    c[tuple(map(d.get, names))] += n
                out.append(c)
        except TypeError:  # not as graph_summary writes it: the graph's own reading
            return None
        return out[0], out[1]

    def max_degree(self) -> int:
        got = self._memo.get("max_degree")
        if got is None:
            got = self.summary["degree"] if self.summary is not None else \
                max((d for _, d in self.degree()), default=1)
            self._memo["max_degree"] = got
        return got

    def nodes(self, data=True):
        if self.data is None:
            return self._graph.nodes(data=True)
        return ((v["id"], {k: x for k, x in v.items() if k != "id"}) for v in self.data["nodes"])

    def edges(self, data=True):
        if self.data is None:
            return self._graph.edges(data=True)
        return ((e["source"], e["target"],
                 {k: x for k, x in e.items() if k not in ("source", "target")})
                for e in self.data["edges"])

    def degree(self):
        if self.data is None:
            return self._graph.degree()
        deg = Counter()
        for e in self.data["edges"]:
            deg[str(e["source"])] += 1
            deg[str(e["target"])] += 1
        return deg.items()

    def number_of_nodes(self) -> int:
        if self.summary is not None:
            return self.summary["vertices"]
        return len(self.data["nodes"]) if self.data is not None else len(self._graph)

    def number_of_edges(self) -> int:
        if self.summary is not None:
            return self.summary["edges"]
        return len(self.data["edges"]) if self.data is not None else \
            self._graph.number_of_edges()


class ModelDB:
    """A SQLite database of model graphs.

    Parameters
    ----------
    path : str or Path
        The database file (created with its directory if missing); ``":memory:"`` for tests.
    """

    def __init__(self, path):
        self.path = str(path)
        self._stored_cache = None  # (version, models): see _stored
        if self.path != ":memory:":
            p = Path(self.path)
            if p.is_dir():
                raise InputError("is a directory, not a model database", file=self.path)
            try:
                st = os.stat(self.path)
            except FileNotFoundError:
                st = None
            except (OSError, ValueError) as exc:
                raise InputError(f"cannot open: {getattr(exc, 'strerror', None) or exc}",
                                 file=self.path) from None
            if st is not None and not stat.S_ISREG(st.st_mode):
                raise InputError("not a regular file, cannot use it as a model database", file=self.path)
            try:
                p.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise InputError(f"cannot create the directory: {exc.strerror or exc}",
                                 file=self.path) from None
        try:
            self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=BUSY_SECONDS)
            self.conn.execute("PRAGMA foreign_keys = ON")
            self._check_tables()
            with self._transaction():
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self.conn.execute(statement)
                row = self.conn.execute("SELECT value FROM meta WHERE key='schema_version'").fetchone()
                if row is None:
                    self.conn.execute("INSERT INTO meta VALUES ('schema_version', ?)",
                                      (str(SCHEMA_VERSION),))
                elif row[0] == "1":  # version 2 only adds the summaries (created above)
                    self.conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'",
                                      (str(SCHEMA_VERSION),))
                elif row[0] != str(SCHEMA_VERSION):
                    raise InputError(f"model database schema version {row[0]}, expected "
                                     f"{SCHEMA_VERSION}", file=self.path)
        except sqlite3.DatabaseError as exc:
            raise InputError(f"not a model database: {exc}", file=self.path) from None

    def _check_tables(self) -> None:
        """Refuse, before writing anything, a database that is not ours: other tables, or
        our tables with other columns (so a user's database is never changed)."""
        tables = {name for (name,) in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")}
        if not tables:
            return
        foreign = sorted(tables - set(_COLUMNS))
        if foreign or tables not in (set(_COLUMNS), _TABLES_V1):
            shown = ", ".join(sorted(tables)[:5]) + (", ..." if len(tables) > 5 else "")
            raise InputError(f"not an ernest model database (it has the tables {shown}); "
                             "left unchanged", file=self.path)
        for table, expected in _COLUMNS.items():
            if table not in tables:
                continue  # summaries, in a version-1 database
            found = [(r[1], str(r[2]).upper()) for r in
                     self.conn.execute(f"PRAGMA table_info({table})").fetchall()]
            if found != expected:
                want = ", ".join(f"{n} {t}" for n, t in expected)
                raise InputError(f"not an ernest model database: table {table!r} should have the "
                                 f"columns ({want}); left unchanged", file=self.path)

    def _rows(self, sql: str, args=()) -> list:
        try:
            return self.conn.execute(sql, args).fetchall()
        except sqlite3.DatabaseError as exc:
            raise InputError(f"cannot read the model database: {exc}", file=self.path) from None

    def _check_id(self, model_id) -> int:
        if isinstance(model_id, bool) or not isinstance(model_id, int) or not 1 <= model_id <= MAX_ID:
            raise InputError(f"no model with id {model_id} (ids are integers from 1 to {MAX_ID})",
                             file=self.path)
        return model_id

    # ----------------------------------------------------------------- transactions
    class _Tx:
        def __init__(self, conn, path):
            self.conn, self.path = conn, path

        def __enter__(self):
            try:
                self.conn.execute("BEGIN IMMEDIATE")
            except sqlite3.DatabaseError as exc:
                raise InputError(f"cannot write the model database: {exc}", file=self.path) from None
            return self.conn

        def __exit__(self, exc_type, exc, tb):
            try:
                if exc_type is None:
                    self.conn.execute("COMMIT")
                else:
                    self.conn.execute("ROLLBACK")
            except sqlite3.DatabaseError as err:
                if exc_type is None:
                    raise InputError(f"cannot write the model database: {err}", file=self.path) from None
            if exc_type is not None and issubclass(exc_type, sqlite3.DatabaseError):
                raise InputError(f"cannot write the model database: {exc}", file=self.path) from None
            return False

    def _transaction(self):
        """A write transaction: committed as a whole on success, rolled back on any error."""
        return ModelDB._Tx(self.conn, self.path)

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # ----------------------------------------------------------------- models
    def _insert(self, conn, graph: nx.DiGraph, name, source) -> int:
        text = json.dumps(graph_to_json(graph), sort_keys=True, ensure_ascii=False)
        cur = conn.execute(
            "INSERT INTO models (name, graph, vertices, edges, source, created) "
            "VALUES (?, ?, ?, ?, ?, ?)",
            (name, text, graph.number_of_nodes(), graph.number_of_edges(), source,
             time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())))
        mid = int(cur.lastrowid)
        data = json.loads(text)  # the summary of what a reader will parse
        if _plain_graph(data):
            conn.execute("INSERT OR REPLACE INTO summaries VALUES (?, ?, ?)",
                         _summary_row(mid, text, data)[0])
        return mid

    def add(self, graph: nx.DiGraph, name: str | None = None, source: str | None = None) -> int:
        """Insert a model; returns its id."""
        with self._transaction() as conn:
            return self._insert(conn, graph, name, source)

    def name(self, model_id: int, name: str) -> None:
        """Give model ``model_id`` a name (4.3.1: names are annotated to learned graphs)."""
        self._check_id(model_id)
        with self._transaction() as conn:
            cur = conn.execute("UPDATE models SET name = ? WHERE id = ?", (name, model_id))
            if cur.rowcount == 0:
                raise InputError(f"no model with id {model_id}", file=self.path)

    def _row_model(self, row) -> Model:
        """A row as a :class:`Model`; a row that is not one (hand-edited, damaged) is an
        :class:`InputError` naming the model."""
        mid, name, text, source, created = row
        for what, value in (("name", name), ("source", source), ("created", created)):
            if value is not None and not isinstance(value, str):
                raise InputError(f"model {mid}: {what} is not text", file=self.path)
        if not isinstance(text, str):
            raise InputError(f"model {mid}: graph is not JSON text", file=self.path)
        try:
            try:
                data = json.loads(text)
            except (ValueError, RecursionError):
                data = loads_json(text, None)  # its message (or its nesting limit)
            if _plain_graph(data):  # what the database writes: built directly
                graph = _plain_to_graph(data)
            else:  # the schema's checks, for the message
                from .jsonfiles import check_graph
                graph = graph_from_json(check_graph(loads_json(text, None), None))
        except InputError as exc:
            raise InputError(f"model {mid}: graph: {exc.message}", file=self.path) from None
        return Model(mid, name, graph, source, created)

    def _stored(self) -> list[_Stored]:
        """All models, by id, for recognition (graphs built lazily; a row that fails the
        fast check goes through :meth:`_row_model` and its messages). Kept, with what
        recognition derived from each model alone, until the database changes: this
        connection's own changes (``total_changes``) or a commit by another
        (``PRAGMA data_version``)."""
        version = (self.conn.total_changes, self._rows("PRAGMA data_version")[0][0])
        if self._stored_cache is not None and self._stored_cache[0] == version:
            return self._stored_cache[1]
        out = self._read_stored()
        # (after read_stored: the summaries it writes are no change to the models)
        version = (self.conn.total_changes, self._rows("PRAGMA data_version")[0][0])
        self._stored_cache = (version, out)
        return out

    def _read_stored(self) -> list[_Stored]:
        """Every model; a model whose summary matches its graph's checksum is neither parsed
        nor checked here (see :func:`graph_summary`). Missing or stale summaries are
        written back if the database can be written at once, else left for the next time."""
        out, fresh = [], []
        for row in self._rows("SELECT m.id, m.name, m.graph, m.source, m.created, s.checksum, "
                              "s.summary FROM models m LEFT JOIN summaries s ON s.id = m.id "
                              "ORDER BY m.id"):
            mid, name, text = row[0], row[1], row[2]
            data = None
            if isinstance(text, str) and (name is None or isinstance(name, str)) \
                    and (row[3] is None or isinstance(row[3], str)) \
                    and (row[4] is None or isinstance(row[4], str)):
                summary = _summary_read(row[6]) if isinstance(row[6], str) and \
                    row[5] == _checksum(text, row[6]) else None
                if summary is not None:
                    out.append(_Stored(mid, name, text=text, summary=summary))
                    continue
                try:
                    data = json.loads(text)
                except (ValueError, RecursionError):
                    data = None
            if data is not None and _plain_graph(data):
                row, summary = _summary_row(mid, text, data)
                fresh.append(row)
                out.append(_Stored(mid, name, data, summary=_summary_of(summary)))
            else:
                model = self._row_model(row[:5])
                out.append(_Stored(model.id, model.name, graph=model.graph))
        if fresh:
            self._save_summaries(fresh)
        return out

    def _save_summaries(self, rows) -> None:
        """Store summaries if that needs no waiting (a read-only or busy database keeps
        recomputing them); within a caller's transaction (learn), as part of it."""
        conn = self.conn
        if conn.in_transaction:
            conn.executemany("INSERT OR REPLACE INTO summaries VALUES (?, ?, ?)", rows)
            return
        try:
            conn.execute("PRAGMA busy_timeout = 0")
            conn.execute("BEGIN IMMEDIATE")
            conn.executemany("INSERT OR REPLACE INTO summaries VALUES (?, ?, ?)", rows)
            conn.execute("COMMIT")
        except sqlite3.DatabaseError:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
        finally:
            conn.execute(f"PRAGMA busy_timeout = {int(BUSY_SECONDS * 1000)}")

    def get(self, model_id: int) -> Model:
        self._check_id(model_id)
        rows = self._rows("SELECT id, name, graph, source, created FROM models WHERE id = ?",
                          (model_id,))
        if not rows:
            raise InputError(f"no model with id {model_id}", file=self.path)
        return self._row_model(rows[0])

    def models(self) -> list[Model]:
        """All models, by id."""
        rows = self._rows("SELECT id, name, graph, source, created FROM models ORDER BY id")
        return [self._row_model(r) for r in rows]

    def __len__(self) -> int:
        return self._rows("SELECT COUNT(*) FROM models")[0][0]

    # ----------------------------------------------------------------- recognition
    def recognize(self, graph: nx.DiGraph, config: MatchConfig | None = None, top: int = 10,
                  max_distance: float | None = None,
                  time_budget: float | None = None,
                  max_nodes: int | None = None) -> list[Recognition]:
        """Rank the models by their relation to ``graph`` (see the module docstring).

        Exact relations are tested only where the label multisets allow them. The other
        models are ranked best-first by lower bounds of their subgraph distance: first a
        cheap one from the label multisets (:func:`multiset_lower_bound`), refined when a
        model comes up by the matcher's assignment bound at its root
        (:func:`~ernest.matching.subgraph_distance_lower_bound`); a model whose refined
        bound is the smallest left is searched for a match at that bound, and goes back
        with a higher bound if there is none; the ranking stops once no model left can
        enter the top ``top``. Without budgets the result is that of matching every model
        exhaustively.

        Parameters
        ----------
        graph : nx.DiGraph
        config : MatchConfig, optional
            Costs and weights (default :func:`default_config`).
        top : int
            How many models to return at most.
        max_distance : float, optional
            Leave out similar models farther than this.
        time_budget : float, optional
            Seconds of error-correcting search per model.
        max_nodes : int, optional
            Search nodes per model, over all its searches (deterministic). A search cut
            short by either budget gives the best match it found, flagged ``partial``
            (``exact`` False), with the proven ``lower_bound``.
        """
        config = config or default_config()
        labels = config.label_options()
        found: list[Recognition] = []
        rest: list[tuple[float, int, _Stored]] = []
        models = self._stored()
        sizes = {m.id: m.number_of_nodes() for m in models}
        input_sigs: dict = {}
        input_vnames = set(_names((graph,), True, config))
        input_enames = set(_names((graph,), False, config))
        from ernest.matching import GraphLabels, MatchProblem
        input_labels = GraphLabels(graph)  # read once for every model
        options = config.options()
        for model in models:
            vnames = _names((model,), True, config, input_vnames)
            enames = _names((model,), False, config, input_enames)
            mv, me = _signatures(model, vnames, enames)
            key = (tuple(vnames), tuple(enames))
            if key not in input_sigs:
                input_sigs[key] = _signatures(graph, vnames, enames)
            vsig, esig = input_sigs[key]
            problem = None
            if _within(mv, vsig) and _within(me, esig):
                # in the input only at distance 0: the matcher's bound (needed anyway to
                # rank the model, its multiset bound being 0) rules most out before VF2
                problem = MatchProblem(model.labels, input_labels, **options)
            relation, mapping = _exact_relation(model, graph, (mv, me), (vsig, esig), labels,
                                                problem is None or problem.lower_bound() <= 0)
            if relation is not None:
                found.append(Recognition(model.id, model.name, relation, 0.0, mapping))
                continue
            bound = _multiset_bound(model, mv, me, vsig, esig, vnames, enames, graph, config)
            if problem is not None and _costs_positive(config.costs):
                # VF2 found no label-preserving induced subgraph, and with every edit
                # costing something that is what distance 0 means: the distance is at least
                # the smallest cost (the search need not prove it again)
                bound = max(bound, problem.step)
            if max_distance is not None and bound > max_distance + 1e-9:
                continue
            rest.append((bound, model.id, model, problem))
        order = {r: i for i, r in enumerate(RELATIONS_ORDER)}
        found.sort(key=lambda r: (order[r.relation],
                                  sizes[r.id] if r.relation == "subassembly of"
                                  else -sizes[r.id], r.id))
        similar = self._rank_similar(input_labels, config, rest, max(0, top - len(found)),
                                     max_distance, time_budget, max_nodes)
        return (found + similar)[:top]

    @staticmethod
    def _rank_similar(input_labels, config, rest, need, max_distance, time_budget, max_nodes):
        """Best-first by lower bound: stage 0 holds the multiset bound, stage 1 a bound the
        matcher proved (its assignment bound at the root, then what its searches ruled
        out). The model at the top of the heap is searched only for a match at its bound
        (below ``bound + step``): it is either found -- the exact distance, and no model
        left can be closer -- or ruled out, and the model goes back with the higher bound.
        So models that cannot enter the top are never searched deeper than the top's
        distance. Among equal bounds, smaller models come first: their distances tend to
        be smaller, and the top fills sooner. ``rest`` holds
        ``(bound, id, model, problem or None)``; the budgets hold per model, over all its
        searches."""
        import heapq
        from ernest.matching import MatchProblem
        heap = [(bound, 0, model.number_of_nodes(), mid, model) if problem is None else
                (max(bound, problem.lower_bound()), 1, model.number_of_nodes(), mid,
                 (model, problem))
                for bound, mid, model, problem in rest]
        heapq.heapify(heap)
        similar: list[Recognition] = []
        options = config.options()
        seconds: dict = {}  # search time spent per model
        while heap and need:
            limit = math.inf if max_distance is None else max_distance + 1e-6
            if len(similar) >= need:
                limit = min(limit, similar[need - 1].distance)
            bound, stage, size, mid, model = heapq.heappop(heap)
            if limit != math.inf and bound >= limit - 1e-9:
                break  # every model left has a bound at least this: none can enter
            if stage == 0:    # the cost tables, built once for the bound and the search
                problem = MatchProblem(model.labels, input_labels, **options)
                heapq.heappush(heap, (max(bound, problem.lower_bound()), 1, size, mid,
                                      (model, problem)))
                continue
            model, problem = model
            # (when every model left enters the top anyway, one search to the end)
            below = limit if len(similar) + 1 + len(heap) <= need \
                else min(limit, bound + problem.step)
            t0 = time.perf_counter()
            r = problem.match(
                time_budget=None if time_budget is None
                else max(0.0, time_budget - seconds.get(mid, 0.0)),
                max_nodes=None if max_nodes is None else max(0, max_nodes - problem.nodes),
                upper_bound=None if below == math.inf else below, at_least=bound)
            seconds[mid] = seconds.get(mid, 0.0) + time.perf_counter() - t0
            if r is None:  # proven: no match below ``below``
                if below < limit - 1e-9:
                    heapq.heappush(heap, (below, 1, size, mid, (model, problem)))
                continue
            similar.append(Recognition(model.id, model.name, "similar", r.distance,
                                       dict(r.mapping), r.partial,
                                       max(bound, r.lower_bound) if r.partial else r.distance))
            similar.sort(key=lambda s: (s.distance, s.id))
        if max_distance is not None:
            similar = [s for s in similar if s.distance <= max_distance + 1e-9]
        return similar

    def learn(self, graph: nx.DiGraph, config: MatchConfig | None = None,
              threshold: float = 0.0, name: str | None = None, source: str | None = None,
              time_budget: float | None = None,
              max_nodes: int | None = None) -> tuple[bool, Recognition]:
        """Recognise ``graph``, else insert it as a new model (4.3.1, the learning vision system).

        The input counts as recognised if a model is identical to it or, with
        ``threshold > 0``, similar within that distance. Recognition and insertion happen in
        one transaction. Returns ``(learned, recognition)``: ``learned`` is True when a new
        model was inserted (the recognition then names it, relation ``"identical"``).
        """
        with self._transaction() as conn:
            ranked = self.recognize(graph, config, top=max(1, len(self)),
                                    max_distance=threshold, time_budget=time_budget,
                                    max_nodes=max_nodes)
            for r in ranked:
                if r.relation == "identical" or (r.relation == "similar"
                                                 and r.distance <= threshold + 1e-9):
                    return False, r
            new_id = self._insert(conn, graph, name, source)
            return True, Recognition(new_id, name, "identical", 0.0,
                                     {v: v for v in graph.nodes})

