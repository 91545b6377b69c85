"""Photo-realistic renders of baufix scenes with ground truth (Mitsuba 3, optional extra).

:func:`render_photo` renders a :class:`~baufix_kb.scene3d.model.Scene3D` and returns the
image (BGR, uint8), the instance mask (uint8, part id per pixel, 0 = table) and the truth
dict (format ``photoreal-baufix-truth``, ``docs/photo.md``). :func:`random_scene` draws
random feasible plans, builds them in 3-D and renders them. Mitsuba is imported only when
rendering; without it :class:`MissingRenderer` (a UsageError) says how to install it.
The names below are loaded on first use, so ``import baufix_kb.photo`` stays cheap (the
command line imports it at start-up).
"""
from __future__ import annotations

import importlib

_NAMES = {"Camera": "camera", "fit_distance": "camera", "project": "camera",
          "PRESETS": "presets", "Preset": "presets",
          "random_plans": "random_scenes", "random_scene": "random_scenes",
          "random_scene3d": "random_scenes",
          "MissingRenderer": "render", "random_camera": "render", "render_photo": "render"}

__all__ = sorted(_NAMES)


def __getattr__(name):
    if name in _NAMES:
        return getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
