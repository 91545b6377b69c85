"""A bolt in a cube of its colour, the outline between them blurred away: cut at the neck."""
import numpy as np

from baufix_kb import evaluation as E
from baufix_kb.vision import segment as S
from baufix_kb.vision.evaluate import match


def _bolts_in_cubes_of_their_colour(seeds):
    """(separate, merged) over the bolts whose chain enters a cube of the bolt's colour."""
    separate = merged = 0
    for k in seeds:                       # scene k of the run from 600000 (presets in turn)
        spec = E.generated_specs(k + 1, 600000)[k]
        scene = E.make_scene(spec)
        data = E.real_input(scene)
        m, by = match(data, scene.truth), {r["id"]: r for r in data["regions"]}
        parts = {p["name"]: p for p in scene.truth["parts"]}
        for a in scene.truth["assemblies"]:
            for bolt, chain in a["chains"].items():
                b, c = parts[bolt], parts[chain[-1]]
                if c["label"] != "CUBE" or c["color"] != b["color"]:
                    continue
                rb, rc = m.get(b["id"]), m.get(c["id"])
                if rb is None or rc is None:
                    continue
                if rb == rc:
                    merged += 1
                elif by[rb]["label"] == "BOLT" and by[rc]["label"] == "CUBE":
                    separate += 1
    return separate, merged


def test_a_cut_at_the_neck_parts_a_bolt_from_its_cube(monkeypatch):
    """Hard and very hard drawings (blurred, 1.5-2.5 px/mm): without the cut, bolts and the
    cubes of their colour they enter are often one region."""
    seeds = [3, 7, 42, 91, 99]
    separate, merged = _bolts_in_cubes_of_their_colour(seeds)
    monkeypatch.setattr(S, "SPLIT_NECKS", False)
    separate0, merged0 = _bolts_in_cubes_of_their_colour(seeds)
    assert merged0 - merged >= 3 and separate - separate0 >= 3


def test_a_square_cube_or_a_bolt_alone_is_not_cut():
    cube = np.zeros((40, 40), bool)
    cube[5:35, 5:35] = True
    cube[17:23, 17:23] = False                                    # its hole
    assert len(S.split_at_neck((4, (0, 0, 40, 40), cube), 40)) == 1
    t = np.zeros((40, 40), bool)
    t[5:12, 5:35] = True                                          # a bolt's head
    t[12:22, 16:24] = True                                        # and neck
    assert len(S.split_at_neck((4, (0, 0, 40, 40), t), 20)) == 1
