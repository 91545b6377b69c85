"""Which segmenter an image gets: :func:`segment_image` chooses between the colour classes
for flat drawings (:mod:`.segment`) and the learned classifier for camera images
(:mod:`.photoseg`). A module of its own, so that neither of those imports the other.
"""
from __future__ import annotations

import os

import numpy as np

from . import photoseg


def segment_image(image: np.ndarray, method: str = "auto") -> dict:
    """Segment a BGR image (uint8, H x W x 3) into labeled regions.

    ``method`` is ``"colour"`` (the colour classes of :mod:`.segment`, made for the flat
    drawings of :func:`~.render.render_scene`), ``"photo"`` (the learned pixel classifier
    of :mod:`.photoseg`, for camera images) or ``"auto"``: the network's domain head says
    whether the image is a flat drawing (mean probability above
    :data:`.photoseg.FLAT_THRESHOLD` on the image scaled to :data:`.photoseg.DOMAIN_SIZE`;
    then ``"colour"``) or a photograph. Without the
    model file ``"auto"`` falls back to ``"colour"``.

    Returns the ``regions.json`` dict: image size, regions (``id``, ``label``, ``color``,
    ``confidence``, ``alternatives``, ``polygon``, ``center``, ``area``, ``axis``,
    ``features``, ``adjacent``, ``cluster``), ``clusters`` and ``adjacency``.

    Raises
    ------
    InputError
        If ``image`` is not an 8-bit BGR array of 8..8192 pixels a side
        (:func:`~baufix_kb.vision.imageio.read_image` gives such arrays).
    """
    from .segment import _checked_image, segment_colour
    image = _checked_image(image)
    if method not in ("auto", "colour", "photo"):
        raise ValueError(f"unknown segmentation method {method!r}")
    if method != "colour":
        if method == "photo" or os.path.exists(photoseg.MODEL_PATH):
            seg = photoseg.default_segmenter()
            if method == "photo" or seg.domain(image) <= photoseg.FLAT_THRESHOLD:
                return seg.segment(image)
    return segment_colour(image)
