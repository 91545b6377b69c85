"""Rhomb-nuts at the flat renderer's smallest scale: faces 3 px across, opened with a cross."""
import numpy as np

from baufix_kb.vision import segment as S
from flat_scenes import parts_found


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
    found, total = parts_found(seeds, "RNUT")
    monkeypatch.setattr(S, "SMALL_FACE_WIDTH", 3.5)
    narrow, _ = parts_found(seeds, "RNUT")
    monkeypatch.setattr(S, "FG_OPEN", np.ones((3, 3), np.uint8))
    square, _ = parts_found(seeds, "RNUT")
    assert found > narrow > square and found >= total - 1     # (24, 23, 20 of 24)


SEEDS = (331, 913, 914)
