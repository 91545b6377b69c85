"""Photo-realistic renders of baufix scenes with ground truth (Mitsuba 3, optional extra).

:func:`render_photo` renders a :class:`~baufix_kb.scene3d.model.Scene3D` and returns the
image (BGR, uint8), the instance mask (uint8, part id per pixel, 0 = table) and the truth
dict (format ``photoreal-baufix-truth``, ``docs/photo.md``). :func:`random_scene` draws
random feasible plans and renders them. Mitsuba is imported only when rendering; without it
:class:`MissingRenderer` says how to install it.
"""
from __future__ import annotations

from .camera import Camera, fit_distance, project
from .presets import PRESETS, Preset

__all__ = ["Camera", "fit_distance", "project", "PRESETS", "Preset", "render_photo",
           "random_scene", "MissingRenderer"]


def __getattr__(name):
    if name in ("render_photo", "MissingRenderer", "random_camera"):
        from . import render
        return getattr(render, name)
    if name == "random_scene":
        from .random_scene import random_scene
        return random_scene
    raise AttributeError(name)
