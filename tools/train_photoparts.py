"""Train the crop classifier of photo regions (``baufix_kb/models/photoparts.onnx``).

The second stage of the photo segmenter (:mod:`baufix_kb.vision.partcrops`): after the
pixel classifier is trained (``tools/train_photoseg.py``), this reads the training renders
of the same cache and makes two crops per part, both with :func:`~baufix_kb.vision.partcrops.region_crop`,
the function that makes them at analysis time:

- the part's true mask (every part of at least ``MIN_PX`` visible pixels), and
- the regions the segmentation model (``--model``, default the packaged one) makes of the
  image, each labelled with the part that covers most of it (more than half; regions of
  the table or of no single part are left out) -- the crops the classifier will see.

It then fits a small convolutional net (:func:`build_net`; PyTorch, CPU, one thread,
seeded: the same cache, model and arguments give the same weights), with flips and
brightness jitter, class weights the inverse square root of the class frequencies
(``--class-power``), and exports it to ONNX. The held-out splits of the cache (``test``,
``table``) are never read; ``tools/train_photoseg.py eval --parts FILE`` scores the result
on them.

Usage::

    python tools/train_photoparts.py [--cache DIR] [--model SEG.onnx] [--out FILE]
                                     [--epochs 12] [--width 16] [--seed 0]

About 1 minute for the crops and 3-4 minutes for the net on one core. Needs the ``train``
extra (torch, onnx).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

from baufix_kb.vision import partcrops, photoseg  # noqa: E402

MIN_PX = 30
PART_CLASSES = photoseg.PART_CLASSES


class _Recorder:
    """A stand-in crop classifier that keeps the regions it is asked about and has no
    opinion (uniform probabilities: the regions come out as without a classifier)."""

    def __init__(self):
        self.regions = []

    def __call__(self, image, regions):
        self.regions = list(regions)
        return np.full((len(regions), len(PART_CLASSES)), 1.0 / len(PART_CLASSES))


def scene_crops(seg, image, mask, parts) -> tuple[list, list]:
    """(crops, kind indices) of one training scene: true masks, then the model's regions."""
    labels = {p["id"]: p["label"] for p in parts}
    crops, kinds = [], []
    for p in parts:
        sel = mask == p["id"]
        if p["label"] in PART_CLASSES and int(sel.sum()) >= MIN_PX:
            ys, xs = np.nonzero(sel)
            y0, x0 = int(ys.min()), int(xs.min())
            crops.append(partcrops.region_crop(image, sel[y0:ys.max() + 1, x0:xs.max() + 1], x0, y0))
            kinds.append(PART_CLASSES.index(p["label"]))
    rec = _Recorder()
    cp, kp, _, centres = seg.outputs(image)
    photoseg.regions_from_probabilities(cp, kp, image.shape[:2], image=image, part_classifier=rec,
                                        centres=centres)
    for m, x0, y0 in rec.regions:
        under = mask[y0:y0 + m.shape[0], x0:x0 + m.shape[1]][m]
        ids, cnt = np.unique(under, return_counts=True)
        k = int(ids[np.argmax(cnt)])
        label = labels.get(k)
        if label in PART_CLASSES and cnt.max() * 2 > cnt.sum():
            crops.append(partcrops.region_crop(image, m, x0, y0))
            kinds.append(PART_CLASSES.index(label))
    return crops, kinds


def build_net(width: int = 16):
    import torch.nn as nn

    def block(i, o):
        return nn.Sequential(nn.Conv2d(i, o, 3, padding=1), nn.BatchNorm2d(o), nn.ReLU())
    w = width
    return nn.Sequential(block(5, w), block(w, w), nn.MaxPool2d(2),
                         block(w, 2 * w), block(2 * w, 2 * w), nn.MaxPool2d(2),
                         block(2 * w, 4 * w), block(4 * w, 4 * w), nn.MaxPool2d(2),
                         block(4 * w, 4 * w), nn.AdaptiveAvgPool2d(1), nn.Flatten(),
                         nn.Dropout(0.2), nn.Linear(4 * w, len(PART_CLASSES)))


def fit(X: np.ndarray, y: np.ndarray, epochs: int = 12, width: int = 16, seed: int = 0,
        batch: int = 64, log=print, class_power: float = 0.5):
    import torch
    import torch.nn as nn
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = build_net(width)
    counts = np.bincount(y, minlength=len(PART_CLASSES))
    # class weights (1 / frequency) ** class_power. Without them (0) the packaged pipeline
    # labelled 79.8 / 74.2 / 72.5 % of the test / table / reference parts against 81.6 / 73.4
    # / 75.0 %, one assembly more on the tuning renders: no clear difference, the default kept
    weights = torch.tensor((counts.sum() / (len(counts) * np.maximum(counts, 1))) ** class_power,
                           dtype=torch.float32)
    opt = torch.optim.AdamW(net.parameters(), 2e-3, weight_decay=1e-4)
    steps = max(1, epochs * len(y) // batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, 3e-3, total_steps=steps)
    loss_fn = nn.CrossEntropyLoss(weight=weights)
    t0 = time.time()
    net.train()
    for s in range(steps):
        idx = rng.integers(0, len(y), batch)
        xb = X[idx].copy()
        flip = rng.random(batch) < 0.5
        xb[flip] = xb[flip][:, :, :, ::-1]
        gain = rng.uniform(0.75, 1.3, (batch, 1, 1, 1)).astype(np.float32)
        xb[:, :3] = np.clip(xb[:, :3] * gain, 0, 1) + \
            rng.normal(0, 0.02, (batch, 3, 1, 1)).astype(np.float32)
        loss = loss_fn(net(torch.from_numpy(xb)), torch.from_numpy(y[idx]))
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if s % 500 == 0 or s == steps - 1:
            log(f"step {s + 1}/{steps} loss {loss.item():.3f} {time.time() - t0:.0f}s")
    return net.eval()


def export_onnx(net, out: str) -> None:
    import torch
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    dummy = torch.zeros(2, 5, partcrops.SIZE, partcrops.SIZE)
    torch.onnx.export(net, dummy, out, input_names=["crops"], output_names=["logits"],
                      opset_version=13, dynamo=False,
                      dynamic_axes={"crops": {0: "n"}, "logits": {0: "n"}})


def main(argv=None):
    import train_photoseg as T
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", default=T.DEFAULT_CACHE)
    ap.add_argument("--model", default=T.DEFAULT_MODEL, help="the segmentation model whose "
                    "regions are cropped")
    ap.add_argument("--out", default=partcrops.MODEL_PATH)
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--width", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--images", type=int, default=None, help="use the first N training scenes")
    ap.add_argument("--class-power", type=float, default=0.5, help="class weights (1 / frequency) "
                    "to this power (0: none)")
    a = ap.parse_args(argv)
    data = T.load_split(a.cache, "train")[:a.images]
    problem = (f"{a.model}: no such model file" if not os.path.isfile(a.model) else
               f"{a.cache}: no training renders (tools/train_photoseg.py render)" if not data
               else None)
    if problem:
        print(problem, file=sys.stderr)
        sys.exit(2)
    seg = photoseg.PhotoSegmenter(a.model, parts_path=None)
    X, y = [], []
    t0 = time.time()
    for _stem, image, mask, parts in data:
        c, k = scene_crops(seg, image, mask, parts)
        X += c
        y += k
    print(f"{len(y)} crops of {len(data)} scenes in {time.time() - t0:.0f}s; per kind "
          + ", ".join(f"{n} {c}" for n, c in zip(PART_CLASSES, np.bincount(y, minlength=7))),
          flush=True)
    net = fit(np.asarray(X, np.float32), np.asarray(y, np.int64), a.epochs, a.width, a.seed,
              log=lambda s: print(s, flush=True), class_power=a.class_power)
    export_onnx(net, a.out)
    print(f"wrote {a.out} ({os.path.getsize(a.out) / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
