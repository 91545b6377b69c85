"""``ernest render-sequence``: frames of a two-handed construction with ground truth."""
from __future__ import annotations

import os

from ernest.cliutil import add_json, add_out, bounded_int, json_text, out_dir, print_json, write_text
from ernest.errors import UsageError

#: Most plans one sequence builds.
MAX_PLANS = 8


def _render_sequence(args) -> int:
    from baufix_kb.plans import read_plan
    from baufix_kb.temporal.sequence import render_sequence
    from baufix_kb.vision.imageio import write_image
    from .vision import _size
    if not args.plans:
        raise UsageError("render-sequence: give at least one PLAN.txt")
    if len(args.plans) > MAX_PLANS:
        raise UsageError(f"render-sequence: at most {MAX_PLANS} plans")
    plans = [read_plan(p) for p in args.plans]
    size = _size(args.size)
    seq = render_sequence(plans, seed=args.seed, difficulty=args.difficulty, size=size,
                          renderer=args.renderer, samples=args.samples)
    out_dir(args.out)
    files = []
    for f, image in zip(seq.truth["frames"], seq.frames):
        path = os.path.join(args.out, f["file"])
        write_image(path, image)
        files.append(path)
    truth_path = os.path.join(args.out, "truth.json")
    write_text(truth_path, json_text(seq.truth) + "\n")
    summary = {"out": args.out, "frames": files, "truth": truth_path,
               "actions": len(seq.truth["actions"]), "hidden": seq.truth["hidden"],
               "seed": args.seed, "difficulty": args.difficulty, "renderer": args.renderer}
    if args.json:
        print_json(summary)
    else:
        hid = seq.truth["hidden"]
        print(f"{args.out}: {len(files)} frames, {summary['actions']} actions"
              + (f", {hid['part']} of {hid['object']} hidden in the last frame" if hid else ""))
    return 0


def add_commands(cli) -> None:
    from baufix_kb.temporal.presets import DIFFICULTIES, RENDERERS
    p = cli.command("render-sequence",
                    "Draw the frames of a two-handed construction of the given plans, with ground truth.")
    p.add_argument("plans", nargs="*", metavar="PLAN.txt", help="plan files, one assembly each")
    add_out(p, "directory for frame_NNN.png and truth.json", metavar="DIR", required=True)
    p.add_argument("--seed", type=bounded_int(0, 2**63 - 1), default=0, help="random seed (default 0)")
    p.add_argument("--difficulty", default="easy", choices=list(DIFFICULTIES),
                   help="renderer preset; hidden*: a ring or rhomb-nut hidden in the last frame (Fig. 3.21)")
    p.add_argument("--renderer", default="flat", choices=list(RENDERERS),
                   help="flat drawings (default) or physically based photos (the photo extra)")
    p.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    p.add_argument("--samples", type=bounded_int(1, 4096), default=None,
                   help="photo renderer: samples per pixel (default: the preset's)")
    add_json(p, help="print a JSON summary {out, frames, truth, actions, hidden, ...}")
    p.set_defaults(func=_render_sequence)
