"""The frames of a construction as physically based photos (Mitsuba 3, the ``photo`` extra).

One 3-D scene holds every table object of the construction (each sub-assembly and finished
assembly laid out in 3-D, each part loose) at its own place on the table; one camera, table
and light serve every frame; each frame renders the objects on the table then (and, in the
last frame of a ``hidden`` sequence, the finished assembly without its hidden part).
Slow: a frame takes seconds at the preset's samples.
"""
from __future__ import annotations

import numpy as np

from ..plans import parse_plan
from ..scene3d.model import Scene3D

#: renderer preset of the flat renderer -> photo preset
PHOTO_PRESET = {"easy": "a", "medium": "b", "hard": "c"}


def _table_scene(c, plans, seed):
    """A Scene3D with every table object and the map part index -> (object id, plan name)."""
    from ..scene3d.scene import build_scene
    assemblies = [oid for oid, o in c.objects.items() if o.kind == "assembly"]
    parts = [oid for oid, o in c.objects.items() if o.kind == "part"]
    specs = [parse_plan(c.objects[oid].plan) for oid in assemblies]
    loose = [dict(kind=c.objects[oid].label) for oid in parts]
    scene = build_scene(specs, loose=loose, seed=seed, extent_mm=(380.0, 285.0), gap_mm=10.0)
    owner = {}
    k_loose = 0
    for p in scene.parts:
        if p.assembly is not None:
            owner[p.id] = (assemblies[p.assembly], p.name)
        else:
            k_loose = int(p.name.rsplit("-", 1)[-1]) - 1
            oid = parts[k_loose]
            owner[p.id] = (oid, c.objects[oid].parts[0])
    # the same colour for a part wherever it appears (as a loose part or in an assembly)
    colour = {}
    for p in scene.parts:
        oid, name = owner[p.id]
        key = (c.objects[oid].assembly, name)
        colour.setdefault(key, p.color)
        p.color = colour[key]
    return scene, owner


def render_photo_frames(c, plans, frames_of, hidden, seed, preset, size, samples=None):
    from ..photo.render import random_camera, render_photo
    difficulty = PHOTO_PRESET.get(preset, "a")
    scene, owner = _table_scene(c, plans, seed)
    camera = random_camera(scene, np.random.default_rng([int(seed), 3]), difficulty, size)
    images, truths = [], []
    last = len(frames_of) - 1
    for fi, (table, _step) in enumerate(frames_of):
        keep = set(table)
        parts = [p for p in scene.parts if owner[p.id][0] in keep
                 and not (fi == last and hidden and owner[p.id] == (hidden[0], hidden[1]))]
        sub = Scene3D(parts, scene.assemblies, scene.loose, scene.table)
        image, _mask, truth = render_photo(sub, camera, seed=int(seed), size=size, samples=samples,
                                           difficulty=difficulty, table=scene.table, clutter=0,
                                           mitsuba_seed=int(seed) * 1000 + fi)
        for e in truth["parts"]:
            e["object"], e["name"] = owner[e["id"]]
            e["assembly"] = None
            e["visible_fraction"] = 1.0 if e.get("visible_px") else 0.0
        images.append(image)
        truths.append({"parts": truth["parts"], "scale": None, "jpeg": truth.get("jpeg"),
                       "clutter": [], "camera": truth.get("camera")})
    return images, truths
