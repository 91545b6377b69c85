"""The region areas behind the estimated camera (``baufix_kb.camest.AREA_MM2`` and
``AREA_SPREAD``), and how well the estimate does.

Renders photo scenes (``baufix_kb.photo.random_scene``, presets a, b, c in turn; seeds
``--seed0 + 1000·preset + k``; the defaults, 9 600 000 and 9 700 000, are apart from the
segmenter's training seeds and from the tuning and held-out seeds of ``benchmarks/photos.py``),
segments them with the photo segmenter and measures every region's area in mm² on the table
at 10 mm under the render's true camera (``baufix_kb.photogeom.area_mm2``). Prints per label
the median and half the interquartile range of the log ratio to that median, then, per image,
the scale of the estimated camera against the true one at the image centre.

    python tools/camera_sizes.py [-n 8] [--seed0 9600000,9700000] [--size 320x240]
                                 [--samples 8] [--cache DIR]

Needs the ``photo`` extra (Mitsuba) unless every render is in ``--cache``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys

import cv2
import numpy as np

from baufix_kb import camest, photogeom, viewcam
from baufix_kb.vision.segmenter import segment_image


def scenes(seed0s, n: int, size, samples: int, cache: str | None):
    for seed0 in seed0s:
        for gi, group in enumerate("abc"):
            for k in range(n):
                seed = seed0 + 1000 * gi + k
                stem = os.path.join(cache, f"{group}-{seed}-{size[0]}x{size[1]}-{samples}-any") if cache else None
                if stem and os.path.exists(stem + ".json"):
                    with open(stem + ".json", encoding="utf-8") as fh:
                        truth = json.load(fh)
                    yield f"{group}-{seed}", cv2.imread(stem + ".png", cv2.IMREAD_COLOR), truth
                    continue
                from baufix_kb.photo import random_scene
                image, mask, truth = random_scene(seed, group, size=size, samples=samples)
                truth = json.loads(json.dumps(truth, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
                if stem:   # the cache layout of benchmarks/photos.py --render-cache
                    os.makedirs(cache, exist_ok=True)
                    cv2.imwrite(stem + ".png", image)
                    cv2.imwrite(stem + "-mask.png", mask)
                    with open(stem + ".json", "w", encoding="utf-8") as fh:
                        json.dump(truth, fh)
                yield f"{group}-{seed}", image, truth


def centre_scale(P, width: int, height: int) -> float:
    return viewcam.px_per_mm(P, [width / 2, height / 2], 10.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=8, help="renders per preset and seed range")
    ap.add_argument("--seed0", default="9600000,9700000")
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--cache", default=None, help="keep renders here and read them back")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    areas: dict[str, list[float]] = {}
    images = []
    for name, image, truth in scenes([int(s) for s in args.seed0.split(",")], args.n, size,
                                     args.samples, args.cache):
        data = segment_image(image, method="photo")
        P = np.asarray(truth["camera"]["P_mm"], float)
        for r in data["regions"]:
            if r["label"] in camest.AREA_MM2 and r.get("area"):
                areas.setdefault(r["label"], []).append(photogeom.area_mm2(r, P))
        images.append((name, data, P, truth["camera"]["elevation_deg"]))
    print(f"{'label':8s} {'regions':>7s} {'median mm2':>10s} {'spread':>6s}")
    table, spread = {}, {}
    for label in camest.AREA_MM2:
        v = areas.get(label, [])
        if len(v) < 4:
            print(f"{label:8s} {len(v):7d}   (too few; kept)")
            continue
        m = statistics.median(v)
        q = np.quantile(np.log(np.asarray(v) / m), [0.25, 0.75])
        table[label], spread[label] = round(m, -1), round(float(q[1] - q[0]) / 2, 2)
        print(f"{label:8s} {len(v):7d} {m:10.0f} {spread[label]:6.2f}")
    print("AREA_MM2 =", table)
    print("AREA_SPREAD =", spread)
    ratios = []
    for name, data, P, el in images:
        w, h = data["image"]["width"], data["image"]["height"]
        cam = camest.estimate_camera(data)
        if cam is None:
            print(f"{name}: no estimate")
            continue
        r = centre_scale(cam.P_mm(), w, h) / centre_scale(P, w, h)
        ratios.append(r)
        print(f"{name}: elevation {el:5.1f}, estimated / true scale {r:.3f}")
    if ratios:
        err = [abs(math.log(r)) for r in ratios]
        print(f"scale ratio median {statistics.median(ratios):.3f}; |log| median {statistics.median(err):.3f}, "
              f"within 15 %: {sum(e <= math.log(1.15) for e in err)}/{len(err)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
