"""Stereo reconstruction from two mating feature graphs with image coordinates.

Bauckhage (2002), 4.3.2: the graphs of the left and the right view of an assembly are matched
with the coordinate weight 0, which yields pairs of corresponding feature coordinates. A
symmetric assembly has several zero-cost matches (automorphisms, Fig. 4.10); the right one is
the one whose displacements ``d_i = |x_l,i - x_r,i|`` vary least (smallest standard deviation
``sigma``), since a rectified stereo pair shifts every feature by about the same disparity
while a wrong automorphism reflects features about a centre. The depth of a feature is then
``z = f * b / d`` with focal length ``f``, baseline ``b`` and disparity ``d = x_l - x_r``.

Examples
--------
>>> from baufix_kb.plans import parse_plan
>>> from baufix_kb.mfg import plan_to_graph
>>> left = plan_to_graph(parse_plan(
...     "ASSEMBLY(HighestLevel) BOLT1[red](100,50) CUBE1[yellow](100,80) (BOLT1)(100,70) () () ()"))
>>> right = plan_to_graph(parse_plan(
...     "ASSEMBLY(HighestLevel) BOLT1[red](80,50) CUBE1[yellow](80,80) (BOLT1)(80,70) () () ()"))
>>> r = reconstruct(left, right, focal=500, baseline=0.1)
>>> r.sigma, r.points["BOLT1"]["disparity"], round(r.points["BOLT1"]["xyz"][2], 3)
(0.0, 20.0, 2.5)
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ernest.errors import InputError
from ernest.matchconfig import MatchConfig
from ernest.matching import error_correcting_subgraph_match, isomorphisms

from .mfg import MATCH_WEIGHTS

__all__ = ["StereoResult", "reconstruct", "displacement_sigma", "depth"]

#: At most this many zero-cost correspondences are compared.
MAX_ALTERNATIVES = 10000


@dataclass
class StereoResult:
    """Correspondences and 3-D positions.

    Attributes
    ----------
    mapping : dict
        Left vertex -> right vertex of the chosen correspondence.
    sigma : float
        Standard deviation of its displacement lengths.
    distance : float
        Subgraph distance of the match (0 when both views give the same graph).
    alternatives : int
        How many equally cheap correspondences were compared (automorphisms).
    sigmas : list of float
        Their sigmas, sorted.
    points : dict
        Left vertex -> ``{"right", "xy_left", "xy_right", "disparity", "xyz"}`` for the
        vertices with coordinates in both views; ``xyz`` is None where the disparity is not
        positive.
    """

    mapping: dict
    sigma: float
    distance: float
    alternatives: int
    sigmas: list = field(default_factory=list)
    points: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"distance": self.distance, "sigma": self.sigma,
                "alternatives": self.alternatives, "sigmas": self.sigmas,
                "mapping": self.mapping, "points": self.points}


def _xy(g, v):
    xy = g.nodes[v].get("xy")
    if xy is None:
        return None
    return float(xy[0]), float(xy[1])


def displacement_sigma(left: nx.DiGraph, right: nx.DiGraph, mapping: dict) -> float:
    """Population standard deviation of ``|x_l - x_r|`` over mapped vertices with coordinates (4.3.2).

    Examples
    --------
    >>> a = nx.DiGraph(); a.add_node(1, xy=(0, 0)); a.add_node(2, xy=(10, 0))
    >>> b = nx.DiGraph(); b.add_node(1, xy=(5, 0)); b.add_node(2, xy=(15, 0))
    >>> displacement_sigma(a, b, {1: 1, 2: 2}), displacement_sigma(a, b, {1: 2, 2: 1})
    (0.0, 5.0)
    """
    d = []
    for u, v in mapping.items():
        p, q = _xy(left, u), _xy(right, v)
        if p is not None and q is not None:
            d.append(math.hypot(p[0] - q[0], p[1] - q[1]))
    if not d:
        return math.inf
    return float(np.std(d))


def depth(disparity: float, focal: float, baseline: float) -> float | None:
    """``z = f * b / d`` for a rectified pair (4.3.2); None unless ``d > 0``.

    >>> depth(20, 500, 0.1)
    2.5
    """
    if disparity <= 0:
        return None
    return focal * baseline / disparity


def reconstruct(left: nx.DiGraph, right: nx.DiGraph, focal: float, baseline: float,
                config: MatchConfig | None = None, principal_point=(0.0, 0.0),
                time_budget: float | None = None) -> StereoResult:
    """Corresponding features and their 3-D positions from a left and a right view (4.3.2).

    The views are matched with the image coordinates weighted 0; among the cheapest
    correspondences (all exact isomorphisms if the graphs are isomorphic, else the
    equally cheap error-correcting matches) the one with the smallest displacement sigma is
    chosen. A feature at left image position ``(x, y)`` (relative to the principal point) with
    disparity ``d = x_l - x_r`` lies at ``(x z / f, y z / f, z)`` with ``z = f b / d``.

    Raises
    ------
    ernest.errors.InputError
        If ``focal`` or ``baseline`` is not positive, or no vertex has coordinates in both views.
    """
    if not (focal > 0 and math.isfinite(focal)) or not (baseline > 0 and math.isfinite(baseline)):
        raise InputError("focal length and baseline must be positive numbers")
    try:
        cx, cy = (float(v) for v in principal_point)
    except (TypeError, ValueError):
        raise InputError("the principal point must be two numbers") from None
    if not (math.isfinite(cx) and math.isfinite(cy)):
        raise InputError("the principal point must be two finite numbers")
    for view, g in (("left", left), ("right", right)):
        for v, xy in g.nodes(data="xy"):
            if xy is not None and not (len(xy) == 2 and all(
                    isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in xy)):
                raise InputError(f"{view} view: vertex {v}: image coordinates must be two finite numbers")
    config = config or MatchConfig(weights=dict(MATCH_WEIGHTS))
    weights = dict(config.weights)
    weights["xy"] = 0.0
    config = MatchConfig(config.costs, weights, config.edge_weights, config.default_weight)
    candidates = list(itertools.islice(isomorphisms(left, right, **config.label_options()),
                                       MAX_ALTERNATIVES))
    distance = 0.0
    if not candidates:
        r = error_correcting_subgraph_match(left, right, **config.options(),
                                            max_alternatives=MAX_ALTERNATIVES - 1,
                                            time_budget=time_budget)
        distance = r.distance
        candidates = [r.mapping] + r.alternatives
    scored = sorted(((displacement_sigma(left, right, m), k) for k, m in enumerate(candidates)))
    sigma, best = scored[0]
    mapping = candidates[best]
    points = {}
    for u in left.nodes:
        v = mapping.get(u)
        if v is None:
            continue
        p, q = _xy(left, u), _xy(right, v)
        if p is None or q is None:
            continue
        d = p[0] - q[0]
        z = depth(d, focal, baseline)
        xyz = None if z is None else [(p[0] - cx) * z / focal, (p[1] - cy) * z / focal, z]
        points[u] = {"right": v, "xy_left": list(p), "xy_right": list(q), "disparity": d,
                     "xyz": xyz}
    if not points:
        raise InputError("no feature has image coordinates in both views")
    return StereoResult(mapping=mapping, sigma=sigma, distance=distance,
                        alternatives=len(candidates), sigmas=[s for s, _ in scored],
                        points=points)
