"""Stereo reconstruction (baufix_kb.stereo, 4.3.2) and ``ernest stereo``."""
import json
import random
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from ernest.cli import main
from ernest.errors import InputError
from ernest.matching import isomorphisms
from baufix_kb.mfg import MATCH_WEIGHTS, plan_to_graph
from baufix_kb.plans import parse_plan
from baufix_kb.stereo import depth, displacement_sigma, reconstruct

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "baufix" / "stereo"
SYMMETRIC = ("ASSEMBLY(HighestLevel) BOLT2[red](300,40) ASSEMBLY(ComplexMisc) BOLT1[red](100,40) "
             "BAR1 (BOLT1,a)(100,60) ()(150,60) ()(200,60) ()(250,60) (BOLT2,a)(300,60) "
             "CUBE1[yellow](100,100) (BOLT1)(100,80) () () () "
             "CUBE2[yellow](300,100) (BOLT2)(300,80) () () ()")


def right_view(left, shift, swap, noise, seed=0):
    """The left graph seen from the right: coordinates shifted by -shift (+ noise), vertices
    renamed by the automorphism ``swap`` (so that names do not tell the correspondence)."""
    rng = random.Random(seed)
    right = nx.relabel_nodes(left, swap, copy=True)
    for v in left:
        x, y = left.nodes[v]["xy"]
        right.nodes[swap[v]]["xy"] = (x - shift + rng.uniform(-noise, noise),
                                      y + rng.uniform(-noise, noise))
    return right


def test_picks_the_automorphism_with_constant_disparity():
    left = plan_to_graph(parse_plan(SYMMETRIC))
    autos = list(isomorphisms(left, left, weights=MATCH_WEIGHTS))
    assert len(autos) == 2                                     # Fig. 4.10: two automorphisms
    swap = next(a for a in autos if any(k != v for k, v in a.items()))
    right = right_view(left, 40.0, swap, noise=1.5)
    r = reconstruct(left, right, focal=800, baseline=0.12)
    assert r.distance == 0 and r.alternatives == 2
    assert r.mapping == swap                                   # not the identity of names
    assert r.sigma == min(r.sigmas) and r.sigmas[1] > 10 * r.sigmas[0]
    assert r.sigma == pytest.approx(displacement_sigma(left, right, swap))
    for u, pt in r.points.items():
        d = left.nodes[u]["xy"][0] - right.nodes[swap[u]]["xy"][0]
        z = 800 * 0.12 / d
        assert pt["disparity"] == pytest.approx(d)
        assert pt["xyz"] == pytest.approx([left.nodes[u]["xy"][0] * z / 800,
                                           left.nodes[u]["xy"][1] * z / 800, z])
        assert z == pytest.approx(800 * 0.12 / 40, rel=0.05)


def test_error_correcting_alternatives_when_views_differ():
    left = plan_to_graph(parse_plan(SYMMETRIC))
    swap = next(a for a in isomorphisms(left, left, weights=MATCH_WEIGHTS)
                if any(k != v for k, v in a.items()))
    right = right_view(left, 25.0, swap, noise=0.5, seed=3)
    right.remove_node(swap["BAR1.3"])                          # the middle hole is not seen
    r = reconstruct(left, right, focal=500, baseline=0.1)
    assert r.distance == 1 and r.alternatives >= 2
    assert all(r.mapping[u] == swap[u] for u in r.mapping)
    assert all(abs(p["disparity"] - 25) < 1.5 for p in r.points.values())


def test_depth_and_bad_parameters():
    assert depth(20, 500, 0.1) == 2.5 and depth(0, 500, 0.1) is None and depth(-3, 1, 1) is None
    left = plan_to_graph(parse_plan(SYMMETRIC))
    with pytest.raises(InputError):
        reconstruct(left, left, focal=0, baseline=1)
    bare = plan_to_graph(parse_plan("ASSEMBLY(HighestLevel) BOLT1 RNUT1 (BOLT1)"))
    with pytest.raises(InputError):
        reconstruct(bare, bare, focal=1, baseline=1)


def test_cli(capsys, tmp_path):
    left, right = str(EXAMPLES / "left.txt"), str(EXAMPLES / "right.txt")
    assert main(["stereo", left, right, "--focal", "800", "--baseline", "0.12", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["alternatives"] == 2 and out["sigma"] < 2 and out["distance"] == 0
    assert out["mapping"]["BOLT1"] == "BOLT2" and out["mapping"]["CUBE1"] == "CUBE2"
    zs = [p["xyz"][2] for p in out["points"].values()]
    assert np.allclose(zs, 800 * 0.12 / 40, rtol=0.05)
    assert main(["stereo", left, right, "--focal", "800", "--baseline", "0.12"]) == 0
    assert "sigma" in capsys.readouterr().out
    assert main(["stereo", left, right, "--focal", "-1", "--baseline", "0.12"]) == 2
    assert main(["stereo", left, str(tmp_path / "nope.txt"), "--focal", "1", "--baseline", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "nope.txt" in err[1]
