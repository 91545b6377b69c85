"""Rings at the flat renderer's smallest scale: the outline found by a cross-shaped opening."""
from collections import Counter

import numpy as np

from baufix_kb.vision import segment as S
from flat_scenes import eight_per_image, parts_found


def test_diagonal_ring_outline_survives_the_opening():
    """A ring at 0.9 px/mm is a band of dark purple outline about 3 px wide; running
    diagonally, a 3 x 3 square opening leaves a few pixels of it, the cross keeps it."""
    band = np.zeros((24, 24), np.uint8)
    for k in range(4, 20):
        band[k, k - 1:k + 2] = 1                       # 3 px across, along the diagonal
    square = S.cv2.morphologyEx(band, S.cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    cross = S.cv2.morphologyEx(band, S.cv2.MORPH_OPEN, S.RIM_OPEN)
    assert square.sum() < 0.5 * band.sum() <= cross.sum()


def test_small_rings_found_on_eight_per_image_drawings(monkeypatch):
    """Eight 3-bolt assemblies per 640x480 image (0.9-1.2 px/mm): rings found as their outline
    (before, with the square opening, fewer)."""
    seeds = (902, 908, 909)
    found, total = parts_found(seeds, "RING", same_label=True)
    monkeypatch.setattr(S, "RIM_OPEN", np.ones((3, 3), np.uint8))
    before, total_before = parts_found(seeds, "RING", same_label=True)
    assert total == total_before == 13
    assert found >= 9 and before <= found - 4          # (square: 4 of 13)


def _rings_merged(seeds):
    """Pairs of truth rings found in one region, on 8 random 3-bolt assemblies per seed."""
    merged = 0
    for truth, _data, m in eight_per_image(seeds):
        rids = [m.get(p["id"]) for p in truth["parts"] if p["label"] == "RING"]
        merged += sum(n - 1 for n in Counter(r for r in rids if r).values())
    return merged


def test_two_rings_side_by_side_are_two_regions(monkeypatch):
    """Two rings side by side on a bolt at 0.9 px/mm are one stout region of outline (18 by 10
    mm, no face inside to split it by); cut along its major axis, they are two."""
    seeds = SIDE_BY_SIDE_SEEDS
    after = _rings_merged(seeds)
    monkeypatch.setattr(S, "SPLIT_SIDE_BY_SIDE", False)
    before = _rings_merged(seeds)
    assert before == 3 and after == 0


SIDE_BY_SIDE_SEEDS = (311, 314, 910)
