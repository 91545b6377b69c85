"""The second opinion on a photo region's kind: a small classifier of the region's crop.

The pixel classifier of :mod:`.photoseg` sees a few dozen pixels around each pixel; a
region's label is the mean over its pixels. That confuses kinds whose difference is the
whole outline: a bolt's domed head and a cube's face, an orange bolt and a rhomb-nut. The
crop classifier (``baufix_kb/models/photoparts.onnx``, trained by ``tools/train_photoparts.py``)
sees the whole region at once: its bounding square (:data:`MARGIN` times its larger
side, plus :data:`PAD` pixels at 320×240) resized to :data:`SIZE` × :data:`SIZE`, with five channels:
the colour image (B, G, R in 0..1), the region's mask, and the square's side relative to the
image (its log, the same in every pixel: how large the part is). It gives a distribution
over the seven part kinds (:data:`.photoseg.PART_CLASSES`), which :mod:`.photoseg`
multiplies into the pixel classifier's (``PART_WEIGHT``).

The same :func:`region_crop` makes the training crops and the crops at analysis time.

Examples
--------
>>> import numpy as np
>>> image = np.full((60, 80, 3), 200, np.uint8); image[20:30, 30:50] = (0, 0, 255)
>>> mask = np.ones((10, 20), bool)
>>> c = region_crop(image, mask, 30, 20)
>>> c.shape, c.dtype.name
((5, 40, 40), 'float32')
>>> round(float(c[3].mean()), 2), round(float(c[2, 20, 20]), 2), round(float(c[0, 20, 20]), 2)
(0.26, 1.0, 0.0)
"""
from __future__ import annotations

import os

import cv2
import numpy as np

#: crop side in pixels, the bounding square's margin factor and padding (pixels of a
#: :data:`REFERENCE_AREA` image: scaled with the image, so that a crop does not depend on
#: the resolution)
SIZE = 40
MARGIN = 1.3
PAD = 6
REFERENCE_AREA = 320 * 240
MODEL_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "models", "photoparts.onnx")


def _window(img: np.ndarray, x: int, y: int, side: int) -> np.ndarray:
    """The ``side`` × ``side`` window of ``img`` at (x, y), edge pixels repeated outside."""
    H, W = img.shape[:2]
    sub = img[max(0, y):min(H, y + side), max(0, x):min(W, x + side)]
    t, b = max(0, -y), max(0, y + side - H)
    left, r = max(0, -x), max(0, x + side - W)
    if t or b or left or r:
        sub = cv2.copyMakeBorder(sub, t, b, left, r, cv2.BORDER_REPLICATE)
    return sub


def region_crop(image: np.ndarray, mask: np.ndarray, x0: int, y0: int,
                size: int = SIZE) -> np.ndarray:
    """The classifier's input (5 × size × size, float32) for the region whose pixel mask
    ``mask`` (a bounding-box crop) lies at (``x0``, ``y0``) of the BGR ``image``."""
    H, W = image.shape[:2]
    h, w = mask.shape
    side = int(round(max(h, w) * MARGIN + PAD * np.sqrt(H * W / REFERENCE_AREA)))
    x = int(round(x0 + w / 2.0 - side / 2.0))
    y = int(round(y0 + h / 2.0 - side / 2.0))
    win = _window(image, x, y, side)
    m = np.zeros((side, side), np.uint8)
    m[y0 - y:y0 - y + h, x0 - x:x0 - x + w][mask] = 255   # the square holds the whole box
    interp = cv2.INTER_AREA if side > size else cv2.INTER_LINEAR
    win = cv2.resize(win, (size, size), interpolation=interp)
    m = cv2.resize(m, (size, size), interpolation=interp)
    out = np.empty((5, size, size), np.float32)
    out[:3] = win.transpose(2, 0, 1) / 255.0
    out[3] = m / 255.0
    out[4] = np.log(side / np.sqrt(float(H * W)))
    return out


class PartClassifier:
    """The crop classifier (ONNX through ``cv2.dnn``): ``classifier(image, regions)`` with
    ``regions`` a list of (mask, x0, y0) gives an (n, 7) array of kind probabilities."""

    def __init__(self, path: str = MODEL_PATH):
        self.path = path
        self.net = cv2.dnn.readNetFromONNX(path)

    def __call__(self, image: np.ndarray, regions: list) -> np.ndarray:
        if not regions:
            return np.zeros((0, 7), np.float32)
        blob = np.stack([region_crop(image, m, x0, y0) for m, x0, y0 in regions])
        self.net.setInput(blob)
        z = self.net.forward().reshape(len(regions), -1).astype(np.float64)
        z -= z.max(axis=1, keepdims=True)
        e = np.exp(z)
        return e / e.sum(axis=1, keepdims=True)


def default_classifier() -> PartClassifier | None:
    """The packaged crop classifier, or None where it is absent (the pixel classifier alone)."""
    return PartClassifier(MODEL_PATH) if os.path.exists(MODEL_PATH) else None
