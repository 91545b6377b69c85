"""Train the photo segmenter (``baufix_kb/models/photoseg.onnx``) on renders of our own.

Stages, each reproducible (seeded) and runnable on its own::

    python tools/train_photoseg.py render [--train 297] [--rare 59] [--stress 100] [--shard K/N] [--cache DIR]
    python tools/train_photoseg.py train  [--steps N] [--seed S] [--instance-weight W] [--cache DIR] [--out FILE]
    python tools/train_photoseg.py merge  A.onnx B.onnx [--domain D.onnx] [--out FILE]
    python tools/train_photoseg.py eval   [--cache DIR] [--model FILE] [--parts FILE|none] [--photos ../shared/photos]

``render`` draws random photo scenes (:func:`baufix_kb.photo.random_scene`, presets a/b/c,
320×240, 8 samples) into the cache directory (default ``~/.cache/ernest/photoseg``, never the
repository): training seeds ``TRAIN_SEED + i`` on every table but :data:`HELD_OUT_TABLE`, and
two evaluation sets, held-out seeds (``TEST_SEED + i``, the training tables) and the held-out
table (``TEST_SEED + 500 + i``); with ``--rare`` and ``--stress`` extra training scenes of
rare parts (:func:`rare_scene`) and of the net's failure cases (:func:`stress_scene`);
``--shard K/N`` lets N processes share the work. ``train`` fits the small fully
convolutional net of :func:`build_net` (PyTorch, CPU, one thread by default, seeded) and
exports it to ONNX (with ``--instance-weight`` also the instance head of Panoptic-DeepLab's
centres and offsets); ``merge`` makes one ensemble model of several. ``eval`` prints pixel
accuracy and parts labelled per class on the two held-out sets, on the reference photos
(by their instance masks) and on flat renders, the domain head's extremes and the time.

Needs the ``train`` extra (``pip install '.[train]'``: torch, onnx) and the ``photo`` extra
(Mitsuba) for ``render``.
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from baufix_kb.vision.photoseg import (CLASSES, COLOURS, INPUT_SIZE, INSTANCE_CHANNELS,  # noqa: E402
                                       instance_targets, label_targets)

TRAIN_SEED = 10000
TEST_SEED = 900000
HELD_OUT_TABLE = "beige linen"
PRESET_CYCLE = "abcbc"
DEFAULT_CACHE = os.path.join(os.path.expanduser("~"), ".cache", "ernest", "photoseg")
DEFAULT_MODEL = os.path.join(os.path.dirname(HERE), "baufix_kb", "models", "photoseg.onnx")


# ------------------------------------------------------------------ render
def _job_list(n_train: int, n_test: int, n_table: int):
    """(split, preset, seed, table or None) in the order they are rendered: the evaluation
    sets interleaved with the first training images, so a stopped run has some of each."""
    from baufix_kb.photo.presets import PRESETS
    jobs = []
    train = []
    for i in range(n_train):
        d = PRESET_CYCLE[i % len(PRESET_CYCLE)]
        train.append(("train", d, TRAIN_SEED + i, None))
    test = [("test", "abc"[i % 3], TEST_SEED + i, None) for i in range(n_test)]
    table = [("table", "abc"[i % 3], TEST_SEED + 500 + i, HELD_OUT_TABLE) for i in range(n_table)]
    evals = [j for pair in zip(test, table) for j in pair] + test[len(table):] + table[len(test):]
    k = 0
    while train or evals:
        if train:
            jobs.append(train.pop(0))
        if evals and k % 4 == 3:
            jobs.append(evals.pop(0))
        elif not train and evals:
            jobs.append(evals.pop(0))
        k += 1
    del PRESETS
    return jobs


def _table_for(preset_name: str, seed: int) -> str:
    """A training table for ``seed``: the preset's tables without the held-out one."""
    from baufix_kb.photo.presets import PRESETS
    tables = [t for t in PRESETS[preset_name].tables if t != HELD_OUT_TABLE]
    rng = np.random.default_rng([seed, 11])
    return tables[int(rng.integers(len(tables)))]


RARE_SEED = 20000
#: loose parts of the rare kinds (felly, socket, rhomb-nut, ring; cubes, which the net
#: confuses with bolt heads): drawn for the extra training scenes of :func:`rare_scene`
RARE_KINDS = ("FELLY", "FELLY", "SOCKET", "RNUT", "RING", "CUBE", "CUBE")


def rare_scene(seed: int, difficulty: str, table: str, samples: int = 8, size=INPUT_SIZE):
    """A training scene: the preset's random assemblies plus 2–5 loose parts of
    :data:`RARE_KINDS` (random scenes have few fellies and sockets); ``(image, mask,
    truth)`` as :func:`baufix_kb.photo.random_scene`, the same for the same arguments."""
    from baufix_kb.photo.random_scenes import random_plans
    rng = np.random.default_rng([int(seed), 13])

    def draw():
        plans = random_plans(rng, difficulty)
        return plans, [RARE_KINDS[int(rng.integers(len(RARE_KINDS)))]
                       for _ in range(int(rng.integers(2, 6)))]
    return _first_buildable(rng, draw, difficulty, seed, difficulty, table, samples, size)


def _first_buildable(rng, draw, layout_preset, seed, difficulty, table, samples, size):
    """Render the first scene of ``draw()``'s ``(plans, loose parts)`` that can be built
    (laid out with preset ``layout_preset``); up to 20 draws."""
    from ernest.errors import InputError, UsageError
    from baufix_kb.photo.random_scenes import build
    from baufix_kb.photo.render import render_photo
    last = None
    for _ in range(20):
        plans, loose = draw()
        try:
            scene = build(plans, loose=loose, seed=int(rng.integers(0, 2 ** 31)),
                          difficulty=layout_preset)
        except (InputError, UsageError) as exc:
            last = exc
            continue
        return render_photo(scene, seed=int(seed), size=size, samples=samples,
                            difficulty=difficulty, table=table)
    raise last


STRESS_SEED = 30000
#: loose parts of the stress scenes (:func:`stress_scene`): the pairs the net confuses
#: (orange bolts and rhomb-nuts, fellies and red bolts or cubes, bars on bars)
STRESS_LOOSE = (dict(kind="BOLT", colour="orange"), dict(kind="RNUT"), dict(kind="FELLY"),
                dict(kind="BOLT", colour="red"), dict(kind="BAR"), dict(kind="CUBE"),
                dict(kind="SOCKET"), dict(kind="RNUT"), dict(kind="FELLY"))


def stress_scene(seed: int, difficulty: str, table: str, samples: int = 8, size=INPUT_SIZE):
    """A training scene of the net's failure cases: 1–2 assemblies of 2–4 bolts whose bolts
    mostly go into cubes and rhomb-nuts and through several bars (``random_assembly`` with
    ``p_cube_anchor`` 0.85, ``p_rnut`` 0.5, ``p_extra_bar`` 0.4: bolt heads next to cube
    faces, bars on bars), plus 2–5 loose parts of :data:`STRESS_LOOSE`, on the small table
    area of preset c (parts touching) or, for b, on b's; camera, light and table of preset
    ``difficulty``. ``(image, mask, truth)``, the same for the same arguments."""
    import random as _random
    from baufix_kb.andor import assembly_plan
    from baufix_kb.generate import random_assembly
    rng = np.random.default_rng([int(seed), 17])

    def draw():
        plans = [assembly_plan(random_assembly(int(rng.integers(2, 5)),
                                               _random.Random(int(rng.integers(0, 2 ** 31))),
                                               p_cube_anchor=0.85, p_extra_bar=0.4, p_rnut=0.5))
                 for _ in range(int(rng.integers(1, 3)))]
        return plans, [dict(STRESS_LOOSE[int(rng.integers(len(STRESS_LOOSE)))])
                       for _ in range(int(rng.integers(2, 6)))]
    return _first_buildable(rng, draw, "b" if difficulty == "b" else "c", seed, difficulty,
                            table, samples, size)


def render(cache: str, n_train: int, n_test: int, n_table: int, samples: int = 8,
           n_rare: int = 0, n_stress: int = 0, shard=(0, 1)) -> None:
    """Render the training and evaluation sets into ``cache`` (existing files are kept);
    then ``n_rare`` scenes of :func:`rare_scene` (stems ``rD-SEED``, seeds
    :data:`RARE_SEED` + i) into the training set, and ``n_stress`` of :func:`stress_scene`
    (stems ``sD-SEED``, seeds :data:`STRESS_SEED` + i). ``shard`` (k, n) renders every n-th
    job from the k-th: n processes with k = 0 … n-1 share the work (the same files)."""
    from baufix_kb.photo import random_scene
    rare = [("train", "r" + PRESET_CYCLE[i % len(PRESET_CYCLE)], RARE_SEED + i, None)
            for i in range(n_rare)]
    stress = [("train", "s" + PRESET_CYCLE[i % len(PRESET_CYCLE)], STRESS_SEED + i, None)
              for i in range(n_stress)]
    jobs = _job_list(n_train, n_test, n_table) + rare + stress
    for split, d, seed, table in jobs[shard[0]::shard[1]]:
        out = os.path.join(cache, split)
        os.makedirs(out, exist_ok=True)
        stem = os.path.join(out, f"{d}-{seed}")
        if os.path.exists(stem + ".json"):
            continue
        t = table or _table_for(d[-1], seed)
        t0 = time.time()
        try:
            if d.startswith("r"):
                image, mask, truth = rare_scene(seed, d[-1], t, samples)
            elif d.startswith("s"):
                image, mask, truth = stress_scene(seed, d[-1], t, samples)
            else:
                image, mask, truth = random_scene(seed, d, size=INPUT_SIZE, samples=samples, table=t)
        except Exception as exc:                       # a scene that cannot be built: skip
            print(f"{split} {d}-{seed}: skipped ({exc})", flush=True)
            continue
        cv2.imwrite(stem + ".png", image)
        cv2.imwrite(stem + "-mask.png", mask)
        meta = {"table": truth["table"], "parts": [{"id": p["id"], "label": p["label"],
                                                   "color": p["color"]} for p in truth["parts"]]}
        with open(stem + ".json.tmp", "w") as f:
            json.dump(meta, f)
        os.replace(stem + ".json.tmp", stem + ".json")
        print(f"{split} {d}-{seed} {t} {time.time() - t0:.1f}s", flush=True)


FLAT_SEED = 600000
FLAT_DIFFICULTIES = ("easy", "medium", "hard", "very-hard")


def render_flat(cache: str, n: int) -> None:
    """Flat renders (:func:`baufix_kb.vision.render_scene`, 640×480 scaled to the network's
    input size) with instance masks rasterised from the truth outlines: they teach the
    network's domain head what a flat drawing looks like."""
    import random as _random
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene
    out = os.path.join(cache, "flat")
    os.makedirs(out, exist_ok=True)
    for i in range(n):
        d = FLAT_DIFFICULTIES[i % len(FLAT_DIFFICULTIES)]
        seed = FLAT_SEED + i
        stem = os.path.join(out, f"{d}-{seed}")
        if os.path.exists(stem + ".json"):
            continue
        plans = [random_planar_plan(int(1 + (i * 7 + k) % 6), _random.Random(seed * 10 + k))
                 for k in range(1 + i % 2)]
        image, truth = render_scene(plans, seed=seed, difficulty=d)
        h, w = image.shape[:2]
        mask = np.zeros((h, w), np.uint8)
        for p in sorted(truth["parts"], key=lambda p: p.get("z", 0)):
            if len(p["polygon"]) >= 3 and p["id"] < 256:
                cv2.fillPoly(mask, [np.asarray(p["polygon"], np.int32)], int(p["id"]))
        image = cv2.resize(image, INPUT_SIZE, interpolation=cv2.INTER_AREA)
        mask = cv2.resize(mask, INPUT_SIZE, interpolation=cv2.INTER_NEAREST)
        cv2.imwrite(stem + ".png", image)
        cv2.imwrite(stem + "-mask.png", mask)
        with open(stem + ".json", "w") as f:
            json.dump({"table": None, "parts": [{"id": p["id"], "label": p["label"],
                                                 "color": p["color"]} for p in truth["parts"]]}, f)


def load_split(cache: str, split: str):
    """[(stem, image, instance mask, parts meta)] of a cached split, sorted by name."""
    out = []
    for js in sorted(glob.glob(os.path.join(cache, split, "*.json"))):
        stem = js[:-5]
        image = cv2.imread(stem + ".png", cv2.IMREAD_COLOR)
        mask = cv2.imread(stem + "-mask.png", cv2.IMREAD_GRAYSCALE)
        with open(js) as f:
            meta = json.load(f)
        out.append((os.path.basename(stem), image, mask, meta["parts"]))
    return out



# ------------------------------------------------------------------ network
def build_net(width: int = 16, arch: str = "unet", instances: bool = False):
    """A small U-Net working at a quarter of the input resolution: a 5×5 stride-2 stem,
    three more downsamplings (to 1/16), dilated convolutions at the bottom, skip
    connections; a 1×1 head with len(CLASSES) + len(COLOURS) + 2 logits per pixel of the
    half-resolution grid (the last two: photograph or flat drawing); with ``instances``
    :data:`INSTANCE_CHANNELS` more (centre heat map, offsets: :func:`instance_targets`).
    Input: BGR 0…255 (N, 3, H, W), H and W multiples of 16."""
    import torch
    from torch import nn

    def cbr(i, o, s=1, d=1, k=3):
        return nn.Sequential(nn.Conv2d(i, o, k, s, padding=d * (k // 2), dilation=d, bias=False),
                             nn.BatchNorm2d(o), nn.ReLU(inplace=True))
    w = width
    # ``unet2``: two convolutions per stage on both sides (also at half resolution, where
    # small bolt heads still have a few pixels) and one more dilated convolution at the
    # bottom (dilation 8: the whole cube a bolt head sits in); same outputs. (Each branch
    # builds only its own layers, so a seed gives each architecture the same weights as ever.)
    deep = arch == "unet2"

    class Net(nn.Module):
        def __init__(self):
            super().__init__()
            self.e1 = nn.Sequential(cbr(3, w, 2, k=5), cbr(w, w)) if deep else cbr(3, w, 2, k=5)
            self.e2 = nn.Sequential(cbr(w, 2 * w, 2), cbr(2 * w, 2 * w))
            self.e3 = nn.Sequential(cbr(2 * w, 3 * w, 2), cbr(3 * w, 3 * w))
            self.e4 = nn.Sequential(cbr(3 * w, 4 * w, 2), cbr(4 * w, 4 * w, d=2), cbr(4 * w, 4 * w, d=4),
                                    *([cbr(4 * w, 4 * w, d=8)] if deep else []))
            self.d3 = nn.Sequential(cbr(7 * w, 3 * w), cbr(3 * w, 3 * w)) if deep else cbr(7 * w, 3 * w)
            self.d2 = nn.Sequential(cbr(5 * w, 2 * w), cbr(2 * w, 2 * w)) if deep else cbr(5 * w, 2 * w)
            self.d1 = nn.Sequential(cbr(3 * w, w), cbr(w, w)) if deep else cbr(3 * w, w)
            self.head = nn.Conv2d(w, len(CLASSES) + len(COLOURS) + 2
                                  + (INSTANCE_CHANNELS if instances else 0), 1)
            self.up = nn.Upsample(scale_factor=2, mode="nearest")

        def forward(self, x):
            x = x * (1.0 / 255.0) - 0.5
            a = self.e1(x)
            b = self.e2(a)
            c = self.e3(b)
            d = self.e4(c)
            c = self.d3(torch.cat([self.up(d), c], 1))
            b = self.d2(torch.cat([self.up(c), b], 1))
            a = self.d1(torch.cat([self.up(b), a], 1))
            return self.head(a)
    return Net()


def export_onnx(net, out: str) -> None:
    import torch
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    dummy = torch.zeros(1, 3, INPUT_SIZE[1], INPUT_SIZE[0])
    torch.onnx.export(net, dummy, out, input_names=["image"], output_names=["logits"],
                      opset_version=13, dynamo=False,
                      dynamic_axes={"image": {2: "h", 3: "w"}, "logits": {2: "h", 3: "w"}})


def _out_channels(model) -> int:
    """The channel count of an ONNX model's output (by shape inference)."""
    import onnx
    dims = onnx.shape_inference.infer_shapes(model).graph.output[0].type.tensor_type.shape.dim
    return int(dims[1].dim_value)


def merge_models(paths: list, out: str, domain: str | None = None, half: bool = True,
                 weights: list | None = None) -> None:
    """One ONNX model whose logits are the mean of the logits of the models at ``paths``
    (nets trained apart: an ensemble in one file, one forward pass through ``cv2.dnn``),
    weighted by ``weights`` if given (e.g. 3, 1: an ensemble of three and one more net);
    with ``domain``, the domain logits (photograph / flat drawing) are those
    of the model at that path instead (``"first"``: of the first model). The instance head
    of the first model that has one (:func:`build_net`) follows the mean logits. With
    ``half`` the weights are stored as float16 (half the file; probabilities change by < 1e-3)."""
    import onnx
    from onnx import helper
    first = domain == "first"
    if first:
        domain = None
    models = [onnx.load(p) for p in paths + ([domain] if domain else [])]
    nb = len(CLASSES) + len(COLOURS) + 2
    nodes, inits, outs = [], [], []
    instance = None
    for i, m in enumerate(models):
        g = m.graph
        src_in, src_out = g.input[0].name, g.output[0].name
        ren = {x.name: f"m{i}_{x.name}" for x in g.initializer}
        for n in g.node:
            for o in n.output:
                ren[o] = f"m{i}_{o}"
        ren[src_in] = "image"
        for x in g.initializer:
            y = onnx.TensorProto()
            y.CopyFrom(x)
            y.name = ren[x.name]
            inits.append(y)
        for n in g.node:
            k = onnx.NodeProto()
            k.CopyFrom(n)
            k.name = f"m{i}_{n.name}"
            k.input[:] = [ren.get(v, v) if v else v for v in n.input]
            k.output[:] = [ren[v] for v in n.output]
            nodes.append(k)
        o = ren[src_out]
        if _out_channels(m) > nb:   # the instance head: kept apart from the mean
            if not any(x.name == "ens_i0" for x in inits):
                for name, v in (("ens_i0", [0]), ("ens_inb", [nb]), ("ens_iend", [1 << 30]), ("ens_iaxis", [1])):
                    inits.append(onnx.numpy_helper.from_array(np.array(v, np.int64), name))
            nodes.append(helper.make_node("Slice", [o, "ens_i0", "ens_inb", "ens_iaxis"], [f"m{i}_base"]))
            if instance is None and i < len(paths):
                instance = f"m{i}_instance"
                nodes.append(helper.make_node("Slice", [o, "ens_inb", "ens_iend", "ens_iaxis"], [instance]))
            o = f"m{i}_base"
        outs.append(o)
    dom = outs.pop() if domain else (outs[0] if first else None)
    wts = np.asarray(weights if weights else [1.0] * len(outs), np.float64)
    if len(wts) != len(outs):
        raise SystemExit(f"{len(outs)} models but {len(wts)} weights")
    wts = wts / wts.sum()
    if np.allclose(wts, wts[0]):
        inits.append(onnx.numpy_helper.from_array(np.array(1.0 / len(outs), np.float32), "ens_scale"))
    else:                       # each model's logits scaled by its weight, then summed
        for j, (o, wj) in enumerate(zip(list(outs), wts)):
            inits.append(onnx.numpy_helper.from_array(np.array(wj, np.float32), f"ens_w{j}"))
            nodes.append(helper.make_node("Mul", [o, f"ens_w{j}"], [f"ens_weighted{j}"]))
            outs[j] = f"ens_weighted{j}"
        inits.append(onnx.numpy_helper.from_array(np.array(1.0, np.float32), "ens_scale"))
    acc = outs[0]
    for j, o in enumerate(outs[1:]):
        nodes.append(helper.make_node("Add", [acc, o], [f"ens_sum{j}"]))
        acc = f"ens_sum{j}"
    base = "ens_base" if instance else "logits"
    nodes.append(helper.make_node("Mul", [acc, "ens_scale"], ["ens_mean" if dom else base]))
    if dom:
        nk = len(CLASSES) + len(COLOURS)
        for name, v in (("ens_k0", [0]), ("ens_k1", [nk]), ("ens_k2", [nk + 2]), ("ens_axis", [1])):
            inits.append(onnx.numpy_helper.from_array(np.array(v, np.int64), name))
        nodes.append(helper.make_node("Slice", ["ens_mean", "ens_k0", "ens_k1", "ens_axis"], ["ens_parts"]))
        nodes.append(helper.make_node("Slice", [dom, "ens_k1", "ens_k2", "ens_axis"], ["ens_domain"]))
        nodes.append(helper.make_node("Concat", ["ens_parts", "ens_domain"], [base], axis=1))
    if instance:
        nodes.append(helper.make_node("Concat", [base, instance], ["logits"], axis=1))
    g0 = models[0].graph
    graph = helper.make_graph(nodes, "photoseg_ensemble", [g0.input[0]], [g0.output[0]], inits)
    graph.input[0].name = "image"
    graph.output[0].name = "logits"
    if half:                    # weights stored as float16, cast to float32 when loaded
        inits, casts = [], []
        for x in graph.initializer:
            a = onnx.numpy_helper.to_array(x)
            if a.dtype == np.float32 and a.size > 16:
                inits.append(onnx.numpy_helper.from_array(a.astype(np.float16), x.name + "_f16"))
                casts.append(helper.make_node("Cast", [x.name + "_f16"], [x.name],
                                              to=onnx.TensorProto.FLOAT))
            else:
                inits.append(x)
        del graph.initializer[:]
        graph.initializer.extend(inits)
        body = list(graph.node)
        del graph.node[:]
        graph.node.extend(casts + body)
    model = helper.make_model(graph, opset_imports=models[0].opset_import)
    model.ir_version = models[0].ir_version
    onnx.checker.check_model(model)
    onnx.save(model, out)


# ------------------------------------------------------------------ train
CROP = (192, 160)          # training crops (input pixels; multiples of 16)
WIDTH = 24                 # channels of the net's first stage (build_net)
BOLT_BOOST = 2.0           # bolt heads look like cube faces: their pixels weigh more
FLAT_SHARE = 0.25          # share of flat drawings in a batch (40 % of them synthetic)
DOMAIN_WEIGHT = 1.0        # weight of the domain head's loss
ARCH = "unet"              # build_net's architecture (the packaged model's; "unet2" measured worse)


RAMP = 0.3                 # probability of an illumination ramp in an augmented crop
TABLE_JITTER = 0.5         # probability of a recoloured (and re-textured) table in a crop
HEAT_WEIGHT = 100.0        # the centre heat map's squared error against the offsets' L1


def recolour_table(rng, img: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``img`` (float32 H×W×3) with the table (``mask == 0``) multiplied by a random tint
    and, half the time, a smooth random texture: the shading and the parts' shadows stay,
    the table's colour is any colour (held-out tables must not look like parts to the net).
    The factor fades over a pixel at the parts' outlines (anti-aliased edges).

    >>> rng = np.random.default_rng(0)
    >>> img = np.full((8, 8, 3), 100, np.float32); m = np.zeros((8, 8), np.uint8); m[:, 3:] = 1
    >>> out = recolour_table(rng, img, m)
    >>> bool(np.allclose(out[:, 7:], 100)), bool(np.abs(out[:, :1] - 100).max() > 1)
    (True, True)
    """
    h, w = mask.shape
    tint = rng.uniform(0.4, 1.5) * np.exp(rng.normal(0.0, 0.3, 3))
    fac = np.ones((h, w, 3), np.float32) * tint[None, None, :].astype(np.float32)
    if rng.random() < 0.5:
        cell = int(rng.integers(3, 24))
        n = rng.normal(0.0, 1.0, (h // cell + 2, w // cell + 2)).astype(np.float32)
        n = cv2.resize(n, (w, h), interpolation=cv2.INTER_CUBIC)
        fac *= np.clip(1.0 + rng.uniform(0.05, 0.3) * n, 0.3, 2.0)[..., None]
    wt = cv2.GaussianBlur((mask == 0).astype(np.float32), (0, 0), 0.7)[..., None]
    return img * (1.0 + wt * (fac - 1.0))


def _augment(rng, image, mask, ramp: float = RAMP, table_jitter: float = TABLE_JITTER):
    """A random crop of a randomly scaled, flipped image (and its instance mask), with
    brightness, contrast, white-balance, saturation and gamma jitter, a recoloured table
    (:func:`recolour_table`), blur and noise: the network must not key on the renderer's
    exact colours, tables, sizes or sharpness."""
    if rng.random() < 0.5:
        image, mask = image[:, ::-1], mask[:, ::-1]
    if rng.random() < 0.3:
        image, mask = image[::-1], mask[::-1]
    h, w = mask.shape
    s = float(rng.uniform(0.75, 1.35))
    nw, nh = max(CROP[0], int(round(w * s))), max(CROP[1], int(round(h * s)))
    image = cv2.resize(np.ascontiguousarray(image), (nw, nh), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
    mask = cv2.resize(np.ascontiguousarray(mask), (nw, nh), interpolation=cv2.INTER_NEAREST)
    y = 2 * int(rng.integers(0, (nh - CROP[1]) // 2 + 1))
    x = 2 * int(rng.integers(0, (nw - CROP[0]) // 2 + 1))
    image, mask = image[y:y + CROP[1], x:x + CROP[0]], mask[y:y + CROP[1], x:x + CROP[0]]
    img = image.astype(np.float32)
    if table_jitter > 0 and rng.random() < table_jitter and mask.any():
        img = recolour_table(rng, img, mask)
    gain = rng.uniform(0.7, 1.3) * rng.uniform(0.9, 1.1, 3)
    img = img * gain[None, None, :]
    if rng.random() < 0.5:                  # saturation
        grey = img.mean(axis=2, keepdims=True)
        img = grey + rng.uniform(0.75, 1.25) * (img - grey)
    if ramp > 0 and rng.random() < ramp:   # an illumination ramp in a random direction
        hh, ww = img.shape[:2]
        a = rng.uniform(0, 2 * np.pi)
        yy, xx = np.mgrid[0:hh, 0:ww].astype(np.float32)
        t = ((xx / ww - 0.5) * np.cos(a) + (yy / hh - 0.5) * np.sin(a)) * 2
        img = img * (1 + rng.uniform(0.1, 0.4) * t)[..., None]
    gamma = rng.uniform(0.8, 1.2)
    img = 255.0 * np.clip(img / 255.0, 0, 1) ** gamma
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.4, 1.0))
    img = img + rng.normal(0, rng.uniform(0, 4), img.shape)
    return np.clip(img, 0, 255).astype(np.uint8), np.ascontiguousarray(mask)


def synthetic_drawing(rng, size=INPUT_SIZE):
    """A flat drawing of another kind: the flat renderer's background colour (jittered,
    maybe a gradient and noise) with a few rectangles, discs and bars in the kit's display
    colours (``parts.PALETTE``), some with dark rims -- what hand-made test images look
    like. For the domain head only (no part targets)."""
    from baufix_kb.vision.parts import PALETTE
    w, h = size
    bg = np.array((122, 110, 98), np.float32) * rng.uniform(0.8, 1.2) + rng.uniform(-8, 8, 3)
    img = np.empty((h, w, 3), np.float32)
    img[:] = bg
    if rng.random() < 0.5:
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        g = 1 + rng.uniform(-0.2, 0.2) * (xx / w - 0.5) + rng.uniform(-0.2, 0.2) * (yy / h - 0.5)
        img *= g[..., None]
    cols = list(PALETTE.values())
    for _ in range(int(rng.integers(0, 7))):
        c = tuple(float(v) for v in np.array(cols[int(rng.integers(len(cols)))]) * rng.uniform(0.85, 1.1))
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        a, b = int(rng.integers(4, w // 3)), int(rng.integers(4, h // 3))
        kind = rng.integers(3)
        if rng.random() < 0.4:
            dark = (10.0, 10.0, 45.0) if rng.random() < 0.5 else (40.0, 40.0, 40.0)
            if kind == 1:
                cv2.circle(img, (x, y), min(a, b) // 2 + 2, dark, -1)
            else:
                cv2.rectangle(img, (x - 2, y - 2), (x + a + 2, y + b + 2), dark, -1)
        if kind == 0:
            cv2.rectangle(img, (x, y), (x + a, y + b), c, -1)
        elif kind == 1:
            cv2.circle(img, (x, y), min(a, b) // 2, c, -1)
        else:
            cv2.line(img, (x, y), (x + a, y + b), c, int(rng.integers(3, 14)))
    if rng.random() < 0.5:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.3, 1.2))
    if rng.random() < 0.6:
        img += rng.normal(0, rng.uniform(0.5, 8), img.shape).astype(np.float32)
    return np.clip(img, 0, 255).astype(np.uint8), np.zeros((h, w), np.uint8)


def targets_at_output(mask, parts):
    """Targets on the network's output grid (half the input resolution)."""
    small = np.ascontiguousarray(mask[::2, ::2])
    return label_targets(small, parts)


def _instance_loss(out, heat, off, fg):
    """The instance head's loss: mean squared error of the centre heat map over all pixels
    (weighted :data:`HEAT_WEIGHT`, as in Panoptic-DeepLab) plus the L1 error of the offsets
    over part pixels (a flat drawing's target: no centres, no part pixels)."""
    import torch
    lh = torch.mean((out[:, 0] - heat) ** 2)
    w = fg.float()[:, None]
    lo = (torch.abs(out[:, 1:3] - off) * w).sum() / torch.clamp(w.sum() * 2, min=1.0)
    return HEAT_WEIGHT * lh + lo


def train(cache: str, out: str, steps: int, n_images: int | None = None, seed: int = 0,
          n_rare: int | None = None, n_stress: int | None = 0,
          threads: int = 1, batch: int = 8, bolt_boost: float = BOLT_BOOST,
          ramp: float = RAMP, flat_share: float = FLAT_SHARE,
          domain_weight: float = DOMAIN_WEIGHT, width: int = WIDTH,
          table_jitter: float = TABLE_JITTER, lr0: float = 4e-3, arch: str = ARCH,
          instance_weight: float = 0.0) -> dict:
    """Fit the network for ``steps`` steps of ``batch`` crops on the first ``n_images``
    training renders, the first ``n_rare`` rare-part scenes and the first ``n_stress`` stress
    scenes (by seed; None: all), export it to ONNX at ``out``; deterministic for the same
    cache, arguments and thread count. With ``instance_weight`` the net also has the instance
    head (:func:`instance_targets`; its loss weighted by that, flat drawings left out)."""
    import torch
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    rng = np.random.default_rng(seed)
    data = load_split(cache, "train")
    data.sort(key=lambda d: int(d[0].split("-")[1]))
    rare = [d for d in data if d[0].startswith("r")]
    stress = [d for d in data if d[0].startswith("s")]
    data = [d for d in data if not d[0].startswith(("r", "s"))]
    if n_images:
        data = data[:n_images]
    data += rare[:n_rare] if n_rare is not None else rare
    data += stress[:n_stress] if n_stress is not None else stress
    if not data:
        raise SystemExit(f"no training renders in {cache}/train: run the render stage first")
    flat = load_split(cache, "flat")
    counts = np.zeros(len(CLASSES))
    for _, _, mask, parts in data:
        cls, _ = targets_at_output(mask, parts)
        counts += np.bincount(cls.ravel(), minlength=256)[:len(CLASSES)]
    # class weights: inverse square root of frequency (the table dominates)
    wts = 1.0 / np.sqrt(np.maximum(counts / counts.sum(), 1e-4))
    wts[CLASSES.index("BOLT")] *= bolt_boost
    wts = wts / wts.mean()
    net = build_net(width, arch, instances=instance_weight > 0)
    opt = torch.optim.AdamW(net.parameters(), lr=lr0, weight_decay=1e-4)
    lossf = torch.nn.CrossEntropyLoss(weight=torch.tensor(wts, dtype=torch.float32), ignore_index=255)
    lossc = torch.nn.CrossEntropyLoss(ignore_index=255)
    lossd = torch.nn.CrossEntropyLoss()
    t0 = time.time()
    hist, ihist = [], []
    for step in range(1, steps + 1):
        frac = step / steps
        for g in opt.param_groups:
            g["lr"] = lr0 * min(1.0, step / 30) * 0.5 * (1 + np.cos(np.pi * frac)) + 2e-5
        xs, ys, cs, ds, ins = [], [], [], [], []
        for k in range(batch):
            is_flat = bool(flat) and k < round(flat_share * batch)
            src = flat if is_flat else data
            _, image, mask, parts = src[int(rng.integers(0, len(src)))]
            if is_flat and rng.random() < 0.4:
                image, mask = synthetic_drawing(rng)
                parts = []
            im, m = _augment(rng, image, mask, ramp, 0.0 if is_flat else table_jitter)
            cl, co = targets_at_output(m, parts)
            if is_flat:                 # flat drawings teach the domain head only
                cl[:] = 255
                co[:] = 255
            xs.append(im)
            ys.append(cl)
            cs.append(co)
            ds.append(np.full(cl.shape, int(is_flat), np.int64))
            if instance_weight > 0:
                heat, off, fg = instance_targets(np.ascontiguousarray(m[::2, ::2]))
                if is_flat:
                    heat[:] = 0
                    fg[:] = False
                ins.append((heat, off, fg))
        x = torch.from_numpy(np.stack(xs)).permute(0, 3, 1, 2).float()
        y = torch.from_numpy(np.stack(ys).astype(np.int64))
        c = torch.from_numpy(np.stack(cs).astype(np.int64))
        dom = torch.from_numpy(np.stack(ds))
        net.train()
        logits = net(x)
        nk, nc = len(CLASSES), len(COLOURS)
        loss = lossf(logits[:, :nk], y) + 0.5 * lossc(logits[:, nk:nk + nc], c) \
            + domain_weight * lossd(logits[:, nk + nc:nk + nc + 2], dom)
        if instance_weight > 0:
            heat, off, fg = (torch.from_numpy(np.stack(v)) for v in zip(*ins))
            li = _instance_loss(logits[:, nk + nc + 2:], heat, off, fg)
            ihist.append(float(li))
            loss = loss + instance_weight * li
        opt.zero_grad()
        loss.backward()
        opt.step()
        hist.append(float(loss))
        if step % 25 == 0:
            inst = f" instance {np.mean(ihist[-25:]):.4f}" if ihist else ""
            print(f"step {step} loss {np.mean(hist[-25:]):.4f}{inst} {time.time() - t0:.0f}s", flush=True)
    net.eval()
    export_onnx(net, out)
    info = {"steps": steps, "batch": batch, "width": width, "arch": arch, "threads": threads,
            "instance_weight": instance_weight, "seconds": round(time.time() - t0, 1),
            "images": len(data), "loss": round(float(np.mean(hist[-50:])), 4),
            "bytes": os.path.getsize(out)}
    print(json.dumps(info), flush=True)
    return info


# ------------------------------------------------------------------ eval
def part_scores(regions: dict, mask: np.ndarray, parts: list, min_px: int = 30):
    """Per truth part (label, labelled?): a part is labelled when the region covering most
    of its mask pixels carries its label."""
    h, w = mask.shape
    lab = np.zeros((h, w), np.int32)
    by_id = {}
    for r in regions["regions"]:
        if r["label"] == "SHADOW" or len(r["polygon"]) < 3:
            continue
        by_id[r["id"]] = r
    # rasterise regions by their pixel masks when present, else polygons (small first wins)
    for r in sorted(by_id.values(), key=lambda r: -r["area"]):
        cv2.fillPoly(lab, [np.asarray(r["polygon"], np.int32)], int(r["id"]))
    out = []
    for p in parts:
        sel = mask == p["id"]
        if sel.sum() < min_px:
            continue
        ids, cnt = np.unique(lab[sel], return_counts=True)
        k = ids[np.argmax(cnt)]
        ok = bool(k != 0 and by_id[int(k)]["label"] == p["label"])
        out.append((p["label"], ok))
    return out


def pixel_scores(pred_cls: np.ndarray, mask: np.ndarray, parts: list):
    cls, _ = label_targets(mask, parts, edges=False)
    sel = cls < 255
    return pred_cls[sel], cls[sel]


def _report(name, part_list, pix_pred, pix_true):
    from collections import Counter
    tot, ok = Counter(), Counter()
    for lab, good in part_list:
        tot[lab] += 1
        ok[lab] += good
    n = sum(tot.values())
    line = {"set": name, "parts": n, "labelled": round(sum(ok.values()) / max(n, 1), 3),
            "per_class": {k: f"{ok[k]}/{tot[k]}" for k in sorted(tot)}}
    if pix_pred is not None and len(pix_true):
        pp, pt = np.concatenate(pix_pred), np.concatenate(pix_true)
        line["pixel_accuracy"] = round(float((pp == pt).mean()), 3)
        fg = pt > 0
        line["pixel_accuracy_parts"] = round(float((pp[fg] == pt[fg]).mean()), 3)
    print(json.dumps(line), flush=True)
    return line


def evaluate(cache: str, model: str, photos: str, n_flat: int = 12, parts: str | None = None) -> list:
    from baufix_kb.vision import partcrops, photoseg
    from baufix_kb.vision.segmenter import segment_image
    seg = photoseg.PhotoSegmenter(model, parts_path=partcrops.MODEL_PATH if parts is None
                                  else (None if parts == "none" else parts))
    photoseg._DEFAULT = seg            # segment_image's switch uses this model too
    lines = []
    times = []
    sets = [(s, load_split(cache, s)) for s in ("test", "table")]
    ref = []
    for js in sorted(glob.glob(os.path.join(photos, "truth", "*.json"))):
        stem = os.path.splitext(os.path.basename(js))[0]
        with open(js) as f:
            t = json.load(f)
        image = cv2.imread(os.path.join(photos, "images", stem + ".png"), cv2.IMREAD_COLOR)
        mask = cv2.imread(os.path.join(photos, "masks", stem + ".png"), cv2.IMREAD_GRAYSCALE)
        ref.append((stem, image, mask, t["parts"]))
    sets.append(("reference", ref))
    for name, data in sets:
        parts, pp, pt, p_flat = [], [], [], []
        for stem, image, mask, meta in data:
            t0, c0 = time.perf_counter(), time.process_time()
            regions, pred = seg.segment(image, True)
            times.append((image.shape[1], time.perf_counter() - t0, time.process_time() - c0))
            p_flat.append(seg.domain(image))    # what the switch decides by
            parts += part_scores(regions, mask, meta)
            a, b = pixel_scores(pred, mask, meta)
            pp.append(a)
            pt.append(b)
        lines.append(_report(name, parts, pp, pt))
        lines[-1]["max_p_flat"] = round(max(p_flat), 3) if p_flat else None
        print(json.dumps({"set": name, "max_p_flat": lines[-1]["max_p_flat"]}), flush=True)
    # flat renders through segment_image (the switch must send them to the colour segmenter)
    from baufix_kb.planar import random_planar_plan
    from baufix_kb.vision import render_scene, score
    import random as _random
    lab = n = 0
    flat_p = []
    for i in range(n_flat):
        diff = ("easy", "medium", "hard")[i % 3]
        plan = random_planar_plan(int(1 + i % 5), _random.Random(700000 + i))
        img, truth = render_scene([plan], seed=700000 + i, difficulty=diff)
        flat_p.append(seg.domain(img))
        s = score(segment_image(img), truth)
        lab += s["label_correct"]
        n += s["parts"]
    line = {"set": "flat", "parts": n, "labelled": round(lab / max(n, 1), 3),
            "min_p_flat": round(min(flat_p), 3) if flat_p else None}
    print(json.dumps(line), flush=True)
    lines.append(line)
    big = [(t, c) for w, t, c in times if w >= 600]
    if big:
        print(json.dumps({"median_ms_640x480": round(1000 * float(np.median([t for t, _ in big])), 1),
                          "median_cpu_ms_640x480": round(1000 * float(np.median([c for _, c in big])), 1)}))
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render")
    r.add_argument("--train", type=int, default=300)
    r.add_argument("--test", type=int, default=12)
    r.add_argument("--table", type=int, default=9)
    r.add_argument("--samples", type=int, default=8)
    r.add_argument("--flat", type=int, default=120)
    r.add_argument("--rare", type=int, default=0, help="extra scenes with loose rare parts")
    r.add_argument("--stress", type=int, default=0, help="extra scenes of the failure cases")
    r.add_argument("--shard", default="0/1", help="K/N: this process renders every N-th scene "
                   "from the K-th (run N processes, K = 0 … N-1)")
    t = sub.add_parser("train")
    t.add_argument("--steps", type=int, default=1500)
    t.add_argument("--images", type=int, default=None, help="use the first N training renders")
    t.add_argument("--rare-images", type=int, default=None, help="use the first N rare-part scenes")
    t.add_argument("--stress-images", type=int, default=0, help="use the first N stress scenes")
    t.add_argument("--out", default=DEFAULT_MODEL)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--bolt-boost", type=float, default=BOLT_BOOST)
    t.add_argument("--ramp", type=float, default=RAMP)
    t.add_argument("--flat-share", type=float, default=FLAT_SHARE)
    t.add_argument("--domain-weight", type=float, default=DOMAIN_WEIGHT)
    t.add_argument("--width", type=int, default=WIDTH)
    t.add_argument("--table-jitter", type=float, default=TABLE_JITTER)
    t.add_argument("--threads", type=int, default=1, help="torch threads (the same count "
                   "gives the same model)")
    t.add_argument("--batch", type=int, default=8)
    t.add_argument("--lr", type=float, default=4e-3)
    t.add_argument("--arch", default=ARCH, choices=("unet", "unet2"))
    t.add_argument("--instance-weight", type=float, default=0.0, help="train the instance "
                   "head too, its loss weighted by this (0: no instance head)")
    mg = sub.add_parser("merge")
    mg.add_argument("models", nargs="+")
    mg.add_argument("--out", default=DEFAULT_MODEL)
    mg.add_argument("--domain", default=None, help="the model whose domain head to use "
                    "('first': the first model's)")
    mg.add_argument("--weights", default=None, help="comma-separated weights of the models")
    mg.add_argument("--float32", action="store_true", help="store the weights as float32")
    e = sub.add_parser("eval")
    e.add_argument("--model", default=DEFAULT_MODEL)
    e.add_argument("--parts", default=None, help="crop classifier (tools/train_photoparts.py; "
                   "default the packaged one, 'none': pixels only)")
    e.add_argument("--photos", default=os.path.join(os.path.dirname(HERE), "..", "shared", "photos"))
    for p in (r, t, e, mg):
        p.add_argument("--cache", default=DEFAULT_CACHE)
    a = ap.parse_args(argv)
    if a.cmd == "render":
        k, n = (int(v) for v in a.shard.split("/"))
        if k == 0:
            render_flat(a.cache, a.flat)
        render(a.cache, a.train, a.test, a.table, a.samples, a.rare, a.stress, (k, n))
    elif a.cmd == "merge":
        merge_models(a.models, a.out, a.domain, half=not a.float32,
                     weights=[float(v) for v in a.weights.split(",")] if a.weights else None)
    elif a.cmd == "train":
        train(a.cache, a.out, a.steps, a.images, a.seed, n_rare=a.rare_images, n_stress=a.stress_images, threads=a.threads, batch=a.batch,
              bolt_boost=a.bolt_boost, ramp=a.ramp, flat_share=a.flat_share,
              domain_weight=a.domain_weight, width=a.width, table_jitter=a.table_jitter,
              lr0=a.lr, arch=a.arch, instance_weight=a.instance_weight)
    else:
        for path in (a.model, a.parts if a.parts not in (None, "none") else None):
            if path is not None and not os.path.isfile(path):
                print(f"{path}: no such model file", file=sys.stderr)
                sys.exit(2)
        evaluate(a.cache, a.model, os.path.abspath(a.photos), parts=a.parts)


if __name__ == "__main__":
    main()
