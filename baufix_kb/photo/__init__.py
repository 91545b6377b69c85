"""Photo-realistic renders of baufix scenes with ground truth (Mitsuba 3, optional extra).

:func:`render_photo` renders a :class:`~baufix_kb.scene3d.model.Scene3D` and returns the
image (BGR, uint8), the instance mask (uint8, part id per pixel, 0 = table) and the truth
dict (format ``photoreal-baufix-truth``, ``docs/photo.md``). :func:`random_scene` draws
random feasible plans, builds them in 3-D and renders them. Mitsuba is imported only when
rendering; without it :class:`MissingRenderer` (a UsageError) says how to install it.
"""
from __future__ import annotations

from .camera import Camera, fit_distance, project
from .presets import PRESETS, Preset
from .random_scenes import random_plans, random_scene, random_scene3d
from .render import MissingRenderer, random_camera, render_photo

__all__ = ["Camera", "fit_distance", "project", "PRESETS", "Preset", "render_photo",
           "random_scene", "random_scene3d", "random_plans", "random_camera", "MissingRenderer"]
