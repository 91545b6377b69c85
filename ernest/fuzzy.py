"""Mamdani–Assilian fuzzy classification from a declarative YAML file (thesis 6.2, Fig. 6.4).

A classifier file names input variables, each partitioned by fuzzy sets (piecewise linear
membership functions given by their corner points), an output variable with its sets, and
a rule table. Classification of a numeric vector ``x`` (Fig. 6.4):

1. per rule and input, the membership of ``x_i`` to the rule's linguistic value (a rule may
   name several values of a variable, read "or": the largest membership; or none: any);
2. a rule *fires* if every membership is positive; its degree of acceptance is
   ``alpha_r = min_i mu_i`` (min);
3. each firing rule clips the output set of its consequence at ``alpha_r`` (clipping); the
   clipped sets are merged by max;
4. the crisp value is the centre of area of the merged set (its centre of gravity's
   horizontal component).

The file format is ``docs/formats.md`` (section *fuzzy classifier*); its schema is
``ernest/fuzzy_schema.json``. :func:`load_classifier` checks the schema and then the
meaning (unknown variables or sets, points out of order, uncovered ranges, combinations of
linguistic values no rule covers) and reports the first problem as ``file:line:col``.

Examples
--------
>>> text = '''
... format: ernest-fuzzy-classifier
... version: 1
... inputs:
...   n: {sets: {few: [[0, 1], [4, 0]], many: [[2, 0], [6, 1]]}}
... output:
...   name: D
...   range: [0, 1]
...   sets: {low: [[0, 1], [0.5, 0]], high: [[0.5, 0], [1, 1]]}
... rules:
...   - {name: r1, when: {n: few}, then: low}
...   - {name: r2, when: {n: many}, then: high}
... '''
>>> clf = parse_classifier(text, "toy.yaml")
>>> c = clf.classify({"n": 3})
>>> [(f.rule, round(f.alpha, 2), f.consequence) for f in c.firing], round(c.value, 2)
([('r1', 0.25, 'low'), ('r2', 0.25, 'high')], 0.5)
"""
from __future__ import annotations

import itertools
import json
import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import jsonschema
import numpy as np

from .errors import InputError
from .textfiles import read_text
from .yamlmarks import Marks, load_yaml

FORMAT = "ernest-fuzzy-classifier"
#: samples of the output range for the centre of area
GRID = 2001
#: the only operators the classifier implements (and the file may name)
METHOD = {"and": "min", "implication": "clip", "aggregation": "max", "defuzzification": "centroid"}


@dataclass(frozen=True)
class FuzzySet:
    """A piecewise linear membership function through ``points`` ((x, mu), x non-decreasing),
    held constant beyond the first and the last point.

    >>> FuzzySet("some", ((1, 0), (3, 1), (5, 0))).mu(2.5)
    0.75
    """
    name: str
    points: tuple

    def mu(self, x: float) -> float:
        xs, ms = zip(*self.points)
        return float(np.interp(x, xs, ms))


@dataclass(frozen=True)
class Variable:
    name: str
    sets: tuple          # of FuzzySet, file order
    description: str = ""

    def set_names(self) -> list[str]:
        return [s.name for s in self.sets]


@dataclass(frozen=True)
class Rule:
    """``when``: per input variable the linguistic values it accepts (all of them if the rule
    does not name the variable); ``then``: the output's linguistic value."""
    name: str
    when: tuple          # of (variable, tuple of set names)
    then: str


@dataclass(frozen=True)
class Firing:
    rule: str
    mu: tuple            # per input variable, in input order
    alpha: float
    consequence: str


@dataclass
class Classification:
    x: dict
    firing: list
    value: float | None
    #: the merged output set sampled on ``grid`` (for plots)
    grid: np.ndarray = field(repr=False, default=None)
    output: np.ndarray = field(repr=False, default=None)

    def record(self, digits: int = 3) -> dict:
        """The JSON form: ``{"x": {...}, "rules": [{"rule", "alpha", "consequence"}], "D"}``
        (the output named ``D`` whatever the classifier calls it)."""
        return {"x": {k: _round(v, digits) for k, v in self.x.items()},
                "rules": [{"rule": f.rule, "alpha": _round(f.alpha, digits), "consequence": f.consequence}
                          for f in self.firing],
                "D": None if self.value is None else _round(self.value, digits)}


def _round(v, digits):
    return v if isinstance(v, int) else round(float(v), digits)


@dataclass(frozen=True)
class FuzzyClassifier:
    name: str
    inputs: tuple                  # of Variable
    output: Variable
    output_range: tuple            # (lo, hi)
    rules: tuple                   # of Rule
    description: str = ""
    source: str | None = None
    extra: dict = field(default_factory=dict, compare=False)

    # -- classification -------------------------------------------------------------
    def memberships(self, x: dict) -> dict:
        """{variable: {set: mu}} of the input vector ``x`` ({variable: value})."""
        out = {}
        for v in self.inputs:
            xv = float(x[v.name])
            out[v.name] = {s.name: s.mu(xv) for s in v.sets}
        return out

    def classify(self, x: dict) -> Classification:
        """The firing rules (file order) and the centre of area of the merged output set;
        ``value`` is None if no rule fires (a complete classifier never leaves that)."""
        missing = [v.name for v in self.inputs if v.name not in x]
        if missing:
            raise InputError(f"classifier {self.name}: no value for {', '.join(missing)}")
        mus = self.memberships(x)
        firing = []
        for r in self.rules:
            when = dict(r.when)
            mu = tuple(max(mus[v.name][s] for s in when.get(v.name, v.set_names())) for v in self.inputs)
            if min(mu) > 0.0:
                firing.append(Firing(r.name, mu, min(mu), r.then))
        grid, curves = _output_curves(self)
        clip = {}
        for f in firing:
            clip[f.consequence] = max(clip.get(f.consequence, 0.0), f.alpha)
        merged = np.zeros_like(grid)
        for name, a in clip.items():
            np.maximum(merged, np.minimum(curves[name], a), out=merged)
        total = float(merged.sum())
        value = float((grid * merged).sum() / total) if total > 0 else None
        return Classification({v.name: x[v.name] for v in self.inputs}, firing, value, grid, merged)

    def values(self, xs: list) -> np.ndarray:
        """The crisp value of every vector of ``xs`` (NaN where no rule fires), computed for
        all at once; equal to ``classify(x).value`` for each."""
        n = len(xs)
        mus = {}
        for v in self.inputs:
            col = np.array([float(x[v.name]) for x in xs])
            mus[v.name] = {s.name: np.interp(col, *zip(*s.points)) for s in v.sets}
        grid, curves = _output_curves(self)
        clip = {}
        for r in self.rules:
            when = dict(r.when)
            per = [np.max([mus[v.name][s] for s in when.get(v.name, v.set_names())], axis=0) for v in self.inputs]
            alpha = np.min(per, axis=0) if per else np.ones(n)
            alpha = np.where(alpha > 0, alpha, 0.0)
            clip[r.then] = np.maximum(clip.get(r.then, np.zeros(n)), alpha)
        merged = np.zeros((n, len(grid)))
        for name, a in clip.items():
            np.maximum(merged, np.minimum(curves[name][None, :], a[:, None]), out=merged)
        total = merged.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, (merged * grid[None, :]).sum(axis=1) / total, np.nan)

    # -- writing --------------------------------------------------------------------
    def to_dict(self) -> dict:
        def sets(v):
            return {s.name: [[_num(a), _num(b)] for a, b in s.points] for s in v.sets}
        d = {"format": FORMAT, "version": 1, "name": self.name}
        if self.description:
            d["description"] = self.description
        d["method"] = dict(METHOD)
        d["inputs"] = {v.name: ({"description": v.description} if v.description else {}) | {"sets": sets(v)}
                       for v in self.inputs}
        d["output"] = {"name": self.output.name, "range": [_num(a) for a in self.output_range],
                       "sets": sets(self.output)}
        rules = []
        for r in self.rules:
            when = {k: (list(vs) if len(vs) > 1 else vs[0]) for k, vs in r.when}
            rules.append({"name": r.name, "when": when, "then": r.then})
        d["rules"] = rules
        d.update(self.extra)
        return d

    def with_sets(self, inputs: dict) -> "FuzzyClassifier":
        """A copy whose input sets are replaced: ``inputs`` {variable: {set: points}}."""
        new = []
        for v in self.inputs:
            if v.name in inputs:
                new.append(Variable(v.name, tuple(FuzzySet(s.name, tuple(map(tuple, inputs[v.name][s.name])))
                                                  for s in v.sets), v.description))
            else:
                new.append(v)
        return FuzzyClassifier(self.name, tuple(new), self.output, self.output_range, self.rules,
                               self.description, self.source, dict(self.extra))


def _num(v):
    v = float(v)
    return int(v) if v.is_integer() and abs(v) < 1e15 else round(v, 6)


@lru_cache(maxsize=64)
def _output_curves_cached(key):
    lo, hi, sets = key
    grid = np.linspace(lo, hi, GRID)
    return grid, {name: np.interp(grid, [p[0] for p in pts], [p[1] for p in pts]) for name, pts in sets}


def _output_curves(clf: FuzzyClassifier):
    key = (float(clf.output_range[0]), float(clf.output_range[1]),
           tuple((s.name, s.points) for s in clf.output.sets))
    return _output_curves_cached(key)


# ---------------------------------------------------------------------------------------
# loading and checking
# ---------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def classifier_schema() -> dict:
    text = resources.files("ernest").joinpath("fuzzy_schema.json").read_text(encoding="utf-8")
    return json.loads(text)  # valid against its metaschema: tests/test_difficulty.py checks it


def _schema_error(data, marks: Marks):
    validator = jsonschema.Draft202012Validator(classifier_schema())
    errors = sorted(validator.iter_errors(data), key=lambda e: [str(p) for p in e.absolute_path])
    if not errors:
        return None
    best = jsonschema.exceptions.best_match([errors[0]])
    path = tuple(best.absolute_path)
    where = "/".join(map(str, path)) or "top level"
    if best.validator == "additionalProperties":
        extra = sorted(k for k in best.instance if k not in best.schema.get("properties", {}))
        if extra:
            return marks.error(InputError, f"{where}: unknown key {extra[0]!r}", path + (extra[0],), key=True)
    if best.validator == "required":
        missing = [k for k in best.validator_value if k not in best.instance]
        return marks.error(InputError, f"{where}: missing {missing[0]!r}", path)
    msg = " ".join(str(best.message).split())
    return marks.error(InputError, f"{where}: {msg[:160]}", path)


def _sets(spec: dict, path: tuple, marks: Marks) -> tuple:
    out = []
    for name, pts in spec.items():
        xs = [float(p[0]) for p in pts]
        for k, (a, b) in enumerate(pts):
            if not (math.isfinite(float(a)) and 0.0 <= float(b) <= 1.0):
                raise marks.error(InputError, f"set {name!r}: a point must be (finite x, membership in 0..1)",
                                  path + (name, k))
        for k in range(1, len(xs)):
            if xs[k] < xs[k - 1]:
                raise marks.error(InputError, f"set {name!r}: x must not decrease ({xs[k - 1]:g} then {xs[k]:g})",
                                  path + (name, k))
        if max(float(p[1]) for p in pts) <= 0.0:
            raise marks.error(InputError, f"set {name!r}: membership is 0 everywhere", path + (name,))
        out.append(FuzzySet(str(name), tuple((float(a), float(b)) for a, b in pts)))
    return tuple(out)


def _gap(v: Variable, lo: float = -math.inf, hi: float = math.inf) -> float | None:
    """A value in [lo, hi] no set of ``v`` covers (membership 0 in all), or None. Between
    consecutive corner points every set is linear, so corners and midpoints decide."""
    xs = sorted({p[0] for s in v.sets for p in s.points})
    probes = [xs[0] - 1.0, xs[-1] + 1.0] + xs + [(a + b) / 2 for a, b in zip(xs, xs[1:])]
    for x in sorted(probes):
        if lo <= x <= hi and max(s.mu(x) for s in v.sets) <= 0.0:
            return x
    return None


def parse_classifier(text: str, file: str | None = None) -> FuzzyClassifier:
    """A :class:`FuzzyClassifier` from YAML text (see the module docstring); every problem
    raises one :class:`~ernest.errors.InputError` with file, line and column."""
    data, marks = load_yaml(text, file)
    err = _schema_error(data, marks)
    if err is not None:
        raise err
    inputs = []
    for name, spec in data["inputs"].items():
        v = Variable(str(name), _sets(spec["sets"], ("inputs", name, "sets"), marks), spec.get("description", ""))
        gap = _gap(v)
        if gap is not None:
            raise marks.error(InputError, f"input {name!r}: no set covers {gap:g}", ("inputs", name, "sets"))
        inputs.append(v)
    out = data["output"]
    lo, hi = float(out["range"][0]), float(out["range"][1])
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise marks.error(InputError, "output range must be two finite numbers, low < high", ("output", "range"))
    output = Variable(str(out.get("name", "D")), _sets(out["sets"], ("output", "sets"), marks))
    by_name = {v.name: v for v in inputs}
    rules, seen = [], {}
    for k, r in enumerate(data["rules"]):
        path = ("rules", k)
        if r["name"] in seen:
            raise marks.error(InputError, f"rule name {r['name']!r} used twice (first in rule {seen[r['name']] + 1})",
                              path + ("name",))
        seen[r["name"]] = k
        when = []
        for var, vals in r["when"].items():
            if var not in by_name:
                raise marks.error(InputError, f"rule {r['name']}: unknown input {var!r} "
                                  f"(inputs: {', '.join(by_name)})", path + ("when", var), key=True)
            vals = [vals] if isinstance(vals, str) else list(vals)
            if vals == ["any"]:
                continue
            for j, s in enumerate(vals):
                if s not in by_name[var].set_names():
                    sub = path + ("when", var) + ((j,) if isinstance(r["when"][var], list) else ())
                    raise marks.error(InputError, f"rule {r['name']}: {var} has no set {s!r} "
                                      f"({', '.join(by_name[var].set_names())})", sub)
            when.append((var, tuple(dict.fromkeys(vals))))
        if r["then"] not in output.set_names():
            raise marks.error(InputError, f"rule {r['name']}: the output has no set {r['then']!r} "
                              f"({', '.join(output.set_names())})", path + ("then",))
        order = {v.name: i for i, v in enumerate(inputs)}
        rules.append(Rule(str(r["name"]), tuple(sorted(when, key=lambda w: order[w[0]])), str(r["then"])))
    for combo in itertools.product(*(v.set_names() for v in inputs)):
        if not any(all(dict(r.when).get(v.name, (c,)).__contains__(c) for v, c in zip(inputs, combo))
                   for r in rules):
            words = ", ".join(f"{v.name} {c}" for v, c in zip(inputs, combo))
            raise marks.error(InputError, f"no rule covers {words}", ("rules",))
    extra = {k: data[k] for k in data if k not in ("format", "version", "name", "description", "method",
                                                   "inputs", "output", "rules")}
    return FuzzyClassifier(str(data.get("name", "classifier")), tuple(inputs), output, (lo, hi), tuple(rules),
                           data.get("description", ""), file, extra)


def load_classifier(path) -> FuzzyClassifier:
    """Read and check a classifier file (see :func:`parse_classifier`)."""
    return parse_classifier(read_text(path, "fuzzy classifier file"), str(path))


_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*( [A-Za-z0-9_.-]+)*")
_RESERVED = {"y", "n", "yes", "no", "true", "false", "on", "off", "null", "any"}


def _scalar(v) -> str:
    if isinstance(v, bool) or v is None:
        return json.dumps(v)
    if isinstance(v, (int, float)):
        return json.dumps(_num(v))
    v = str(v)
    return v if _PLAIN.fullmatch(v) and v.lower() not in _RESERVED else json.dumps(v)


def _flow(v) -> str:
    """A value in YAML flow style (JSON-like, plain words where they are safe)."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_scalar(k)}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    return _scalar(v)


def dump_classifier(clf: FuzzyClassifier, header: str = "") -> str:
    """The YAML text of ``clf`` (inputs, sets and rules in their order, one set or rule a
    line), which :func:`parse_classifier` reads back to an equal classifier."""
    d = clf.to_dict()
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for key in ("format", "version", "name", "description"):
        if key in d:
            lines.append(f"{key}: {_scalar(d[key])}")
    lines.append(f"method: {_flow(d['method'])}")
    lines.append("inputs:")
    for name, spec in d["inputs"].items():
        lines.append(f"  {_scalar(name)}:")
        if spec.get("description"):
            lines.append(f"    description: {_scalar(spec['description'])}")
        lines.append("    sets:")
        lines += [f"      {_scalar(k)}: {_flow(pts)}" for k, pts in spec["sets"].items()]
    out = d["output"]
    lines += ["output:", f"  name: {_scalar(out['name'])}", f"  range: {_flow(out['range'])}", "  sets:"]
    lines += [f"    {_scalar(k)}: {_flow(pts)}" for k, pts in out["sets"].items()]
    lines.append("rules:")
    lines += [f"  - {_flow(r)}" for r in d["rules"]]
    for key, value in d.items():
        if key not in ("format", "version", "name", "description", "method", "inputs", "output", "rules"):
            lines.append(f"{_scalar(key)}: {_flow(value)}")
    return "\n".join(lines) + "\n"
