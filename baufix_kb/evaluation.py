"""Detection accuracy by the difficulty of the task (thesis 6.3, Fig. 6.5).

A test set is a list of scenes -- rendered on the fly (:func:`generated_specs`: the flat
renderer or the photo renderer, seeded) or read from a folder of the user's labelled images
(:func:`folder_specs`: ``NAME.png`` with ``NAME.truth.json``, or ``NAME.photo-truth.json``
and ``NAME.mask.png``; ``docs/formats.md``). Every scene is analysed twice, as in the thesis:

- *corrected input*: the ground truth as recogniser output (:func:`baufix_kb.vision.truth_to_regions`,
  :func:`baufix_kb.vision.phototruth.photo_truth_regions`);
- *real input*: the regions ernest's segmenter finds in the image (what ``ernest analyze
  IMAGE --kb baufix`` reads; photos with the truth's camera).

Each cluster of a series' input with two or more parts (or holding a truth assembly) is one
task. Its difficulty D is the fuzzy classifier's (:mod:`baufix_kb.difficulty`) on that
input; it counts as a success if the mating feature graphs of the assemblies detected in it
are those one would expect from what is visible (6.3): one isomorphic graph
(:func:`baufix_kb.mfg.same_assembly`) for each truth assembly whose regions lie mostly in the
cluster, and nothing else (an assembly made of loose parts is a failure). Regions are
assigned to truth parts by the instance mask (the flat truth's visible polygons): the part
covering most of a region's pixels. A cluster whose expected assembly has a part the image
does not show (fewer than :data:`MIN_VISIBLE` pixels) cannot be judged and is left out.

:func:`accuracy_table` rounds D to 0.1 and gives per value and series the number of clusters
and the share of successes; :func:`plot_accuracy` draws it like Fig. 6.5.
"""
from __future__ import annotations

import csv
import json
import os
import random
from dataclasses import asdict, dataclass, field

import numpy as np

from ernest.errors import InputError

SERIES = ("corrected", "real")
PRESETS = {"flat": ("easy", "medium", "hard", "very-hard"), "photo": ("a", "b", "c")}
#: seeds of generated test scenes (scene k: TEST_SEED + k) and of the training set of --fit;
#: tools/expected_sizes.py uses 910000 +, benchmarks/detection.py 300000 + and 400000 +
TEST_SEED = 500000
TRAIN_SEED = 700000
MIN_VISIBLE = 20
IMAGE_EXTS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


@dataclass(frozen=True)
class SceneSpec:
    """One scene of a test set: generated (``seed``, ``renderer``, ``preset``) or read
    (``image`` and ``truth`` paths, ``mask`` for photographs)."""
    name: str
    renderer: str = "flat"
    seed: int | None = None
    preset: str | None = None
    size: tuple = (640, 480)
    samples: int = 16
    image: str | None = None
    truth: str | None = None
    mask: str | None = None


@dataclass
class Scene:
    name: str
    image: np.ndarray
    truth: dict
    mask: np.ndarray           # part id per pixel (0: none)
    kind: str                  # "flat" or "photo"


@dataclass
class Task:
    """One cluster of one series' input."""
    scene: str
    series: str
    cluster: int
    regions: list
    difficulty: dict
    success: bool
    expected: list = field(default_factory=list)     # truth plans
    found: list = field(default_factory=list)        # detected plans
    partial: bool = False

    @property
    def D(self) -> float:
        return float(self.difficulty["D"])


# ----------------------------------------------------------------------------- test sets
def generated_specs(n: int, seed: int = TEST_SEED, renderer: str = "flat", presets=None,
                    size=(640, 480), samples: int = 16) -> list[SceneSpec]:
    """``n`` scenes, scene k with seed ``seed + k`` and the presets taken in turn."""
    if renderer not in PRESETS:
        raise InputError(f"unknown renderer {renderer!r} (flat, photo)")
    presets = tuple(presets or PRESETS[renderer])
    for p in presets:
        if p not in PRESETS[renderer]:
            raise InputError(f"the {renderer} renderer has no difficulty preset {p!r} "
                             f"({', '.join(PRESETS[renderer])})")
    return [SceneSpec(f"{renderer}-{presets[k % len(presets)]}-{seed + k}", renderer, seed + k,
                      presets[k % len(presets)], tuple(size), samples) for k in range(n)]


def folder_specs(folder: str) -> list[SceneSpec]:
    """The labelled images of a folder: ``NAME.<image>`` with ``NAME.truth.json`` (the flat
    renderer's truth format) or with ``NAME.photo-truth.json`` and ``NAME.mask.png`` (the
    photo truth format); or the layout of ``../shared/photos``: ``images/NAME.png``,
    ``truth/NAME.json``, ``masks/NAME.png``. Images without truth are skipped. Sorted by name."""
    if not os.path.isdir(folder):
        raise InputError("not a folder", folder)
    out = []
    images, truths, masks = (os.path.join(folder, d) for d in ("images", "truth", "masks"))
    if os.path.isdir(images) and os.path.isdir(truths) and os.path.isdir(masks):
        for f in sorted(os.listdir(images)):
            stem, ext = os.path.splitext(f)
            t, m = os.path.join(truths, stem + ".json"), os.path.join(masks, stem + ".png")
            if ext.lower() in IMAGE_EXTS and os.path.isfile(t) and os.path.isfile(m):
                out.append(SceneSpec(stem, "photo", image=os.path.join(images, f), truth=t, mask=m))
        return out
    for f in sorted(os.listdir(folder)):
        stem, ext = os.path.splitext(f)
        if ext.lower() not in IMAGE_EXTS or stem.endswith(".mask") or f.startswith("."):
            continue
        flat = os.path.join(folder, stem + ".truth.json")
        photo = os.path.join(folder, stem + ".photo-truth.json")
        mask = os.path.join(folder, stem + ".mask.png")
        if os.path.isfile(flat):
            out.append(SceneSpec(stem, "flat", image=os.path.join(folder, f), truth=flat))
        elif os.path.isfile(photo) and os.path.isfile(mask):
            out.append(SceneSpec(stem, "photo", image=os.path.join(folder, f), truth=photo, mask=mask))
    return out


def flat_plans(seed: int) -> list[str]:
    """One or two random planar assemblies of 1-6 bolts for the scene of ``seed``."""
    from .planar import random_planar_plan
    rng = random.Random(seed)
    count = 1 if rng.random() < 0.5 else 2
    return [random_planar_plan(rng.randint(1, 6), seed * 7 + j) for j in range(count)]


def make_scene(spec: SceneSpec) -> Scene:
    """Render or read the scene of ``spec``."""
    if spec.image is not None:
        return _read_scene(spec)
    if spec.renderer == "flat":
        from .vision import render_scene
        from .vision.truth import flat_mask
        image, truth = render_scene(flat_plans(spec.seed), seed=spec.seed, size=tuple(spec.size),
                                    difficulty=spec.preset)
        return Scene(spec.name, image, truth, flat_mask(truth), "flat")
    from .photo import random_scene
    image, mask, truth = random_scene(spec.seed, spec.preset, size=tuple(spec.size), samples=spec.samples)
    return Scene(spec.name, image, truth, mask.astype(np.int32), "photo")


def _read_scene(spec: SceneSpec) -> Scene:
    import cv2
    from ernest.textfiles import read_json
    from .vision.imageio import read_image
    image = read_image(spec.image)
    truth = read_json(spec.truth, "truth file")
    if spec.renderer == "flat":
        from .jsonfiles import check_truth
        from .vision.truth import flat_mask
        try:
            check_truth(truth)
        except InputError as exc:
            raise InputError(exc.message, spec.truth) from None
        mask = flat_mask(truth)
    else:
        if not isinstance(truth, dict) or truth.get("format") != "photoreal-baufix-truth":
            raise InputError("not a photo truth file (format photoreal-baufix-truth)", spec.truth)
        mask = cv2.imread(spec.mask, cv2.IMREAD_UNCHANGED)
        if mask is None or mask.ndim != 2:
            raise InputError("not a single-channel instance mask", spec.mask)
        mask = mask.astype(np.int32)
    if mask.shape != image.shape[:2]:
        raise InputError(f"the truth's image size {mask.shape[1]}x{mask.shape[0]} is not the image's "
                         f"{image.shape[1]}x{image.shape[0]}", spec.truth)
    return Scene(spec.name, image, truth, mask, spec.renderer)


# ----------------------------------------------------------------------------- inputs
def _camera(scene: Scene):
    P = (scene.truth.get("camera") or {}).get("P_mm") if scene.kind == "photo" else None
    return None if P is None else np.asarray(P, float)


def corrected_input(scene: Scene) -> dict:
    """The truth as recogniser output, with the truth's geometry (bolt heads and tips, holes;
    as ``benchmarks/detection.py`` and ``benchmarks/photos.py`` give it); what
    :func:`baufix_kb.photogeom.complete` would add to it the truth already has."""
    if scene.kind == "flat":
        from .vision import truth_to_regions
        return truth_to_regions(scene.truth)
    from .vision.phototruth import photo_truth_regions
    return photo_truth_regions(scene.truth, scene.mask.astype(np.uint8))


def real_input(scene: Scene) -> dict:
    """What the reader hook of ``ernest analyze IMAGE --kb baufix`` makes of the image."""
    from . import photogeom
    from .vision.segmenter import segment_image
    data = segment_image(scene.image, method="auto")
    photogeom.complete(data, _camera(scene))
    return data


# ----------------------------------------------------------------------------- success
def region_parts(data: dict, mask: np.ndarray) -> dict[str, int]:
    """Region id → the truth part covering most of its pixels (regions without one left out)."""
    import cv2
    out = {}
    h, w = mask.shape
    for r in data["regions"]:
        if r.get("label") == "SHADOW":
            continue
        poly = np.asarray(r.get("polygon") or [], np.int32).reshape(-1, 2)
        if len(poly) < 3:
            continue
        x0, y0 = np.maximum(poly.min(axis=0), 0)
        x1, y1 = np.minimum(poly.max(axis=0) + 1, (w, h))
        if x1 <= x0 or y1 <= y0:
            continue
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillPoly(m, [poly - (x0, y0)], 1)
        ids = mask[y0:y1, x0:x1][m > 0]
        ids = ids[ids > 0]
        if ids.size:
            vals, counts = np.unique(ids, return_counts=True)
            out[str(r["id"])] = int(vals[np.argmax(counts)])
    return out


def _truth_assemblies(truth: dict):
    """(index, plan, part ids) of the truth's assemblies."""
    parts = truth["parts"]
    out = []
    for k, a in enumerate(truth.get("assemblies") or ()):
        idx = a.get("index", k)
        ids = [int(p["id"]) for p in parts if p.get("assembly") == idx]
        out.append((idx, a["plan"], ids))
    return out


def _matched(expected, found) -> bool:
    """Every expected graph has its own isomorphic found graph, and nothing is left over."""
    from .mfg import same_assembly
    if len(expected) != len(found):
        return False
    used = set()
    for g in expected:
        k = next((j for j, f in enumerate(found) if j not in used and same_assembly(f, g)), None)
        if k is None:
            return False
        used.add(k)
    return True


def cluster_tasks(kb, data: dict, scene: Scene, series: str, clf=None) -> list[Task]:
    """Detect on ``data`` and judge every cluster (module docstring)."""
    from .detect import detect, summarize
    from .mfg import plan_to_graph
    from .plans import parse_plan
    summary = summarize(data, detect(kb, data), None, classifier=clf)
    owner = region_parts(data, scene.mask)
    visible = dict(zip(*np.unique(scene.mask[scene.mask > 0], return_counts=True)))
    home: dict[int, list] = {}
    undecidable = set()
    for idx, plan, ids in _truth_assemblies(scene.truth):
        regions = [rid for rid, pid in owner.items() if pid in ids]
        per_cluster: dict[int, int] = {}
        for c in summary["clusters"]:
            n = sum(str(r) in regions for r in c["regions"])
            if n:
                per_cluster[c["index"]] = n
        if not per_cluster:
            continue
        best = max(per_cluster, key=lambda k: (per_cluster[k], -k))
        if any(int(visible.get(pid, 0)) < MIN_VISIBLE for pid in ids):
            undecidable.add(best)
        home.setdefault(best, []).append(plan)
    tasks = []
    for c in summary["clusters"]:
        d = c["difficulty"]
        expected = home.get(c["index"], [])
        if c["index"] in undecidable or (d["x"]["P"] < 2 and not expected):
            continue
        found = [a["_graph"] for a in c["assemblies"]]
        ok = _matched([plan_to_graph(parse_plan(p)) for p in expected], found)
        tasks.append(Task(scene.name, series, c["index"], list(c["regions"]), d, ok, list(expected),
                          [a["plan"] for a in c["assemblies"]], bool(c["partial"])))
    return tasks


_KB = None


def _kb():
    global _KB
    if _KB is None:
        from ernest import load_kb
        _KB = load_kb("baufix")
    return _KB


def evaluate_scene(spec: SceneSpec, series=SERIES, classifier_path: str | None = None) -> list[dict]:
    """The tasks of one scene in both series, as dicts (what a worker process returns); an
    analysis that fails with an internal error gives one ``{"scene", "series", "error"}``
    record instead of its tasks (:func:`split_errors`)."""
    from .difficulty import classifier
    clf = classifier(classifier_path)
    scene = make_scene(spec)
    out = []
    for s in series:
        data = corrected_input(scene) if s == "corrected" else real_input(scene)
        try:
            out += [asdict(t) for t in cluster_tasks(_kb(), data, scene, s, clf)]
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 -- a detector bug: reported, not fatal to the run
            out.append({"scene": spec.name, "series": s, "error": f"{type(exc).__name__}: {exc}"})
    return out


def split_errors(records: list[dict]) -> tuple[list[dict], list[dict]]:
    """(tasks, errors): the analyses that raised (``{"scene", "series", "error"}``) apart."""
    return [r for r in records if "error" not in r], [r for r in records if "error" in r]


def evaluate_specs(specs, series=SERIES, classifier_path=None, jobs: int = 1, progress=None) -> list[dict]:
    """:func:`evaluate_scene` of every spec (``jobs`` local processes), in spec order;
    ``progress`` is called once per finished scene."""
    results: list = [None] * len(specs)
    if jobs <= 1 or len(specs) <= 1:
        for k, spec in enumerate(specs):
            results[k] = evaluate_scene(spec, series, classifier_path)
            if progress:
                progress()
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed
        ctx = multiprocessing.get_context("spawn" if os.name == "nt" else "fork")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(evaluate_scene, spec, tuple(series), classifier_path): k
                       for k, spec in enumerate(specs)}
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                if progress:
                    progress()
    return [t for r in results for t in r]


# ----------------------------------------------------------------------------- tables
def rounded(d: float) -> float:
    """D rounded to 0.1 (halves up, as the thesis' 0.1, ..., 0.8)."""
    return float(np.floor(float(d) * 10 + 0.5 + 1e-9) / 10)


def accuracy_table(tasks: list[dict], series=SERIES) -> list[dict]:
    """Per rounded difficulty (ascending): ``{"difficulty", "<series>_n", "<series>_success",
    "<series>_accuracy"}`` (accuracy None where a series has no cluster)."""
    values = sorted({rounded(t["difficulty"]["D"]) for t in tasks})
    rows = []
    for v in values:
        row = {"difficulty": v}
        for s in series:
            sel = [t for t in tasks if t["series"] == s and rounded(t["difficulty"]["D"]) == v]
            ok = sum(bool(t["success"]) for t in sel)
            row[f"{s}_n"] = len(sel)
            row[f"{s}_success"] = ok
            row[f"{s}_accuracy"] = round(ok / len(sel), 4) if sel else None
        rows.append(row)
    return rows


def write_table(rows: list[dict], path_csv: str, path_json: str, meta: dict, tasks: list[dict]) -> None:
    keys = list(rows[0]) if rows else ["difficulty"]
    with open(path_csv, "w", encoding="utf-8", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in keys})
    with open(path_json, "w", encoding="utf-8") as fh:
        json.dump({"settings": meta, "table": rows, "tasks": tasks}, fh, indent=1)
        fh.write("\n")


def format_table(rows: list[dict], series=SERIES) -> str:
    head = f"{'D':>4s} " + " ".join(f"{s + ' input':>22s}" for s in series)
    lines = [head]
    for r in rows:
        cells = []
        for s in series:
            n, ok, acc = r[f"{s}_n"], r[f"{s}_success"], r[f"{s}_accuracy"]
            cells.append(f"{'-':>22s}" if not n else f"{100 * acc:8.1f} % ({ok:3d}/{n:3d})".rjust(22))
        lines.append(f"{r['difficulty']:4.1f} " + " ".join(cells))
    return "\n".join(lines)


def plot_accuracy(rows: list[dict], paths, series=SERIES, title: str | None = None) -> None:
    """Accuracy against rounded difficulty, one line per series (Fig. 6.5), to every path
    (PNG, SVG by extension)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    styles = {"corrected": ("o-", "corrected input"), "real": ("s--", "real input")}
    for s in series:
        pts = [(r["difficulty"], r[f"{s}_accuracy"], r[f"{s}_n"]) for r in rows if r[f"{s}_n"]]
        if not pts:
            continue
        xs, ys, ns = zip(*pts)
        fmt, label = styles.get(s, ("^-", s))
        ax.plot(xs, ys, fmt, label=label, lw=1.5, ms=5)
        for x, y, n in zip(xs, ys, ns):
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(0, 6 if s == "corrected" else -12),
                        ha="center", fontsize=7, color="grey")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.05)
    ax.set_xticks(np.linspace(0, 1, 11))
    ax.set_xlabel("difficulty of a detection task")
    ax.set_ylabel("average correctness")
    ax.set_title(title or "Detection accuracy by difficulty (cf. thesis Fig. 6.5)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8, title="grey: clusters per point", title_fontsize=7)
    fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)


# ----------------------------------------------------------------------------- fitting
#: candidate quantile levels of the corners (few: 1 until q1, 0 at q2; some: 0 at q1, 1 at
#: q2, 0 at q3; many: 0 at q2, 1 at q3)
FIT_LEVELS = ((0.1, 0.4, 0.7), (0.2, 0.5, 0.8), (0.3, 0.6, 0.9), (0.1, 0.5, 0.9),
              (0.25, 0.6, 0.85), (0.4, 0.7, 0.95))
#: the smallest distance between corners per variable
FIT_STEP = {"P": 1.0, "B": 1.0, "A": 0.1, "O": 0.01}


def failure_auc(D, failed) -> float:
    """The probability that a failed task has a higher difficulty than a successful one
    (ties count half): how well D ranks the failures; 0.5 if one side is empty."""
    D = np.asarray(D, float)
    failed = np.asarray(failed, bool)
    a, b = D[failed], D[~failed]
    if not len(a) or not len(b):
        return 0.5
    diff = a[:, None] - b[None, :]
    return float(((diff > 0).sum() + 0.5 * (diff == 0).sum()) / diff.size)


def quantile_sets(values, levels, names, step: float) -> dict:
    """A partition of three sets (``names``) with corners at the quantiles ``levels`` of
    ``values``, at least ``step`` apart (rounded to 3 decimals)."""
    q = [float(np.quantile(values, lv)) for lv in levels]
    for k in range(1, 3):
        q[k] = max(q[k], q[k - 1] + step)
    q = [round(v, 3) for v in q]
    lo, mid, hi = names
    return {lo: [[q[0], 1.0], [q[1], 0.0]], mid: [[q[0], 0.0], [q[1], 1.0], [q[2], 0.0]],
            hi: [[q[1], 0.0], [q[2], 1.0]]}


def fit_classifier(tasks: list[dict], base, rounds: int = 2):
    """Input sets of ``base`` fitted to training ``tasks`` (both series): each variable's
    three sets get corners at quantiles of the training features, the levels chosen per
    variable from :data:`FIT_LEVELS` or the base's own sets (coordinate ascent from the
    base, ``rounds`` passes, variables in order, the first best kept on ties) to maximise
    :func:`failure_auc` of D.
    Deterministic: the same tasks give the same classifier. Returns ``(classifier, info)``."""
    if not tasks:
        raise InputError("--fit: the training set has no clusters")
    xs = {v.name: np.array([float(t["difficulty"]["x"][v.name]) for t in tasks]) for v in base.inputs}
    failed = [not t["success"] for t in tasks]
    vectors = [t["difficulty"]["x"] for t in tasks]
    choice = {v.name: -1 for v in base.inputs}          # -1: the base's sets

    def build(ch):
        return base.with_sets({v.name: quantile_sets(xs[v.name], FIT_LEVELS[ch[v.name]], v.set_names(),
                                                     FIT_STEP.get(v.name, 0.01))
                               for v in base.inputs if ch[v.name] >= 0})

    def score(ch):
        return failure_auc(build(ch).values(vectors), failed)

    best = score(choice)
    for _ in range(rounds):
        for v in base.inputs:
            for k in range(-1, len(FIT_LEVELS)):
                trial = dict(choice, **{v.name: k})
                s = score(trial)
                if s > best + 1e-12:
                    best, choice = s, trial
    clf = build(choice)
    info = {"auc": round(best, 4), "auc_base": round(failure_auc(base.values(vectors), failed), 4),
            "levels": {k: (list(FIT_LEVELS[c]) if c >= 0 else "base") for k, c in choice.items()},
            "clusters": len(tasks),
            "failures": int(sum(failed))}
    return clf, info


def plot_sets(clf, paths, x=None) -> None:
    """The fuzzy sets of every input and of the output (thesis Figs. 6.2, 6.3), one panel
    each; with a vector ``x`` its values marked and the merged output set of its firing rules
    shaded (Fig. 6.4(c))."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = list(clf.inputs) + [clf.output]
    fig, axes = plt.subplots(len(panels), 1, figsize=(6, 1.55 * len(panels)))
    for ax, var in zip(axes, panels):
        is_out = var is clf.output
        xs = sorted({p[0] for s in var.sets for p in s.points})
        lo, hi = (clf.output_range if is_out else (min(xs[0], 0.0), xs[-1] + 0.25 * (xs[-1] - xs[0] or 1)))
        grid = np.linspace(lo, hi, 400)
        for s in var.sets:
            ax.plot(grid, [s.mu(g) for g in grid], lw=1.3, label=s.name)
        if x is not None and not is_out:
            ax.axvline(float(x[var.name]), color="k", lw=0.8, ls=":")
        ax.set_ylim(0, 1.08)
        ax.set_xlim(lo, hi)
        ax.set_ylabel(var.name, rotation=0, labelpad=12)
        if is_out:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=5, frameon=False)
        else:
            ax.legend(fontsize=7, loc="center right", frameon=False)
        ax.tick_params(labelsize=7)
    if x is not None:
        c = clf.classify(x)
        if c.value is not None:
            axes[-1].fill_between(c.grid, c.output, color="grey", alpha=0.4)
            axes[-1].axvline(c.value, color="k", lw=1)
            axes[-1].set_title(f"x = ({', '.join(f'{x[v.name]:g}' for v in clf.inputs)}): "
                               + ", ".join(f"{f.rule} ({f.alpha:.3g}, {f.consequence})" for f in c.firing)
                               + f"; D = {c.value:.2f}", fontsize=8)
    fig.suptitle(f"fuzzy sets of {clf.name}", fontsize=9)
    fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=110)
    plt.close(fig)
