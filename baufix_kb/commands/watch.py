"""``ernest watch FRAME... --kb baufix --out DIR``: action detection over a construction's
frames, assembly detection on the last one, and their fusion (thesis 3.3.2)."""
from __future__ import annotations

import os

from ernest.cliutil import add_json, add_out, json_text, out_dir, print_json, write_text
from ernest.errors import InputError, UsageError

#: Most frames one run watches.
MAX_FRAMES = 10000


def _evaluate(result: dict, truth: dict) -> dict:
    """Compare with a sequence truth: the fused graphs against the true plans."""
    from baufix_kb.mfg import plan_to_graph, same_assembly
    from baufix_kb.plans import parse_plan
    graphs = [plan_to_graph(parse_plan(p)) for p in truth["plans"]]
    out = []
    for a in result["assemblies"]:
        fused = a.get("_fused_graph")
        det = a.get("_detected_graph")
        out.append({"object": a["object"],
                    "detected_exact": bool(det is not None and any(same_assembly(det, g) for g in graphs)),
                    "fused_exact": bool(fused is not None and any(same_assembly(fused, g) for g in graphs))})
    return {"assemblies": out, "hidden": truth.get("hidden")}


def _annotate(image, result, path):
    import cv2
    from baufix_kb.detect import public
    from baufix_kb.vision.overlay import draw_annotated
    pic = draw_annotated(image, result["_data"], public(result["_summary"]))
    y = 18
    for a in result["assemblies"]:
        lines = [f"actions: {a['action_poset_text'].replace(' ⊑ ', ' < ')}"]
        if a.get("fused"):
            ins = ", ".join(f"{i['part']} on {i['bolt']}" for i in a["fused"]["inserted"]) or "nothing"
            lines.append(f"fused: inserted {ins}")
        for text in lines:
            for colour, width in (((0, 0, 0), 3), ((255, 255, 255), 1)):
                cv2.putText(pic, text, (6, y), cv2.FONT_HERSHEY_SIMPLEX, 0.42, colour, width, cv2.LINE_AA)
            y += 16
    cv2.imwrite(path, pic)


def _watch(args) -> int:
    import time
    from baufix_kb.jsonfiles import read_sequence
    from baufix_kb.mfg import graph_to_dot
    from baufix_kb.temporal.sequence import check_frames_match
    from baufix_kb.temporal.watch import check_frames, watch
    from baufix_kb.vision.imageio import read_image
    from ernest import load_kb
    from ernest.export import write_dot
    if not args.frames:
        raise UsageError("watch: give at least one FRAME")
    if len(args.frames) > MAX_FRAMES:
        raise UsageError(f"watch: at most {MAX_FRAMES} frames")
    kb = load_kb(args.kb)
    truth = read_sequence(args.truth) if args.truth else None
    memory = None
    if args.memory:
        from baufix_kb.temporal.memory import VisualMemory
        memory = VisualMemory(args.memory)
    frames = [read_image(f) for f in args.frames]
    check_frames(frames, args.frames)
    if truth is not None:
        try:
            check_frames_match(truth, frames)
        except InputError as exc:
            raise InputError(exc.message, args.truth) from None
    t0 = time.perf_counter()
    result = watch(frames, kb, memory=memory)
    result["timing"]["total_s"] = round(time.perf_counter() - t0, 4)
    result["timing"]["fps"] = round(len(frames) / max(result["timing"]["total_s"], 1e-9), 3)
    for f, path in zip(result["frames"], args.frames):
        f["file"] = path
    if truth is not None:
        result["evaluation"] = _evaluate(result, truth)
    files = []
    if args.out:
        out_dir(args.out)
        plans = []
        for a in result["assemblies"]:
            if a.get("fused"):
                plans.append(f"# {a['object']} fused\n{a['fused']['plan']}")
                files += write_dot(graph_to_dot(a["_fused_graph"], name=f"mfg_fused_{a['object']}"),
                                   os.path.join(args.out, f"mfg_fused_{a['object'].replace('.', '_')}.dot"))
            for d in a["detected"]:
                plans.append(f"# {a['object']} detected\n{d['plan']}")
        p = os.path.join(args.out, "plans.txt")
        write_text(p, "\n".join(plans) + ("\n" if plans else ""))
        files.append(p)
        if "_data" in result:
            p = os.path.join(args.out, "annotated.png")
            _annotate(frames[-1], result, p)
            files.append(p)
    if memory is not None:
        memory.close()
    public = _public(result)
    public["files"] = files
    if args.out:
        p = os.path.join(args.out, "watch.json")
        write_text(p, json_text(public) + "\n")
        public["files"].append(p)
    if args.json:
        print_json(public)
    else:
        for f in public["frames"]:
            acts = ", ".join(f"{h['action']} {h['object']}" for h in f["hypotheses"]) or "-"
            print(f"frame {f['index']}: {acts}; hands: {f['hands']}")
        for a in public["assemblies"]:
            print(f"{a['object']}: actions {a['action_poset_text']}")
            for d in a["detected"]:
                print(f"  detected {'; '.join(d['posets'])}")
            if a["fused"]:
                print(f"  fused    {a['fused']['plan']}")
    return 0


def _public(x):
    if isinstance(x, dict):
        return {k: _public(v) for k, v in x.items() if not str(k).startswith("_")}
    if isinstance(x, list):
        return [_public(v) for v in x]
    return x


def add_commands(cli) -> None:
    p = cli.command("watch", "Watch a construction: actions from appearing and disappearing objects, "
                             "fused with assembly detection on the last frame (thesis 3.3.2).")
    p.add_argument("frames", nargs="*", metavar="FRAME", help="frame images in order")
    p.add_argument("--kb", required=True, help="KB file or bundled KB name (baufix)")
    add_out(p, "directory for watch.json, plans.txt, mfg_fused_*.dot, annotated.png", metavar="DIR")
    p.add_argument("--memory", metavar="MEM.sqlite", help="visual memory to recognise and register assemblies in")
    p.add_argument("--truth", metavar="TRUTH.json",
                   help="sequence truth (render-sequence) to evaluate against; must match the frames")
    add_json(p, help="print the whole result as JSON")
    p.set_defaults(func=_watch)
