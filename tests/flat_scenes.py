"""Shared scenes of the flat-renderer tests: eight random 3-bolt assemblies per 640×480
image (the renderer's smallest scale, 0.9-1.2 px/mm), segmented and matched to the truth;
and the evaluation's success on one cluster of a rendered scene."""
from baufix_kb.planar import random_planar_plan
from baufix_kb.vision.evaluate import match
from baufix_kb.vision.render import render_scene
from baufix_kb.vision.segmenter import segment_image


def eight_per_image(seeds):
    """Per seed (truth, regions dict, region id of each truth part or None) of the drawing
    of ``random_planar_plan(3, seed * 10 + j)``, j = 0..7 (easy, no loose parts)."""
    for seed in seeds:
        plans = [random_planar_plan(3, seed * 10 + j) for j in range(8)]
        image, truth = render_scene(plans, seed=seed, difficulty="easy", loose=0)
        data = segment_image(image)
        yield truth, data, match(data, truth)


def parts_found(seeds, label, same_label=False):
    """(found, total): the well visible truth parts of ``label`` (over 90 % visible) that a
    region matches (with ``same_label``, a region of that label)."""
    found = total = 0
    for truth, data, m in eight_per_image(seeds):
        by = {r["id"]: r for r in data["regions"]}
        parts = [p for p in truth["parts"] if p["label"] == label and p["visible_fraction"] > 0.9]
        total += len(parts)
        found += sum(m.get(p["id"]) is not None and
                     (not same_label or by[m[p["id"]]]["label"] == label) for p in parts)
    return found, total


def corrected_success(seed, preset, cluster) -> bool:
    """Whether ``ernest evaluate``'s corrected input (truth labels) gets cluster ``cluster``
    of the flat scene of ``seed`` and ``preset`` right."""
    from baufix_kb import evaluation as ev
    scene = ev.make_scene(ev.SceneSpec(f"flat-{preset}-{seed}", "flat", seed, preset))
    tasks = ev.cluster_tasks(ev._kb(), ev.corrected_input(scene), scene, "corrected")
    return next(t.success for t in tasks if t.cluster == cluster)
