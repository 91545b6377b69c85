"""``ernest render`` (synthetic baufix scenes with ground truth) and ``ernest segment``
(labeled regions from an image)."""
from __future__ import annotations

import json
import os
import re
import sys

from ernest.cliutil import add_json, add_out, bounded_int, json_text, out_dir, write_text
from ernest.errors import InputError, UsageError

#: Largest image ``render`` draws (either side, pixels) and smallest.
MAX_SIDE, MIN_SIDE = 8192, 16
#: Most loose parts ``render --loose`` draws.
MAX_LOOSE = 500


def _size(text: str):
    m = re.fullmatch(r"\s*(\d{1,6})\s*[xX]\s*(\d{1,6})\s*", text)
    if not m:
        raise UsageError(f"--size: expected WIDTHxHEIGHT, e.g. 640x480, not {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise UsageError(f"--size: each side {MIN_SIDE}..{MAX_SIDE} pixels, not {text!r}")
    return w, h


def _loose_count(spec: str) -> int:
    """How many parts a ``--loose`` spec asks for, without making them."""
    spec = spec.strip()
    counts = [spec] if re.fullmatch(r"\d+", spec) else \
        [(re.match(r"\s*(\d+)\s*[x*]", item) or [None, "1"])[1] for item in spec.split(",")]
    if any(len(c) > 6 for c in counts):
        return MAX_LOOSE + 1
    return sum(int(c) for c in counts)


def _loose(spec: str | None):
    """``--loose`` checked and capped before the renderer sees it: a list of items or None."""
    if spec is None:
        return None
    n = _loose_count(spec)
    if n > MAX_LOOSE:
        raise UsageError(f"--loose: at most {MAX_LOOSE} loose parts, not {spec.strip()[:40]!r}")
    from baufix_kb.vision.render import parse_loose
    return parse_loose(spec)


def _write_json(path, data):
    text = json_text(data) + "\n"
    if path in (None, "-"):
        sys.stdout.write(text)
    else:
        write_text(path, text)


def _render(args) -> int:
    from baufix_kb.vision.imageio import write_image
    from baufix_kb.vision.plan_adapter import spec_from_file
    from baufix_kb.vision.render import render_scene
    if not args.plans and not args.loose:
        raise UsageError("render: give at least one PLAN.txt or --loose parts")
    specs = []
    for path in args.plans:
        spec = spec_from_file(path)
        spec.file = path
        specs.append(spec)
    jpeg = -1 if args.jpeg is None else (None if args.jpeg == 0 else args.jpeg)
    if args.jpeg is not None and not 0 <= args.jpeg <= 100:
        raise UsageError("--jpeg: quality 1..100 (0: none)")
    size = _size(args.size)
    loose = _loose(args.loose)
    image, truth = render_scene(specs, seed=args.seed, size=size,
                                difficulty=args.difficulty, loose=loose, jpeg=jpeg)
    for a, path in zip(truth["assemblies"], args.plans):
        a["file"] = path
    write_image(args.out, image)
    if args.truth:
        _write_json(args.truth, truth)
    summary = {"image": args.out, "truth": args.truth, "parts": len(truth["parts"]),
               "assemblies": len(truth["assemblies"]), "seed": args.seed,
               "difficulty": args.difficulty}
    if args.json:
        _write_json(None, summary)
    else:
        print(f"{args.out}: {summary['parts']} parts, {summary['assemblies']} assemblies "
              f"(seed {args.seed}, {args.difficulty})")
    return 0


def _segment(args) -> int:
    from baufix_kb.vision.imageio import read_image, write_image
    from baufix_kb.vision.overlay import draw_classes, draw_regions
    from baufix_kb.vision.segmenter import segment_image
    from baufix_kb.vision.truth import truth_to_regions
    image = None
    if args.from_truth:
        from ernest.textfiles import read_text
        text = read_text(args.from_truth, "truth file")  # regular files only, size capped
        try:
            truth = json.loads(text)
        except (json.JSONDecodeError, RecursionError) as exc:
            line = getattr(exc, "lineno", None)
            col = getattr(exc, "colno", None)
            raise InputError(f"not JSON: {getattr(exc, 'msg', exc)}", file=args.from_truth,
                             line=line, column=col) from None
        if not isinstance(truth, dict):
            raise InputError("not a truth file (expected a JSON object)", file=args.from_truth)
        try:
            regions = truth_to_regions(truth)
        except InputError as exc:
            raise InputError(exc.message, file=args.from_truth) from None
        if args.image:
            image = read_image(args.image)
    else:
        if not args.image:
            raise UsageError("segment: give an IMAGE (or --from-truth TRUTH.json)")
        image = read_image(args.image)
        regions = segment_image(image)
        regions["source"] = os.path.basename(args.image)
    if args.debug and image is not None:
        out_dir(args.debug)
        stem = os.path.splitext(os.path.basename(args.image))[0]
        write_image(os.path.join(args.debug, f"{stem}-regions.png"), draw_regions(image, regions))
        if not args.from_truth:
            write_image(os.path.join(args.debug, f"{stem}-classes.png"), draw_classes(image))
    if args.out:
        _write_json(args.out, regions)
    if args.json or not args.out:
        _write_json(None, regions)
    else:
        labels = {}
        for r in regions["regions"]:
            labels[r["label"]] = labels.get(r["label"], 0) + 1
        counts = ", ".join(f"{n} {k}" for k, n in sorted(labels.items()))
        print(f"{args.out}: {len(regions['regions'])} regions ({counts}), "
              f"{len(regions['clusters'])} clusters")
    return 0


def add_commands(cli) -> None:
    p = cli.command("render", "Draw a synthetic baufix scene of the given plans, with ground truth.")
    p.add_argument("plans", nargs="*", metavar="PLAN.txt", help="plan files, one assembly each")
    p.add_argument("--loose", metavar="SPEC",
                   help="loose parts: a number, or e.g. '2xBOLT:red,BAR:5,CUBE:yellow,RNUT'")
    add_out(p, "image to write", metavar="SCENE.png", required=True, aliases=("--output",))
    p.add_argument("--truth", metavar="TRUTH.json", help="ground truth to write")
    p.add_argument("--seed", type=bounded_int(0, 2**63 - 1), default=0,
                   help="random seed (default 0)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--difficulty", default="easy", choices=["easy", "medium", "hard", "very-hard"])
    p.add_argument("--jpeg", type=bounded_int(0, 100), metavar="Q",
                   help="JPEG quality to compress with (0: none; default: the difficulty's)")
    add_json(p, help="print a JSON summary {image, truth, parts, assemblies, seed, difficulty}")
    p.set_defaults(func=_render)

    p = cli.command("segment", "Segment an image into labeled baufix regions (regions.json).")
    p.add_argument("image", nargs="?", metavar="IMAGE")
    add_out(p, "regions to write (default: stdout)", metavar="REGIONS.json", aliases=("--output",))
    p.add_argument("--debug", metavar="DIR", help="write overlay PNGs: DIR/IMAGE-regions.png (labels, axes, bar holes, "
                        "adjacency, clusters) and DIR/IMAGE-classes.png (pixel color classes)")
    p.add_argument("--from-truth", metavar="TRUTH.json",
                   help="make the regions from ground truth instead (the corrected input)")
    add_json(p, help="print the regions JSON")
    p.set_defaults(func=_segment)
