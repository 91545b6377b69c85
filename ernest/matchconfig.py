"""Costs and weights of graph matching: from a YAML file, from command line options.

The file format (documented in ``docs/matching.md``)::

    costs:
      vertex_deletion: 1
      edge_deletion: 1
      edge_insertion: 10
      charge_incident_edges: false
    weights:          # vertex label components (attribute name -> weight)
      xy: 0
    edge_weights:     # edge label components
      relation: 1
    default_weight: 1 # for components not listed

Every key is optional; the defaults are the thesis' choice (Bauckhage 2002, 4.3.1).
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Mapping

from .errors import InputError, UsageError

if TYPE_CHECKING:  # imported lazily: the CLI adds the options without loading the matcher
    from .matching import EditCosts

__all__ = ["MatchConfig", "config_from_mapping", "load_match_config", "add_cost_options",
           "config_from_args"]


@dataclass(frozen=True)
class MatchConfig:
    """Everything :func:`ernest.matching.error_correcting_subgraph_match` needs besides the graphs."""

    costs: EditCosts = field(default_factory=lambda: _edit_costs())
    weights: Mapping[str, float] = field(default_factory=dict)
    edge_weights: Mapping[str, float] = field(default_factory=dict)
    default_weight: float = 1.0

    def options(self) -> dict:
        """Keyword arguments for the matching functions."""
        return {"costs": self.costs, "weights": dict(self.weights),
                "edge_weights": dict(self.edge_weights), "default_weight": self.default_weight}

    def label_options(self) -> dict:
        """Keyword arguments for the exact matching functions (no costs)."""
        return {"weights": dict(self.weights), "edge_weights": dict(self.edge_weights),
                "default_weight": self.default_weight}

    def to_dict(self) -> dict:
        c = self.costs
        return {"costs": {"vertex_deletion": c.vertex_deletion, "edge_deletion": c.edge_deletion,
                          "edge_insertion": c.edge_insertion,
                          "charge_incident_edges": c.charge_incident_edges},
                "weights": dict(self.weights), "edge_weights": dict(self.edge_weights),
                "default_weight": self.default_weight}


def _edit_costs():
    from .matching import EditCosts
    return EditCosts()


_COST_KEYS = ("vertex_deletion", "edge_deletion", "edge_insertion")


def _number(value: Any, what: str, file) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < 0:
        raise InputError(f"{what} must be a number >= 0, got {value!r}", file=file)
    return float(value)


def _weights(value: Any, what: str, file) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise InputError(f"{what} must be a mapping of attribute names to weights", file=file)
    return {str(k): _number(v, f"{what}.{k}", file) for k, v in value.items()}


def config_from_mapping(data: Any, file: str | None = None,
                        base: MatchConfig | None = None) -> MatchConfig:
    """Validate a parsed YAML document; keys it gives override ``base`` (or the defaults).

    Examples
    --------
    >>> c = config_from_mapping({"costs": {"edge_insertion": 5}, "weights": {"xy": 0}})
    >>> c.costs.edge_insertion, c.costs.vertex_deletion, c.weights
    (5.0, 1.0, {'xy': 0.0})
    """
    base = base or MatchConfig()
    if data is None:
        return base
    if not isinstance(data, dict):
        raise InputError("a cost file must be a mapping with keys costs, weights, edge_weights, "
                         "default_weight", file=file)
    unknown = sorted(set(data) - {"costs", "weights", "edge_weights", "default_weight"}, key=str)
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} (expected costs, weights, edge_weights, "
                         f"default_weight)", file=file)
    costs = base.costs
    raw = data.get("costs")
    if raw is not None:
        if not isinstance(raw, dict):
            raise InputError("costs must be a mapping", file=file)
        bad = sorted(set(raw) - set(_COST_KEYS) - {"charge_incident_edges"}, key=str)
        if bad:
            raise InputError(f"unknown cost {bad[0]!r} (expected {', '.join(_COST_KEYS)}, "
                             f"charge_incident_edges)", file=file)
        changes = {k: _number(raw[k], f"costs.{k}", file) for k in _COST_KEYS if k in raw}
        if "charge_incident_edges" in raw:
            if not isinstance(raw["charge_incident_edges"], bool):
                raise InputError("costs.charge_incident_edges must be true or false", file=file)
            changes["charge_incident_edges"] = raw["charge_incident_edges"]
        costs = replace(costs, **changes)
    weights = {**base.weights, **_weights(data.get("weights"), "weights", file)}
    edge_weights = {**base.edge_weights, **_weights(data.get("edge_weights"), "edge_weights", file)}
    default_weight = base.default_weight
    if "default_weight" in data:
        default_weight = _number(data["default_weight"], "default_weight", file)
    return MatchConfig(costs, weights, edge_weights, default_weight)


def load_match_config(path, base: MatchConfig | None = None) -> MatchConfig:
    """Read a cost/weight YAML file (see the module docstring).

    Raises
    ------
    ernest.errors.InputError
        Naming the file (and line/column for YAML syntax errors).
    """
    name = str(path)
    from .textfiles import read_text
    from .yamlmarks import load_yaml  # imported here: PyYAML is not needed for --help
    data, _ = load_yaml(read_text(path, "cost file"), name)
    if data is None:
        raise InputError("empty cost file", file=name)
    return config_from_mapping(data, file=name, base=base)


def add_cost_options(parser: argparse.ArgumentParser, max_nodes: bool = False) -> None:
    """Add ``--costs FILE``, ``--vertex-deletion`` ... ``--weight NAME=W``, ``--max-seconds``
    (and with ``max_nodes``, ``--max-nodes N``) to a parser."""
    g = parser.add_argument_group("costs and weights (defaults: thesis 4.3.1)")
    g.add_argument("--costs", metavar="FILE.yaml", help="costs and weights (docs/matching.md)")
    g.add_argument("--vertex-deletion", type=float, metavar="C", help="cost of deleting a vertex (1)")
    g.add_argument("--edge-deletion", type=float, metavar="C", help="cost of deleting an edge (1)")
    g.add_argument("--edge-insertion", type=float, metavar="C", help="cost of inserting an edge (10)")
    g.add_argument("--charge-incident-edges", action="store_true", default=None,
                   help="a deleted vertex's edges cost edge deletions too")
    g.add_argument("--weight", action="append", default=[], metavar="NAME=W",
                   help="weight of a vertex label component (repeatable)")
    g.add_argument("--edge-weight", action="append", default=[], metavar="NAME=W",
                   help="weight of an edge label component (repeatable)")
    from .cliutil import positive_seconds
    g.add_argument("--max-seconds", dest="max_seconds", type=positive_seconds, metavar="S",
                   help="stop searching after this long and report the best match found")
    g.add_argument("--time-budget", dest="max_seconds", type=positive_seconds,
                   help=argparse.SUPPRESS)  # the old spelling, for one release
    if not max_nodes:
        return
    from .cliutil import bounded_int
    g.add_argument("--max-nodes", dest="max_nodes", type=bounded_int(1), metavar="N",
                   help="search nodes per matched pair; then the best match found is reported "
                        "(flagged partial, with its proven lower bound)")


def _pairs(items, option) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            w = float(value)
        except ValueError:
            w = -1.0
        if not sep or not name or not math.isfinite(w) or w < 0:
            raise UsageError(f"{option} expects NAME=WEIGHT with a weight >= 0, got {item!r}")
        out[name] = w
    return out


def config_from_args(args: argparse.Namespace, base: MatchConfig | None = None) -> MatchConfig:
    """The configuration of ``base``, overridden by ``--costs FILE`` and then by single options."""
    config = base or MatchConfig()
    if getattr(args, "costs", None):
        config = load_match_config(args.costs, base=config)
    data: dict = {"costs": {}}
    for key in _COST_KEYS:
        value = getattr(args, key, None)
        if value is not None:
            if not math.isfinite(value) or value < 0:
                raise UsageError(f"--{key.replace('_', '-')} must be >= 0")
            data["costs"][key] = value
    if getattr(args, "charge_incident_edges", None):
        data["costs"]["charge_incident_edges"] = True
    data["weights"] = _pairs(getattr(args, "weight", []), "--weight")
    data["edge_weights"] = _pairs(getattr(args, "edge_weight", []), "--edge-weight")
    return config_from_mapping(data, base=config)
