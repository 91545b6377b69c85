"""``ernest render-photo``: a physically based render of baufix plans (Mitsuba 3), with an
instance mask and ground truth in the format of ``../shared/photos`` (``docs/photo.md``)."""
from __future__ import annotations

import json
import os
import re
import sys

from ernest.errors import InputError, UsageError


def _size(text: str):
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or not (8 <= int(m.group(1)) <= 4096 and 8 <= int(m.group(2)) <= 4096):
        raise UsageError(f"--size: expected WIDTHxHEIGHT (8..4096), e.g. 640x480, not {text!r}")
    return int(m.group(1)), int(m.group(2))


def _plan(arg: str, index: int):
    """A plan file's parsed plan, or plan text given on the command line."""
    from baufix_kb.plans import parse_plan, read_plan
    if os.path.exists(arg):
        return read_plan(arg), arg
    if "ASSEMBLY" in arg or re.search(r"\bBOLT\d", arg):
        return parse_plan(arg, file=f"plan {index + 1}"), None
    raise InputError("no such file (nor plan text)", file=arg)


def _write_json(path, data):
    text = json.dumps(data, indent=1)
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None


def _check_outputs(args):
    """Refuse unwritable or wrong-typed outputs before rendering (which takes a while)."""
    exts = {"output": (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"), "mask": (".png",),
            "truth": None}
    for key, allowed in exts.items():
        path = getattr(args, key)
        if not path:
            continue
        ext = os.path.splitext(path)[1].lower()
        if allowed and ext not in allowed:
            what = "a lossless .png" if key == "mask" else ".png or .jpg"
            raise UsageError(f"{path}: cannot write {key} images of type {ext or '(none)'!r}; use {what}")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise InputError(f"cannot write: no such directory {folder}", file=path)


def _render_photo(args) -> int:
    from baufix_kb.photo.presets import preset
    from baufix_kb.photo.render import mitsuba
    mitsuba()                                   # MissingRenderer: one line, exit 2
    from baufix_kb.photo.random_scenes import build
    from baufix_kb.photo.render import render_photo
    from baufix_kb.vision.imageio import write_image
    if not args.plans and not args.loose:
        raise UsageError("render-photo: give at least one PLAN (file or text) or --loose parts")
    preset(args.difficulty)
    if args.samples is not None and not 1 <= args.samples <= 4096:
        raise UsageError("--samples: 1..4096")
    if args.jpeg is not None and not 0 <= args.jpeg <= 100:
        raise UsageError("--jpeg: quality 1..100 (0: none)")
    size = _size(args.size)
    _check_outputs(args)
    plans, files = [], []
    for i, arg in enumerate(args.plans):
        plan, file = _plan(arg, i)
        plans.append(plan)
        files.append(file)
    loose = args.loose
    if loose is not None and re.fullmatch(r"\s*\d+\s*", loose):
        loose = int(loose)
    scene = build(plans, loose=loose, seed=args.seed, difficulty=args.difficulty)
    jpeg = True if args.jpeg is None else (args.jpeg or None)
    image, mask, truth = render_photo(scene, seed=args.seed, size=size, samples=args.samples,
                                      difficulty=args.difficulty, table=args.table, jpeg=jpeg,
                                      image_file=args.output)
    truth["id"] = os.path.splitext(os.path.basename(args.output))[0]
    for a, file in zip(truth["assemblies"], files):
        if file:
            a["file"] = file
    write_image(args.output, image)
    if args.mask:
        write_image(args.mask, mask)
    if args.truth:
        _write_json(args.truth, truth)
    summary = {"image": args.output, "mask": args.mask, "truth": args.truth,
               "parts": len(truth["parts"]), "assemblies": len(truth["assemblies"]),
               "seed": args.seed, "difficulty": args.difficulty, "table": truth["table"],
               "elevation_deg": truth["camera"]["elevation_deg"], "samples": truth["samples"]}
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"{args.output}: {summary['parts']} parts, {summary['assemblies']} assemblies, "
              f"{truth['table']}, {summary['elevation_deg']}° (seed {args.seed}, {args.difficulty})")
    return 0


def add_commands(cli) -> None:
    p = cli.command("render-photo", "Render baufix plans photo-realistically (Mitsuba 3), with an "
                    "instance mask and ground truth.")
    p.add_argument("plans", nargs="*", metavar="PLAN", help="plan files or plan text, one assembly each")
    p.add_argument("--loose", metavar="SPEC",
                   help="loose parts: a number, or e.g. '2xBOLT:red,BAR:5,CUBE:yellow,RNUT'")
    p.add_argument("-o", "--output", required=True, metavar="SCENE.png", help="image to write")
    p.add_argument("--truth", metavar="TRUTH.json", help="ground truth to write")
    p.add_argument("--mask", metavar="MASK.png", help="8-bit instance mask to write (part id, 0 = table)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--difficulty", default="a", choices=["a", "b", "c"],
                   help="a: one assembly at ~70°; b: loose parts, 50-70°; c: 45°, touching parts, "
                        "hard light, textured table (default a)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--samples", type=int, metavar="N", help="samples per pixel (default 16)")
    # (the names are checked when rendering: the texture module is not imported for --help)
    p.add_argument("--table", metavar="NAME",
                   help="table material, e.g. 'grey cloth', 'wood', 'beige linen' (default: random "
                        "for the difficulty; a wrong name lists them)")
    p.add_argument("--jpeg", type=int, metavar="Q",
                   help="JPEG quality to compress with (0: none; default: the difficulty's)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=_render_photo)
