"""Rhomb-nuts at the flat renderer's smallest scale: faces 3 px across, opened with a cross."""
import numpy as np

from baufix_kb.planar import random_planar_plan
from baufix_kb.vision import segment as S
from baufix_kb.vision.evaluate import match
from baufix_kb.vision.render import render_scene
from baufix_kb.vision.segmenter import segment_image


def _found(seeds, label):
    found = total = 0
    for seed in seeds:
        plans = [random_planar_plan(3, seed * 10 + j) for j in range(8)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        data = segment_image(image)
        m, by = match(data, truth), {r["id"]: r for r in data["regions"]}
        parts = [p for p in truth["parts"] if p["label"] == label and p["visible_fraction"] > 0.9]
        total += len(parts)
        found += sum(m.get(p["id"]) is not None for p in parts)
    return found, total


def test_diagonal_small_face_is_a_component(monkeypatch):
    """A rhomb-nut at 0.9 px/mm: an orange face 3 px across running diagonally, in its outline
    (dark, blurred to wood where it meets the face). The square opening leaves too little
    of it for a region, the cross keeps it."""
    orange = 4 + S.COLOUR_CLASSES.index("orange")
    cls = np.full((30, 30), S.BACKGROUND, np.uint8)
    for k in range(4, 26):
        cls[k, k - 4:k + 5] = S.DARK                      # the outline
    for k in range(10, 19):
        cls[k, k - 2:k + 2] = S.WOOD                      # the outline blurred into the face
    for k in range(11, 18):
        cls[k, k - 1:k + 2] = orange                      # the face, 21 px
    def faces():
        return [c for c in S.components(cls, 40) if c[0] == orange]
    assert len(faces()) == 1
    monkeypatch.setattr(S, "FG_OPEN", np.ones((3, 3), np.uint8))
    assert faces() == []


def test_small_rhomb_nuts_found_on_eight_per_image_drawings(monkeypatch):
    """Eight 3-bolt assemblies per 640x480 image: rhomb-nuts found (before, with the square
    opening and every region at least 3.5 px wide, fewer)."""
    seeds = SEEDS
    found, total = _found(seeds, "RNUT")
    monkeypatch.setattr(S, "SMALL_FACE_WIDTH", 3.5)
    narrow, _ = _found(seeds, "RNUT")
    monkeypatch.setattr(S, "FG_OPEN", np.ones((3, 3), np.uint8))
    square, _ = _found(seeds, "RNUT")
    assert found > narrow > square and found >= total - 1     # (24, 23, 20 of 24)


SEEDS = (331, 913, 914)
