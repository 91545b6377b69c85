"""The worked KB of docs/kb-format.md, run as written."""
import re
from pathlib import Path

import yaml

from ernest import Dataset, Primitive, analyze, loads_kb

DOC = Path(__file__).resolve().parents[1] / "docs" / "kb-format.md"


def blocks():
    return re.findall(r"```yaml\n(.*?)```", DOC.read_text(), re.S)


def test_worked_example_agrees_and_rejects_disagreement():
    kb = loads_kb(blocks()[0], "kb-format.md")
    prims = yaml.safe_load(blocks()[1])["primitives"]
    ds = Dataset([Primitive(p["id"], p["concept"], {"number": p["number"]}) for p in prims])
    r = analyze(kb, ds)
    assert r.accepted and r.best.root.attributes["number"] == "sg"
    bad = Dataset([Primitive("w1", "DET", {"number": "pl"}), Primitive("w2", "N", {"number": "sg"})])
    r = analyze(kb, bad)
    assert not r.accepted
    reasons = [d["reason"] for _, d in r.tree.nodes(data=True) if d["status"] == "pruned"]
    assert any("agreement" in x for x in reasons)
    single = analyze(kb, Dataset([Primitive("w", "N", {"number": "pl"})]))
    assert single.accepted and single.best.root.attributes["number"] == "pl"
