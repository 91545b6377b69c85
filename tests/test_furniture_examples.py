"""The example scenes' structures are those stored next to them (examples/furniture/*.structures.txt)."""
from __future__ import annotations

import pathlib

import pytest

from furniture_kb import analyze_scene
from furniture_kb.report import structures_text, summarize

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples" / "furniture"
CASES = [("fig3-28", "furniture"), ("two-tables", "furniture"), ("several-tables", "furniture"),
         ("room", "room")]


@pytest.mark.parametrize("name, kb", CASES)
def test_example_structures(name, kb):
    result = analyze_scene(str(EXAMPLES / f"{name}.yaml"), kb, record_tree=False)
    assert structures_text(result, summarize(result)) == \
        (EXAMPLES / f"{name}.structures.txt").read_text(encoding="utf-8")


def test_every_example_has_a_case():
    scenes = {p.stem for p in EXAMPLES.glob("*.yaml")}
    assert scenes == {n for n, _ in CASES}
