"""Detection on photographs (issue 11, *Measure*): parts labelled and assemblies recovered,
by difficulty group, corrected and real input side by side, with the time per image.

Groups:

- ``a``, ``b``, ``c``: fresh physically based renders (:func:`baufix_kb.photo.random_scene`,
  presets a/b/c) with held-out seeds (``--seed0``, default 9100000 + 1000·group + k; the
  segmenter's training uses other seeds) and, with ``--tables``, held-out table materials;
- ``six``: the six development images of ``../shared/photos`` (image, mask and truth;
  ``--photos DIR``);
- ``flat``: the flat renderer (:func:`baufix_kb.vision.render_scene`, one random planar
  assembly of 1–6 bolts plus the loose parts of ``--flat-difficulty``).

Series:

- *corrected*: the ground truth as recogniser output -- photos through
  :func:`baufix_kb.vision.phototruth.photo_truth_regions` (truth + instance mask), flat
  images through :func:`baufix_kb.vision.truth_to_regions`;
- *labels*: true labels and colours on the mask's regions, but the geometry (bolt head and
  tip, cube and bar holes, loose bolts) estimated by the detector
  (:func:`baufix_kb.photogeom.complete` with the truth's camera) -- a perfect classifier;
- *real*: what ``ernest analyze IMAGE --kb baufix --camera CAM`` reads: the image through
  :func:`baufix_kb.detect.read_scene` (ernest's segmenter, whatever it is, then
  :func:`baufix_kb.photogeom.complete` with the truth's camera; ``--camera estimated``: the
  camera the reader estimates without a file, ``--camera none``: none).

Measures: *parts labelled* -- a visible part (at least ``--min-visible`` pixels) counts when
the region covering most of its pixels has its label (instance mask; flat: the truth's
visible polygons); *assemblies recovered* (in brackets: all; and those whose every part
shows at least ``--min-visible`` pixels -- a part one view cannot see cannot be recovered) -- a truth assembly counts when one detected
assembly's mating feature graph is isomorphic to its plan's (:func:`baufix_kb.mfg.same_assembly`:
colours compared where both know them); time per image (median seconds: reading or
segmenting, and detection). Failures are listed with the truth and the found plans
(``--out`` writes ``photos.json``).

Usage::

    python benchmarks/photos.py [-n 3] [--groups a,b,c,six,flat] [--size 320x240]
                                [--samples 8] [--series corrected,real] [--out DIR]

Small defaults run in a few minutes on 2 cores; for the closing note use e.g.
``-n 20 --size 640x480 --samples 16``.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import tempfile
import time

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PHOTOS = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "photos"))
if not os.path.isdir(PHOTOS):
    PHOTOS = "/work/shared/photos"
GROUPS = ("a", "b", "c", "six", "flat")
SERIES = ("corrected", "labels", "real")


# ----------------------------------------------------------------------------- scenes
def photo_scenes(group: str, n: int, size, samples: int, seed0: int, tables, cache=None):
    """(name, image BGR, instance mask, truth) of fresh renders of preset ``group``; with
    ``cache`` (a directory) renders are kept there and read back on the next run with the
    same group, seed, size, samples and table (comparing segmenters on the same images)."""
    from baufix_kb.photo import random_scene
    gi = "abc".index(group)
    for k in range(n):
        seed = seed0 + 1000 * gi + k
        kw = {"table": tables[k % len(tables)]} if tables else {}
        stem = None
        if cache:
            os.makedirs(cache, exist_ok=True)
            stem = os.path.join(cache, f"{group}-{seed}-{size[0]}x{size[1]}-{samples}-"
                                       f"{kw.get('table', 'any').replace(' ', '_')}")
            if os.path.exists(stem + ".json"):
                with open(stem + ".json", encoding="utf-8") as fh:
                    truth = json.load(fh)
                yield (f"{group}-{seed}", cv2.imread(stem + ".png", cv2.IMREAD_COLOR),
                       cv2.imread(stem + "-mask.png", cv2.IMREAD_UNCHANGED), truth)
                continue
        t0 = time.perf_counter()
        image, mask, truth = random_scene(seed, group, size=size, samples=samples, **kw)
        truth["_render_s"] = time.perf_counter() - t0
        if stem:
            cv2.imwrite(stem + ".png", image)
            cv2.imwrite(stem + "-mask.png", mask)
            with open(stem + ".json.tmp", "w", encoding="utf-8") as fh:
                json.dump(truth, fh, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
            os.replace(stem + ".json.tmp", stem + ".json")
        yield f"{group}-{seed}", image, mask, truth


def six_scenes(photos: str):
    ids = sorted(f[:-5] for f in os.listdir(os.path.join(photos, "truth")) if f.endswith(".json"))
    for i in ids:
        with open(os.path.join(photos, "truth", i + ".json"), encoding="utf-8") as fh:
            truth = json.load(fh)
        image = cv2.imread(os.path.join(photos, "images", i + ".png"), cv2.IMREAD_COLOR)
        mask = cv2.imread(os.path.join(photos, "masks", i + ".png"), cv2.IMREAD_UNCHANGED)
        yield i, image, mask, truth


def flat_scenes(n: int, difficulty: str, seed0: int):
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene
    from baufix_kb.vision.truth import flat_mask
    for k in range(n):
        seed = seed0 + k
        text = random_planar_plan(random.Random(seed).randint(1, 6), seed)
        image, truth = render_scene([text], seed=seed, difficulty=difficulty)
        yield f"flat-{seed}", image, flat_mask(truth), truth


# ----------------------------------------------------------------------------- measures
def region_map(data, shape) -> np.ndarray:
    """Region index + 1 per pixel (0: no region), regions drawn in file order."""
    out = np.zeros(shape, np.int32)
    for k, r in enumerate(data["regions"]):
        poly = np.asarray(r.get("polygon") or [], np.int32).reshape(-1, 2)
        if len(poly) >= 3 and r["label"] != "SHADOW":
            cv2.fillPoly(out, [poly], k + 1)
    return out


def parts_labelled(data, truth, mask, min_visible: int) -> tuple[int, int]:
    """(labelled, visible parts): the region covering most of a part's pixels has its label."""
    rmap = region_map(data, mask.shape)
    ok = total = 0
    for p in truth["parts"]:
        sel = mask == int(p["id"])
        if int(sel.sum()) < min_visible:
            continue
        total += 1
        ids, counts = np.unique(rmap[sel], return_counts=True)
        keep = ids > 0
        if not keep.any():
            continue
        r = data["regions"][int(ids[keep][np.argmax(counts[keep])]) - 1]
        ok += r["label"] == p["label"]
    return ok, total


def assemblies_recovered(kb, data, truth, camera=None):
    """(recovered, truth assemblies, found plans, failed truth plans, detection seconds)."""
    from baufix_kb.detect import detect, summarize
    from baufix_kb.mfg import plan_to_graph, same_assembly
    from baufix_kb.plans import parse_plan
    t0 = time.perf_counter()
    s = summarize(data, detect(kb, data), kb)
    dt = time.perf_counter() - t0
    found = [a for c in s["clusters"] for a in c["assemblies"]]
    ok, failed = [], []
    for a in truth["assemblies"]:
        g = plan_to_graph(parse_plan(a["plan"]))
        if any(same_assembly(f["_graph"], g) for f in found):
            ok.append(a)
        else:
            failed.append(a)
    errors = [e for c in s["clusters"] for e in c.get("errors", [])]
    return ok, failed, [f["plan"] for f in found], dt, errors


def hidden_parts(truth, mask, assembly, min_visible: int) -> list[str]:
    """The parts of a truth assembly that show fewer than ``min_visible`` pixels."""
    names = set(assembly.get("parts") or ())
    idx = assembly.get("index")
    return [p["name"] for p in truth["parts"]
            if (p["name"] in names and (idx is None or p.get("assembly") in (idx, None)))
            and int(np.count_nonzero(mask == int(p["id"]))) < min_visible]


def corrected_input(group, truth, mask, geometry="truth", camera="truth"):
    """The truth's regions; for the labels series with the detector's geometry under the
    truth's camera, the camera estimated from these regions, or none (``camera``)."""
    if group == "flat":
        from baufix_kb.vision import truth_to_regions
        return truth_to_regions(truth)
    from baufix_kb import photogeom
    from baufix_kb.vision.phototruth import photo_truth_regions
    data = photo_truth_regions(truth, mask, geometry=geometry)
    if geometry == "labels":
        P = (truth.get("camera") or {}).get("P_mm") if camera == "truth" else None
        if camera == "estimated":
            from baufix_kb.camest import estimate_camera
            cam = estimate_camera(data)
            P = cam.P_mm() if cam is not None else None
        photogeom.complete(data, np.asarray(P, float) if P is not None else None)
    return data


def real_input(group, image, truth, camera: str = "truth"):
    """What ``ernest analyze IMAGE [--camera CAM]`` reads (the reader hook): ``camera`` is
    ``truth`` (the truth's camera as ``--camera``), ``estimated`` (no ``--camera``: the
    reader estimates one) or ``none`` (``--camera none``)."""
    from baufix_kb.detect import NO_CAMERA, read_scene
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "image.png")
        cv2.imwrite(path, image)
        cam = NO_CAMERA if camera == "none" else None
        if camera == "truth" and group != "flat" and (truth.get("camera") or {}).get("P_mm"):
            cam = os.path.join(tmp, "camera.json")
            with open(cam, "w", encoding="utf-8") as fh:
                json.dump({"P_mm": truth["camera"]["P_mm"]}, fh)
        return read_scene(path, camera=cam).data


# ----------------------------------------------------------------------------- the run
def run(kb, groups, series, args):
    rows, failures = {}, []
    for group in groups:
        if group in "abc":
            scenes = photo_scenes(group, args.scenes, args.size, args.samples, args.seed0, args.tables,
                                  args.render_cache)
        elif group == "six":
            if not os.path.isdir(os.path.join(args.photos, "truth")):
                print(f"photos: no {args.photos}/truth, group six skipped", file=sys.stderr)
                continue
            scenes = six_scenes(args.photos)
        else:
            scenes = flat_scenes(args.scenes, args.flat_difficulty, args.seed0 + 5000)
        acc = {s: {"parts_ok": 0, "parts": 0, "asm_ok": 0, "asm": 0, "vis": 0, "vis_ok": 0,
                  "read_s": [], "detect_s": []}
               for s in series}
        count = 0
        for name, image, mask, truth in scenes:
            count += 1
            for s in series:
                t0 = time.perf_counter()
                try:
                    if s == "real":
                        data = real_input(group, image, truth, args.camera)
                    else:
                        data = corrected_input(group, truth, mask, "truth" if s == "corrected" else "labels",
                                               args.camera)
                except Exception as exc:  # a reader failure is a failure of the image, not of the run
                    failures.append({"group": group, "series": s, "image": name,
                                     "error": f"reader: {exc}"})
                    acc[s]["asm"] += len(truth["assemblies"])
                    continue
                read_s = time.perf_counter() - t0
                pl, pt = parts_labelled(data, truth, mask, args.min_visible)
                ok, failed, found, det_s, errors = assemblies_recovered(kb, data, truth)
                a = acc[s]
                a["parts_ok"] += pl
                a["parts"] += pt
                a["asm_ok"] += len(ok)
                a["asm"] += len(ok) + len(failed)
                seen = [x for x in ok + failed if not hidden_parts(truth, mask, x, args.min_visible)]
                a["vis"] += len(seen)
                a["vis_ok"] += sum(1 for x in seen if x in ok)
                a["read_s"].append(read_s)
                a["detect_s"].append(det_s)
                if failed:
                    failures.append({"group": group, "series": s, "image": name,
                                     "truth": [x["plan"] for x in failed],
                                     "hidden": [hidden_parts(truth, mask, x, args.min_visible) for x in failed],
                                     "found": found, "errors": errors,
                                     "regions": len(data["regions"]),
                                     "clusters": [len(c) for c in data.get("clusters") or []]})
            print(f"  {group}: {count} images", file=sys.stderr, end="\r")
        rows[group] = {s: {"images": count,
                           "parts_labelled": acc[s]["parts_ok"] / max(acc[s]["parts"], 1),
                           "parts": acc[s]["parts"],
                           "assemblies_recovered": acc[s]["asm_ok"] / max(acc[s]["asm"], 1),
                           "assemblies": acc[s]["asm"], "recovered": acc[s]["asm_ok"],
                           "fully_visible": acc[s]["vis"], "fully_visible_recovered": acc[s]["vis_ok"],
                           "median_read_s": statistics.median(acc[s]["read_s"]) if acc[s]["read_s"] else None,
                           "median_detect_s": statistics.median(acc[s]["detect_s"]) if acc[s]["detect_s"] else None}
                       for s in series}
    print(" " * 40, file=sys.stderr, end="\r")
    return rows, failures


def print_table(rows, series):
    head = f"{'group':6s} {'imgs':>4s}"
    for s in series:
        head += f" | {s + ' parts':>16s} {s + ' assemblies':>24s} {'read s':>7s} {'detect s':>8s}"
    print(head)
    for g, r in rows.items():
        line = f"{g:6s} {r[series[0]]['images']:4d}"
        for s in series:
            x = r[s]
            rs = f"{x['median_read_s']:.2f}" if x["median_read_s"] is not None else "-"
            ds = f"{x['median_detect_s']:.2f}" if x["median_detect_s"] is not None else "-"
            line += (f" | {100 * x['parts_labelled']:9.1f}% ({x['parts']:3d})"
                     f" {100 * x['assemblies_recovered']:5.1f}% ({x['recovered']:2d}/{x['assemblies']:2d},"
                     f" {x['fully_visible_recovered']:2d}/{x['fully_visible']:2d})"
                     f" {rs:>7s} {ds:>8s}")
        print(line)


def _size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError("size must be WxH, e.g. 320x240") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError("size out of range")
    return (w, h)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", "--scenes", type=int, default=3, help="renders per group (a, b, c, flat)")
    ap.add_argument("--groups", default=",".join(GROUPS), help="comma-separated: a,b,c,six,flat")
    ap.add_argument("--series", default=",".join(SERIES), help="corrected,labels,real")
    ap.add_argument("--size", type=_size, default=(320, 240), help="render size WxH (photos)")
    ap.add_argument("--samples", type=int, default=8, help="samples per pixel (photos)")
    ap.add_argument("--seed0", type=int, default=9100000, help="first held-out seed")
    ap.add_argument("--tables", default="", help="comma-separated table materials to render on")
    ap.add_argument("--photos", default=PHOTOS, help="the six reference photographs")
    ap.add_argument("--flat-difficulty", default="medium")
    ap.add_argument("--min-visible", type=int, default=30, help="pixels a part must show to count")
    ap.add_argument("--camera", choices=("truth", "estimated", "none"), default="truth",
                    help="real input: the truth's camera file (default), the reader's estimate "
                         "(no --camera), or none (--camera none); the labels series likewise "
                         "(estimated from the true labels' regions)")
    ap.add_argument("--out", default=None, help="directory for photos.json")
    ap.add_argument("--model", default=None, help="photo segmentation model (ONNX) instead of "
                    "the packaged one")
    ap.add_argument("--render-cache", default=None,
                    help="directory keeping the renders of groups a, b, c between runs")
    args = ap.parse_args(argv)
    args.tables = [t.strip() for t in args.tables.split(",") if t.strip()]
    if args.model:
        from baufix_kb.vision import photoseg
        photoseg._DEFAULT = photoseg.PhotoSegmenter(args.model)
    groups = [g.strip() for g in args.groups.split(",") if g.strip()]
    series = [s.strip() for s in args.series.split(",") if s.strip()]
    if any(g not in GROUPS for g in groups) or any(s not in SERIES for s in series) or not series:
        ap.error(f"groups are {', '.join(GROUPS)}; series {', '.join(SERIES)}")
    if args.scenes < 1 or args.samples < 1:
        ap.error("counts must be positive")
    from ernest import load_kb
    kb = load_kb("baufix")
    rows, failures = run(kb, groups, series, args)
    print_table(rows, series)
    if failures:
        print(f"\nfailures ({len(failures)}):")
        for f in failures:
            print(f"- {f['group']} {f['series']} {f['image']}: "
                  + (f["error"] if "error" in f else
                     f"{len(f['truth'])} missed; {f['regions']} regions, clusters {f['clusters']}"))
            for t, h in zip(f.get("truth", []), f.get("hidden", [])):
                print(f"    truth: {t}" + (f"   [not visible: {', '.join(h)}]" if h else ""))
            for p in f.get("found", []):
                print(f"    found: {p}")
            for e in f.get("errors", []):
                print(f"    rejected: {e}")
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "photos.json"), "w", encoding="utf-8") as fh:
            json.dump({"rows": rows, "failures": failures, "args": {
                "scenes": args.scenes, "size": list(args.size), "samples": args.samples,
                "seed0": args.seed0, "tables": args.tables, "camera": args.camera}}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
