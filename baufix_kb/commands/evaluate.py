"""``ernest evaluate``: detection accuracy by the difficulty of the task (thesis 6.3, Fig. 6.5),
and ``ernest evaluate --fit``: the difficulty classifier's fuzzy sets fitted to a training set
(:mod:`baufix_kb.evaluation`, ``docs/evaluation.md``)."""
from __future__ import annotations

import json
import os
import sys

from ernest.errors import InputError, UsageError


def _size(text: str):
    import re
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or not (32 <= int(m.group(1)) <= 4096 and 32 <= int(m.group(2)) <= 4096):
        raise UsageError(f"--size: expected WIDTHxHEIGHT (32..4096), e.g. 640x480, not {text!r}")
    return int(m.group(1)), int(m.group(2))


def _list(text: str, allowed, what: str) -> tuple:
    items = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [x for x in items if x not in allowed]
    if bad or not items:
        raise UsageError(f"{what}: expected a comma-separated list of {', '.join(allowed)}, not {text!r}")
    return tuple(dict.fromkeys(items))


class _Progress:
    """A progress bar on stderr when it is a terminal, else a plain line per scene, or
    nothing (``enabled`` False)."""

    def __init__(self, total: int, enabled: bool, what: str):
        from ernest.cliutil import progress_bar
        self.total, self.count, self.what = total, 0, what
        self.enabled = enabled and bool(total)
        self.bar = progress_bar(total, "scene", what) if self.enabled else None

    def __call__(self):
        self.count += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            print(f"[{self.count}/{self.total}] {self.what}", file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _specs(args, seed):
    from baufix_kb import evaluation as ev
    if args.data:
        specs = ev.folder_specs(args.data)
        if not specs:
            raise InputError("no labelled images here (NAME.png with NAME.truth.json, or with "
                             "NAME.photo-truth.json and NAME.mask.png)", args.data)
        return specs[:args.scenes] if args.scenes_given else specs
    presets = _list(args.presets, ev.PRESETS[args.renderer], "--presets") if args.presets else None
    if args.renderer == "photo":
        from baufix_kb.photo.render import mitsuba
        mitsuba()                                   # MissingRenderer: one line, exit 2
    size = _size(args.size) if args.size else ((640, 480) if args.renderer == "flat" else (320, 240))
    return ev.generated_specs(args.scenes, seed, args.renderer, presets, size, args.samples)


def _evaluate(args) -> int:
    from ernest.cliutil import out_dir
    from baufix_kb import evaluation as ev
    from baufix_kb.difficulty import DEFAULT_CLASSIFIER, THESIS_CLASSIFIER, classifier
    series = _list(args.series, ev.SERIES, "--series")
    args.scenes_given = args.scenes is not None
    if args.scenes is None:
        args.scenes = 60 if args.fit else 20
    seed = args.seed if args.seed is not None else (ev.TRAIN_SEED if args.fit else ev.TEST_SEED)
    path = args.classifier or (THESIS_CLASSIFIER if args.fit else DEFAULT_CLASSIFIER)
    clf = classifier(path)                          # a bad file: one line, exit 2, before any work
    specs = _specs(args, seed)
    if not specs:
        raise InputError("the test set is empty (-n 0?)")
    out = out_dir(args.out)
    bar = _Progress(len(specs), not args.no_progress, "fit" if args.fit else "evaluate")
    try:
        tasks = ev.evaluate_specs(specs, series, path, jobs=args.jobs, progress=bar)
    finally:
        bar.close()
    tasks, errors = ev.split_errors(tasks)
    if errors:
        print(f"warning: {len(errors)} analyses failed with an internal error and are not counted, "
              f"the first: {errors[0]['scene']} ({errors[0]['series']}): {errors[0]['error']}", file=sys.stderr)
    if not tasks:
        raise InputError(f"the test set has no clusters to judge ({len(specs)} scenes)")
    meta = {"scenes": len(specs), "series": list(series), "classifier": os.path.abspath(path), "errors": errors,
            "source": os.path.abspath(args.data) if args.data else
            {"renderer": args.renderer, "seeds": [seed, seed + len(specs) - 1],
             "presets": sorted({s.preset for s in specs}), "size": list(specs[0].size),
             **({"samples": args.samples} if args.renderer == "photo" else {})}}
    if args.fit:
        return _fit(args, clf, tasks, meta, out)
    rows = ev.accuracy_table(tasks, series)
    files = [os.path.join(out, f) for f in ("accuracy.csv", "accuracy.json", "accuracy.png", "accuracy.svg")]
    ev.write_table(rows, files[0], files[1], meta, tasks)
    ev.plot_accuracy(rows, files[2:], series)
    if args.json:
        print(json.dumps({"settings": meta, "table": rows, "files": files}, indent=1))
    else:
        print(ev.format_table(rows, series))
        for s in series:
            sel = [t for t in tasks if t["series"] == s]
            print(f"{s} input: {sum(t['success'] for t in sel)}/{len(sel)} clusters detected as expected")
        print("wrote " + ", ".join(files))
    return 0


def _fit(args, base, tasks, meta, out) -> int:
    from ernest.fuzzy import dump_classifier
    from baufix_kb import evaluation as ev
    clf, info = ev.fit_classifier(tasks, base)
    target = args.write or os.path.join(out, "difficulty.yaml")
    with open(os.path.join(out, "training.json"), "w", encoding="utf-8") as fh:
        json.dump({"settings": meta, "tasks": tasks}, fh, indent=1)
        fh.write("\n")
    source = meta["source"]
    clf = type(clf)("baufix-difficulty", clf.inputs, clf.output, clf.output_range, clf.rules,
                    "Difficulty of assembly detection in a cluster of labeled regions (thesis 6.2), "
                    "input sets fitted to a training set", None,
                    {"fit": {"base": os.path.basename(meta["classifier"]), "training": source,
                             "series": meta["series"], **info}})
    header = ("The difficulty classifier (thesis 6.2): the rules and output sets of difficulty_thesis.yaml,\n"
              "the input sets fitted by `ernest evaluate --fit` (docs/evaluation.md); `fit` says on what.\n"
              "Written by ernest evaluate --fit; regenerate rather than edit.")
    text = dump_classifier(clf, header)
    try:
        with open(target, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", target) from None
    sets = os.path.join(out, "difficulty_sets.png")
    ev.plot_sets(clf, [sets])
    if args.json:
        print(json.dumps({"classifier": target, "sets": sets, **info}, indent=1))
    else:
        print(f"fitted on {info['clusters']} clusters ({info['failures']} failures): "
              f"AUC of D for failures {info['auc_base']:.3f} -> {info['auc']:.3f}; levels "
              + ", ".join(f"{k} {v}" for k, v in info["levels"].items()))
        print(f"wrote {target}, {sets}")
    return 0


def add_commands(cli) -> None:
    from ernest.cliutil import bounded_int
    p = cli.command("evaluate", "Detection accuracy by task difficulty (thesis Fig. 6.5) on generated "
                    "or labelled scenes; --fit calibrates the difficulty classifier.")
    p.add_argument("-n", "--scenes", type=bounded_int(0, 100000), default=None, metavar="N",
                   help="scenes to generate (default 20; 60 with --fit); with --data at most N of them")
    p.add_argument("--seed", type=bounded_int(0, 2 ** 31 - 200000), default=None,
                   help="seed of the first scene, scene k gets seed+k (default 500000 for tests, "
                        "700000 for --fit)")
    p.add_argument("--renderer", choices=["flat", "photo"], default="flat",
                   help="flat drawings or Mitsuba photo renders (the photo extra; slow: use a small "
                        "--size and --samples)")
    p.add_argument("--presets", metavar="LIST",
                   help="difficulty presets taken in turn (flat: easy,medium,hard,very-hard; photo: a,b,c; "
                        "default all)")
    p.add_argument("--size", metavar="WxH", help="image size (default 640x480 flat, 320x240 photo)")
    p.add_argument("--samples", type=bounded_int(1, 4096), default=8, metavar="SPP",
                   help="photo renderer: samples per pixel (default 8)")
    p.add_argument("--data", metavar="DIR",
                   help="evaluate on the labelled images of DIR instead (NAME.png + NAME.truth.json, or "
                        "NAME.photo-truth.json + NAME.mask.png; docs/formats.md)")
    p.add_argument("--series", default="corrected,real",
                   help="corrected (truth labels) and/or real (segmenter) input (default both)")
    p.add_argument("--classifier", metavar="FILE",
                   help="difficulty classifier (default baufix_kb/difficulty.yaml; with --fit the base whose "
                        "rules are kept, default difficulty_thesis.yaml)")
    p.add_argument("--fit", action="store_true",
                   help="fit the classifier's fuzzy sets to this (training) set and write a classifier file")
    p.add_argument("--write", metavar="FILE", help="with --fit: the classifier file to write "
                   "(default OUT/difficulty.yaml)")
    p.add_argument("--jobs", type=bounded_int(1, 64), default=1, metavar="N",
                   help="local worker processes (default 1)")
    p.add_argument("-o", "--out", default="evaluation", metavar="DIR",
                   help="folder for accuracy.csv/.json/.png/.svg (default ./evaluation)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=_evaluate)
