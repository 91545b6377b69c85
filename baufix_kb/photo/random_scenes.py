"""Random photo scenes: random feasible plans (:mod:`baufix_kb.generate`), built in 3-D
(:mod:`baufix_kb.scene3d`) and rendered (:func:`~.render.render_photo`).

``random_scene(seed, difficulty, size)`` is what training-data generators call: it returns
``(image BGR uint8, mask uint8, truth dict)``, the same for the same arguments.
"""
from __future__ import annotations

import random

import numpy as np

from ernest.errors import InputError, UsageError

from .presets import preset as get_preset


def build(specs, loose=None, seed: int = 0, difficulty: str = "b"):
    """A :class:`~baufix_kb.scene3d.model.Scene3D` of ``specs`` (plan texts, parsed plans or
    specs) and ``loose`` parts (a ``--loose`` spec string, a count or a list), by
    :func:`baufix_kb.scene3d.scene.build_scene` over the preset's table area and gap."""
    from baufix_kb.scene3d.scene import build_scene
    pre = get_preset(difficulty)
    return build_scene(list(specs), loose=loose, seed=int(seed), extent_mm=pre.extent_mm,
                       gap_mm=pre.gap_mm)


def random_plans(rng: np.random.Generator, difficulty: str = "b") -> list:
    """Plan texts of random feasible assemblies with the preset's numbers of assemblies and
    bolts."""
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    pre = get_preset(difficulty)
    n = int(rng.integers(pre.assemblies[0], pre.assemblies[1] + 1))
    return [assembly_plan(random_assembly(int(rng.integers(pre.bolts[0], pre.bolts[1] + 1)),
                                          random.Random(int(rng.integers(0, 2 ** 31)))))
            for _ in range(n)]


def random_scene3d(seed: int, difficulty: str = "b", tries: int = 20):
    """A random Scene3D for a preset: plans that cannot be built in 3-D are drawn again."""
    rng = np.random.default_rng([int(seed), 7])
    pre = get_preset(difficulty)
    last = None
    for _ in range(tries):
        plans = random_plans(rng, difficulty)
        loose = int(rng.integers(pre.loose[0], pre.loose[1] + 1))
        try:
            return build(plans, loose=loose or None, seed=int(rng.integers(0, 2 ** 31)),
                         difficulty=difficulty)
        except (InputError, UsageError) as exc:          # not buildable in 3-D, or no room
            last = exc
    raise last


def random_scene(seed: int, difficulty: str = "b", size=(640, 480), samples: int | None = None,
                 **kwargs):
    """Render a random scene of preset ``difficulty``; ``(image, mask, truth)``.

    Extra keyword arguments go to :func:`~.render.render_photo` (e.g. ``table=``,
    ``jpeg=``, ``noise=``).
    """
    from .render import render_photo
    scene = random_scene3d(seed, difficulty)
    image, mask, truth = render_photo(scene, seed=int(seed), size=size, samples=samples,
                                      difficulty=difficulty, **kwargs)
    truth["id"] = f"{difficulty}-{int(seed)}"
    return image, mask, truth
