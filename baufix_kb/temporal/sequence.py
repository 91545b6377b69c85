"""Frames of a two-handed construction with ground truth (``ernest render-sequence``).

The construction (:mod:`.construction`) starts from loose parts on the table. After every
observable action a frame is drawn: a picked object is gone, a placed (sub-)assembly is
there. Objects that are not touched stay where they are (a fixed camera): every table
object -- each loose part, each sub-assembly, each finished assembly -- gets its pose once,
all of them apart from each other, and each frame draws the ones on the table then.

Difficulties: ``easy``, ``medium``, ``hard`` (the renderer's presets, distractor loose parts
included) and ``hidden`` / ``hidden-medium`` -- the case of Fig. 3.21: in the last frame a
small part of the finished assembly (a ring, chosen by the seed) is hidden by perspective
occlusion: the last frame draws the assembly without it, the parts around it closed up, as
a view where the bar in front hides it would show it. Assembly detection alone cannot find
it. (A rhomb-nut ends its bolt's chain: without it the bolt is not part of an assembly at
all, which the flat drawing cannot show; rhomb-nuts are not hidden.)

>>> from baufix_kb.plans import parse_plan
>>> seq = render_sequence([parse_plan("ASSEMBLY(HighestLevel) BOLT1 RING1 (BOLT1) CUBE1 (BOLT1) () () ()")],
...                       seed=3, size=(320, 240))
>>> len(seq.frames), [f["objects"] for f in seq.truth["frames"]][-1]
(5, ['A1'])
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from ernest.errors import UsageError

from ..vision import render as R
from ..vision.layout import layout_drawing
from ..vision.plan_adapter import spec_from_plan
from .construction import chain_ids, construction, poset_text
from .presets import DIFFICULTIES, RENDERERS

#: kinds that may be hidden in the last frame (Fig. 3.21)
SMALL_KINDS = ("RING",)
FORMAT = "ernest-baufix-sequence"


@dataclass
class Sequence:
    frames: list          # BGR images
    truth: dict           # docs/formats.md, sequence truth.json


def _frames_of(c) -> list:
    """Table contents after each observable action: [(objects on the table, step index)]."""
    table = list(c.initial)
    out = [(list(table), None)]
    for i, s in enumerate(c.steps):
        if s.action == "pick":
            table.remove(s.object)
        elif s.action == "place":
            table.append(s.object)
        else:
            continue
        out.append((list(table), i))
    return out


def _choose_hidden(c, rng, plans):
    """(final assembly id, part name) of a small part to hide, or None."""
    options = []
    for k, fid in enumerate(c.finals):
        for o in plans[k].objects():
            if o.kind in SMALL_KINDS:
                options.append((fid, o.name))
    if not options:
        return None
    return options[int(rng.integers(len(options)))]


def render_sequence(plans: list, seed: int = 0, difficulty: str = "easy", size=(640, 480),
                    renderer: str = "flat", loose=None, samples: int | None = None) -> Sequence:
    """Draw the construction of ``plans`` (parsed plans) frame by frame.

    Returns a :class:`Sequence`: the frames and the truth dict (frames with their objects
    and parts, the actions, the posets, the final plans and what is hidden).
    """
    if difficulty not in DIFFICULTIES:
        raise UsageError(f"unknown difficulty {difficulty!r}; one of {', '.join(DIFFICULTIES)}")
    if renderer not in RENDERERS:
        raise UsageError(f"unknown renderer {renderer!r}; one of {', '.join(RENDERERS)}")
    if not plans:
        raise UsageError("render-sequence: give at least one plan")
    preset, hide = DIFFICULTIES[difficulty]
    rng = np.random.default_rng(seed)
    c = construction(plans)
    hidden = _choose_hidden(c, rng, plans) if hide else None
    frames_of = _frames_of(c)
    if renderer == "photo":
        from .photoseq import render_photo_frames
        images, frame_truths = render_photo_frames(c, plans, frames_of, hidden, seed, preset,
                                                   size, samples)
    else:
        images, frame_truths = _render_flat(c, plans, frames_of, hidden, rng, seed, preset, size, loose)
    truth = _truth(c, plans, frames_of, frame_truths, hidden, seed, difficulty, renderer, size)
    return Sequence(images, truth)


def _colours(plans, rng):
    """{plan index: {part name: colour}}: one colour per part, wherever it lies."""
    colours = {}
    for k, plan in enumerate(plans):
        spec = spec_from_plan(plan)
        colours[k] = R._fill_colours(spec, rng)
    return colours


def _render_flat(c, plans, frames_of, hidden, rng, seed, preset, size, loose):
    w, h = int(size[0]), int(size[1])
    cfg = dict(R.DIFFICULTIES[preset])
    colours = _colours(plans, rng)
    final_layout = {}
    for k, plan in enumerate(plans):
        placed, _how = layout_drawing(spec_from_plan(plan))
        final_layout[k] = {p.name: p for p in placed}
    items = {}
    for oid, o in c.objects.items():
        if o.kind == "part":
            src = final_layout[o.assembly][o.parts[0]]
            pts = np.concatenate(src.shape.polygons)
            centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
            placed = [R.Placed(o.parts[0], src.kind, colours[o.assembly][o.parts[0]], src.shape,
                               -centre, np.array([0.0, 1.0]), holes=src.holes)]
        else:
            from baufix_kb.plans import parse_plan
            placed, _how = layout_drawing(spec_from_plan(parse_plan(o.plan)))
            for p in placed:
                p.colour = colours[o.assembly][p.name]
        items[oid] = R._Item(placed, None)
        items[oid].oid = oid
    # distractors: loose parts that are never touched
    if loose is None:
        lo_n, hi_n = cfg["loose"]
        n_loose = int(rng.integers(lo_n, hi_n + 1))
        loose_items = [None] * n_loose
    else:
        loose_items = list(R.parse_loose(loose)) if isinstance(loose, str) else [None] * int(loose)
    distractors = []
    for i, li in enumerate(loose_items):
        li = li or R._random_loose(rng)
        oid = f"L{i + 1}"
        items[oid] = R._Item([R._loose_placed(li, rng, i + 1)], None)
        items[oid].oid = oid
        distractors.append(oid)
    all_items = list(items.values())
    # the scale: the busiest frame covers the renderer's fill, every object gets its place
    busiest = max(frames_of, key=lambda f: len(f[0]))[0]
    s0 = R._scale([items[o] for o in busiest + distractors] + [items[f] for f in c.finals],
                  preset, w, h)
    cfg["overlap"] = 0.0
    s0 *= 0.85
    for _attempt in range(6):        # objects must not touch: smaller until they do not
        for it in all_items:
            it.t = np.zeros(2)
        R._place(all_items, s0, cfg, rng, w, h)
        if not _touching(all_items, w, h, max(2, int(round(cfg["gap"] * min(w, h) / 960.0)))):
            break
        s0 *= 0.9
    images, truths = [], []
    last = len(frames_of) - 1
    for fi, (table, _step) in enumerate(frames_of):
        show = []
        for oid in table + distractors:
            it = items[oid]
            if fi == last and hidden and oid == hidden[0]:
                it = _occluded(it, plans[int(oid[1:]) - 1], hidden[1])
                it.oid = oid
            show.append(it)
        for k, it in enumerate(show):
            it.assembly = k
        frng = np.random.default_rng([int(seed), 1])
        image, ids, full_masks, parts, clutter = R._paint(show, s0, cfg, frng, w, h)
        out, quality = R._finish(image, cfg, np.random.default_rng([int(seed), 2, fi]), w, h, -1)
        specs = [type("S", (), {"text": "", "chains": {}})() for _ in show]
        t = R._truth(parts, ids, full_masks, show, specs, w, h, seed, preset, s0, clutter, quality)
        for p, (it, _pl) in zip(t["parts"], parts):
            p["object"] = it.oid
            p["assembly"] = None
        t.pop("assemblies", None)
        images.append(out)
        truths.append(t)
    return images, truths


def _touching(items, w, h, gap) -> bool:
    """Whether any two items come closer than ``gap`` pixels (or leave the image)."""
    import cv2
    count = np.zeros((h, w), np.uint8)
    kernel = np.ones((2 * gap + 1,) * 2, np.uint8)
    for it in items:
        polys = [it.to_image(q) for p in it.placed for q in p.polygons()]
        pts = np.concatenate(polys)
        if pts.min() < 0 or pts[:, 0].max() >= w or pts[:, 1].max() >= h:
            return True
        m = np.zeros((h, w), np.uint8)
        for q in polys:
            cv2.fillPoly(m, [np.round(q).astype(np.int32)], 1)
        count += cv2.dilate(m, kernel)
    return bool((count > 1).any())


def without_part(plan, name):
    """``plan`` without the one-hole part ``name`` (a ring between a bolt and the next part)."""
    from dataclasses import replace
    from baufix_kb.plans import Assembly, Plan

    def drop(node):
        if not isinstance(node, Assembly):
            return node
        return replace(node, bolt=drop(node.bolt),
                       misc=tuple(drop(m) for m in node.misc if getattr(m, "name", None) != name),
                       nut=drop(node.nut))
    return Plan(drop(plan.root))


def _occluded(item, plan, name):
    """The item as it looks with part ``name`` hidden by perspective occlusion: drawn from
    the plan without it (the parts around it close up), in the same pose."""
    item = copy.copy(item)
    colours = {p.name: p.colour for p in item.placed}
    placed, _how = layout_drawing(spec_from_plan(without_part(plan, name)))
    for p in placed:
        p.colour = colours[p.name]
    item.placed = placed
    return item


def _truth(c, plans, frames_of, frame_truths, hidden, seed, difficulty, renderer, size):
    from baufix_kb.plans import format_plan
    frames = []
    step_frame = {}
    for fi, ((table, step), ft) in enumerate(zip(frames_of, frame_truths)):
        if step is not None:
            step_frame[step] = fi
        visible = sorted({p["object"] for p in ft["parts"]} - {None},
                         key=lambda o: (o.startswith("L"), o))
        frames.append({"index": fi, "file": f"frame_{fi:03d}.png",
                       "objects": sorted(table, key=str), "visible": visible,
                       "parts": ft["parts"], "scale": ft.get("scale"), "jpeg": ft.get("jpeg"),
                       "clutter": ft.get("clutter", [])})
    actions = []
    pending = None
    for i, s in enumerate(c.steps):
        a = {"action": s.action, "object": s.object, "hand": s.hand}
        if s.action == "connect":
            a["holding"] = s.holding
            a["after_frame"] = pending
        else:
            a["frame"] = step_frame[i]
            pending = step_frame[i]
        actions.append(a)
    objects = {}
    for oid, o in c.objects.items():
        e = {"kind": o.kind, "assembly": o.assembly + 1, "parts": o.parts}
        if o.kind == "part":
            e["label"] = o.label
        else:
            e["plan"] = o.plan
            e["poset"] = o.poset
            e["poset_text"] = poset_text(o.poset)
        objects[oid] = e
    return {
        "format": FORMAT, "version": 1,
        "image": {"width": int(size[0]), "height": int(size[1])},
        "seed": int(seed), "difficulty": difficulty, "renderer": renderer,
        "plans": [format_plan(p) for p in plans],
        "finals": c.finals,
        "hidden": None if not hidden else {"object": hidden[0], "part": hidden[1]},
        "objects": objects,
        "actions": actions,
        "frames": frames,
    }


def check_frames_match(truth: dict, frames: list, file=None) -> None:
    """A truth file must describe the frames it is given with: as many, of its size."""
    from ernest.errors import InputError
    if len(truth["frames"]) != len(frames):
        raise InputError(f"truth has {len(truth['frames'])} frames, {len(frames)} given", file)
    w, h = truth["image"]["width"], truth["image"]["height"]
    for f in frames:
        if f.shape[1] != w or f.shape[0] != h:
            raise InputError(f"truth is for {w}x{h} frames, a frame is {f.shape[1]}x{f.shape[0]}", file)


__all__ = ["render_sequence", "Sequence", "DIFFICULTIES", "RENDERERS", "chain_ids",
           "check_frames_match"]
