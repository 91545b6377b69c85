"""Synthetic baufix scenes with ground truth.

:func:`render_scene` lays out each plan (:mod:`.layout`; a plan that does not lie flat is
drawn from its 3-D layout seen from above, :func:`.layout.layout_drawing`), poses the
assemblies and a few loose parts at random in the image (rotation, scale, position), and
draws them with simple
shading, cast shadows, a textured background, an illumination gradient, blur, sensor noise
and optional JPEG compression. The truth dict records for every part its visible outline,
its full outline, its visible fraction and its feature points (``docs/formats.md``,
section *truth.json*). The difficulty presets raise the four factors of thesis 6.2:
number of parts and bolts, adjacency between clusters, occlusion and noise.

Everything is drawn from one ``numpy.random.Generator`` seeded with ``seed``: a seed
gives the same image and truth on every run.

Examples
--------
>>> from baufix_kb.vision.layout import AssemblySpec, PartSpec, ChainLink
>>> spec = AssemblySpec({"BOLT1": PartSpec("BOLT1", "BOLT", "red"),
...                      "CUBE1": PartSpec("CUBE1", "CUBE", "yellow")},
...                     {"BOLT1": [ChainLink("CUBE1", 0)]})
>>> image, truth = render_scene([spec], seed=1, size=(320, 240))
>>> image.shape, [p["label"] for p in truth["parts"]]
((240, 320, 3), ['BOLT', 'CUBE'])
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import cv2
import numpy as np

from ernest.errors import InputError, UsageError

from . import parts as P
from .layout import AssemblySpec, Placed, layout_drawing

DIFFICULTIES = {
    #            loose parts  clutter  gap px  overlap  noise  blur  gradient  jpeg
    "easy":      dict(loose=(0, 1), clutter=0, gap=28, overlap=0.0, noise=2.0, blur=0.6,
                      gradient=0.12, jpeg=None, cast=0.0),
    "medium":    dict(loose=(2, 4), clutter=1, gap=16, overlap=0.0, noise=4.0, blur=0.8,
                      gradient=0.2, jpeg=None, cast=0.03),
    "hard":      dict(loose=(4, 7), clutter=2, gap=1, overlap=0.12, noise=6.0, blur=1.0,
                      gradient=0.28, jpeg=85, cast=0.05),
    "very-hard": dict(loose=(7, 10), clutter=3, gap=0, overlap=0.3, noise=9.0, blur=1.3,
                      gradient=0.35, jpeg=65, cast=0.07),
}

BACKGROUND = (122, 110, 98)          # a cool grey table, BGR
SHADOW_DEPTH = 0.42                  # fraction of light a shadow takes away
RIM_DARKNESS = 0.22
LOOSE_WEIGHTS = {"BOLT": 0.34, "CUBE": 0.2, "BAR": 0.14, "RNUT": 0.1, "RING": 0.08,
                 "FELLY": 0.07, "SOCKET": 0.07}
MAX_SIDE = 4096


@dataclass
class LooseItem:
    kind: str
    colour: str | None = None
    holes: int | None = None
    shaft: float | None = None


_LOOSE_RE = re.compile(r"^(?:(\d+)\s*[x*]\s*)?([A-Za-z]+)((?::[A-Za-z0-9.]+)*)$")


def parse_loose(spec: str) -> list:
    """Parse a ``--loose`` spec: a number of random parts (``"5"``) or comma-separated items
    ``[N x]KIND[:colour][:holes|:length]``.

    >>> [(i.kind, i.colour, i.holes) for i in parse_loose("2xBOLT:blue, BAR:7, RNUT")]
    [('BOLT', 'blue', None), ('BOLT', 'blue', None), ('BAR', None, 7), ('RNUT', None, None)]
    """
    spec = spec.strip()
    if re.fullmatch(r"\d+", spec):
        return [None] * int(spec)
    out = []
    for raw in spec.split(","):
        item = raw.strip()
        m = _LOOSE_RE.match(item)
        if not m:
            raise UsageError(f"--loose: cannot read {item!r} (expected [Nx]KIND[:colour][:holes])")
        count = int(m.group(1) or 1)
        kind = m.group(2).upper()
        kind = {"RHOMBNUT": "RNUT"}.get(kind, kind)
        if kind not in P.KINDS:
            raise UsageError(f"--loose: unknown part kind {m.group(2)!r}; "
                             f"one of {', '.join(P.KINDS)}")
        li = LooseItem(kind)
        for attr in filter(None, m.group(3).split(":")):
            if attr.lower() in P.PALETTE:
                if attr.lower() not in P.KIND_COLOURS[kind]:
                    raise UsageError(f"--loose: there is no {attr.lower()} {kind} in the kit")
                li.colour = attr.lower()
            elif re.fullmatch(r"\d+(\.\d+)?", attr):
                if kind == "BAR":
                    if int(float(attr)) not in P.BAR_HOLES:
                        raise UsageError(f"--loose: bars have {', '.join(map(str, P.BAR_HOLES))} holes")
                    li.holes = int(float(attr))
                elif kind == "BOLT":
                    li.shaft = float(attr)
                else:
                    raise UsageError(f"--loose: {kind} takes no number")
            else:
                raise UsageError(f"--loose: unknown attribute {attr!r} of {kind}")
        out.extend(LooseItem(li.kind, li.colour, li.holes, li.shaft) for _ in range(count))
    return out


def _random_loose(rng) -> LooseItem:
    kinds = list(LOOSE_WEIGHTS)
    w = np.array([LOOSE_WEIGHTS[k] for k in kinds])
    return LooseItem(kinds[int(rng.choice(len(kinds), p=w / w.sum()))])


def _loose_placed(item: LooseItem, rng, index: int) -> Placed:
    colour = item.colour or P.KIND_COLOURS[item.kind][int(rng.integers(len(P.KIND_COLOURS[item.kind])))]
    holes = item.holes or (int(rng.choice(P.BAR_HOLES)) if item.kind == "BAR" else None)
    shaft = item.shaft or (float(rng.choice(P.BOLT_LENGTHS[1:])) if item.kind == "BOLT" else None)
    shape = P.make_shape(item.kind, holes=holes, shaft=shaft)
    # centre the part on its own bounding box
    pts = np.concatenate(shape.polygons)
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
    return Placed(f"{item.kind}-loose-{index}", item.kind, colour, shape, -centre,
                  np.array([0.0, 1.0]), holes=holes)


def _as_spec(plan, index):
    """Accept an AssemblySpec, a parsed Plan or plan text."""
    if isinstance(plan, AssemblySpec):
        return plan
    from .plan_adapter import spec_from_plan, spec_from_text
    if isinstance(plan, str):
        return spec_from_text(plan, file=f"plan {index + 1}")
    return spec_from_plan(plan)


def _fill_colours(spec: AssemblySpec, rng):
    colours = {}
    for name, p in spec.parts.items():
        if p.colour is None:
            opts = P.KIND_COLOURS[p.kind]
            colours[name] = opts[int(rng.integers(len(opts)))] if len(opts) > 1 else opts[0]
        else:
            colours[name] = p.colour
    return colours


def _rot(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


class _Item:
    """A rigid group of placed parts (an assembly or one loose part) and its pose."""

    def __init__(self, placed, assembly):
        self.placed = placed
        self.assembly = assembly
        self.R = np.eye(2)
        self.scale = 1.0
        self.t = np.zeros(2)

    def to_image(self, pts):
        return (np.asarray(pts, float) @ self.R.T) * self.scale + self.t

    def all_points(self):
        return np.concatenate([q for p in self.placed for q in p.polygons()])


def _mask_of(polys, shape_hw, bbox):
    """Binary crop mask of polygons (image px) within bbox (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = bbox
    m = np.zeros((y1 - y0, x1 - x0), np.uint8)
    for q in polys:   # one call per polygon: overlapping polygons must not cancel out
        cv2.fillPoly(m, [np.round((q - (x0, y0)) * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
    return m


def _bbox(pts, w, h, pad=2):
    lo = np.floor(pts.min(axis=0)).astype(int) - pad
    hi = np.ceil(pts.max(axis=0)).astype(int) + pad
    return (int(max(lo[0], 0)), int(max(lo[1], 0)), int(min(hi[0], w)), int(min(hi[1], h)))


def _background(rng, w, h):
    base = np.array(BACKGROUND, np.float32)
    coarse = rng.normal(0, 1, (9, 12)).astype(np.float32)
    low = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    grain = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 1.5)
    fibre = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), sigmaX=6, sigmaY=0.8)
    tex = 5.0 * low + 9.0 * grain + 6.0 * fibre
    img = base[None, None, :] + tex[:, :, None] * np.array([1.0, 0.95, 0.9], np.float32)
    return img


#: clutter colours: none of the kit's (dark things, and paper of foreign colours)
CLUTTER_COLOURS = ((45, 45, 48), (230, 230, 120), (200, 150, 255), (200, 200, 80), (60, 90, 60))


def _clutter(rng, w, h, scale):
    """A non-kit distractor: an irregular blob of a colour no baufix part has."""
    n = int(rng.integers(5, 9))
    c = np.array([rng.uniform(0.1, 0.9) * w, rng.uniform(0.1, 0.9) * h])
    r = rng.uniform(8, 18) * scale
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    rad = r * rng.uniform(0.4, 1.0, n)
    poly = c + np.stack([rad * np.cos(ang), rad * np.sin(ang) * rng.uniform(0.3, 1.0)], axis=1)
    col = CLUTTER_COLOURS[int(rng.integers(len(CLUTTER_COLOURS)))]
    return poly, tuple(float(v) * rng.uniform(0.9, 1.05) for v in col)


def render_scene(plans: list, seed: int, size=(640, 480), difficulty: str = "easy",
                 loose=None, jpeg: int | None = -1):
    """Draw one scene of the given assemblies plus loose parts.

    Parameters
    ----------
    plans : list
        Each a plan text, a parsed ``baufix_kb.plans.Plan`` or an
        :class:`~baufix_kb.vision.layout.AssemblySpec`; each is one assembly.
    seed : int
        Seed of the random generator; the same seed gives the same image and truth.
    size : (width, height)
    difficulty : {"easy", "medium", "hard", "very-hard"}
    loose : None, int, str or list of LooseItem
        Loose parts: ``None`` draws the number the difficulty prescribes, an int that many
        random ones, a string is parsed by :func:`parse_loose`.
    jpeg : int or None
        JPEG quality to compress with; ``-1`` (default) takes the difficulty's, ``None``
        none.

    Returns
    -------
    image : ndarray (H, W, 3) uint8, BGR
    truth : dict (``docs/formats.md``, *truth.json*)
    """
    if difficulty not in DIFFICULTIES:
        raise UsageError(f"unknown difficulty {difficulty!r}; one of {', '.join(DIFFICULTIES)}")
    w, h = int(size[0]), int(size[1])
    if not (32 <= w <= MAX_SIDE and 32 <= h <= MAX_SIDE):
        raise UsageError(f"image size {w}x{h} out of range (32..{MAX_SIDE} per side)")
    cfg = DIFFICULTIES[difficulty]
    rng = np.random.default_rng(seed)

    items, specs = _scene_items(plans, loose, cfg, rng)
    s0 = _scale(items, difficulty, w, h)
    _place(items, s0, cfg, rng, w, h)
    image, ids, full_masks, parts, clutter = _paint(items, s0, cfg, rng, w, h)
    out, quality = _finish(image, cfg, rng, w, h, jpeg)
    truth = _truth(parts, ids, full_masks, items, specs, w, h, seed, difficulty, s0, clutter,
                   quality)
    return out, truth




def _scene_items(plans, loose, cfg, rng):
    """The assemblies laid out (flat, or from 3-D) with their colours, and the loose parts."""
    items = []
    specs = []
    for k, plan in enumerate(plans):
        spec = _as_spec(plan, k)
        colours = _fill_colours(spec, rng)
        placed, how = layout_drawing(spec, file=getattr(plan, "file", None))
        for p in placed:
            p.colour = colours[p.name]
        items.append(_Item(placed, k))
        items[-1].how = how
        specs.append(spec)
    if loose is None:
        lo_n, hi_n = cfg["loose"]
        loose_items = [None] * int(rng.integers(lo_n, hi_n + 1))
    elif isinstance(loose, int):
        loose_items = [None] * loose
    elif isinstance(loose, str):
        loose_items = parse_loose(loose)
    else:
        loose_items = list(loose)
    for i, li in enumerate(loose_items):
        li = li or _random_loose(rng)
        items.append(_Item([_loose_placed(li, rng, i + 1)], None))
    if not items:
        raise UsageError("nothing to draw: give a plan or --loose parts")
    return items, specs



def _scale(items, difficulty, w, h) -> float:
    """Pixels per mm: all items together cover a fraction of the image, the largest fits."""
    extents = []
    areas = 0.0
    for it in items:
        pts = it.all_points()
        ext = pts.max(axis=0) - pts.min(axis=0)
        extents.append(float(np.hypot(*ext)))
        areas += float(ext[0] * ext[1])
    fill = {"easy": 0.22, "medium": 0.26, "hard": 0.32, "very-hard": 0.38}[difficulty]
    s0 = min(np.sqrt(fill * w * h / max(areas, 1.0)), 0.85 * min(w, h) / max(extents),
             3.4 * min(w, h) / 480.0)
    s0 = max(s0, 0.9 * min(w, h) / 480.0)

    return s0


def _place(items, s0, cfg, rng, w, h) -> None:
    """Rotate, scale and move every item (largest first) where it overlaps the others at
    most as the difficulty allows."""
    extents = [float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0)))) for pts in (it.all_points() for it in items)]
    occupied = np.zeros((h, w), bool)
    order = sorted(range(len(items)), key=lambda i: -extents[i])
    gap = int(round(cfg["gap"] * min(w, h) / 480.0))
    for i in order:
        it = items[i]
        it.R = _rot(rng.uniform(0, 2 * np.pi))
        it.scale = s0 * rng.uniform(0.92, 1.08)
        pts = it.to_image(it.all_points())
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        best = None
        for attempt in range(160):
            margin = 6
            tx = rng.uniform(margin - lo[0], max(margin - lo[0] + 1, w - margin - hi[0]))
            ty = rng.uniform(margin - lo[1], max(margin - lo[1] + 1, h - margin - hi[1]))
            t = np.array([tx, ty])
            polys = [q + t for p in it.placed for q in (it.to_image(r) for r in p.polygons())]
            bb = _bbox(np.concatenate(polys), w, h, pad=gap + 1)
            if bb[2] <= bb[0] or bb[3] <= bb[1]:
                continue
            m = _mask_of(polys, (h, w), bb).astype(bool)
            if gap > 0:
                m = cv2.dilate(m.astype(np.uint8), np.ones((2 * gap + 1,) * 2, np.uint8)).astype(bool)
            inter = np.count_nonzero(m & occupied[bb[1]:bb[3], bb[0]:bb[2]])
            frac = inter / max(1, np.count_nonzero(m))
            if best is None or frac < best[0]:
                best = (frac, t)
            if frac <= cfg["overlap"] and (cfg["overlap"] == 0 or frac > 0 or rng.random() < 0.5):
                break
        it.t = it.t + best[1]
        polys = [it.to_image(q) for p in it.placed for q in p.polygons()]
        bb = _bbox(np.concatenate(polys), w, h)
        if bb[2] > bb[0] and bb[3] > bb[1]:
            occupied[bb[1]:bb[3], bb[0]:bb[2]] |= _mask_of(polys, (h, w), bb).astype(bool)



def _paint(items, s0, cfg, rng, w, h):
    """Background, clutter, cast shadows and the parts (shaded, with rims and insets) in a
    random order of items; returns the image, the part-id image, each part's full mask,
    the parts in drawing order and the clutter outlines."""
    # drawing order: items at random (so occlusion goes either way), parts within in order
    z_items = list(rng.permutation(len(items)))
    parts = []
    for zi in z_items:
        it = items[zi]
        for p in it.placed:
            parts.append((it, p))

    light = rng.uniform(0, 2 * np.pi)
    ldir = np.array([np.cos(light), np.sin(light)])
    image = _background(rng, w, h)
    ids = np.zeros((h, w), np.int32)
    full_masks = []
    shadow = np.zeros((h, w), np.float32)
    soff = ldir * rng.uniform(3.0, 6.0) * s0 / 2.5

    clutter = []
    for _ in range(cfg["clutter"]):
        poly, col = _clutter(rng, w, h, s0)
        bb = _bbox(poly, w, h)
        if bb[2] > bb[0] and bb[3] > bb[1]:
            m = _mask_of([poly], (h, w), bb).astype(bool)
            sub = image[bb[1]:bb[3], bb[0]:bb[2]]
            sub[m] = np.array(col, np.float32)
            clutter.append(poly)

    for k, (it, p) in enumerate(parts):
        polys = [it.to_image(q) for q in p.polygons()]
        bb = _bbox(np.concatenate(polys), w, h)
        if bb[2] <= bb[0] or bb[3] <= bb[1]:
            full_masks.append((bb, np.zeros((0, 0), bool)))
            continue
        m = _mask_of(polys, (h, w), bb).astype(bool)
        full_masks.append((bb, m))
        sb = _bbox(np.concatenate(polys) + soff, w, h)
        if sb[2] > sb[0] and sb[3] > sb[1]:
            sm = _mask_of([q + soff for q in polys], (h, w), sb).astype(bool)
            shadow[sb[1]:sb[3], sb[0]:sb[2]][sm] = 1.0
    shadow = cv2.GaussianBlur(shadow, (0, 0), max(1.0, 0.8 * s0))
    image *= (1.0 - SHADOW_DEPTH * shadow)[:, :, None]

    rim = max(2, int(round(0.75 * s0 + 0.8 * cfg["blur"] - 0.5)))
    kernel = np.ones((2 * rim + 1, 2 * rim + 1), np.uint8)
    for k, (it, p) in enumerate(parts):
        bb, m = full_masks[k]
        if m.size == 0 or not m.any():
            continue
        x0, y0, x1, y1 = bb
        col = np.array(P.PALETTE[p.colour], np.float32) * rng.uniform(0.95, 1.05, 3).astype(np.float32)
        yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        rad = max(x1 - x0, y1 - y0) / 2 + 1
        shade = 1.0 - 0.12 * ((xx - cx) * ldir[0] + (yy - cy) * ldir[1]) / rad
        tile = shade[:, :, None] * col[None, None, :]
        inner = cv2.erode(np.pad(m.astype(np.uint8), rim), kernel)[rim:-rim, rim:-rim].astype(bool)
        tile[m & ~inner] = col * RIM_DARKNESS
        insets = [it.to_image(q) for q in p.insets()]
        if insets:
            im = _mask_of(insets, (h, w), bb).astype(bool)
            tile[im & m] = col * 0.15 + 12.0
        sub = image[y0:y1, x0:x1]
        sub[m] = tile[m]
        ids[y0:y1, x0:x1][m] = k + 1

    return image, ids, full_masks, parts, clutter


def _finish(image, cfg, rng, w, h, jpeg):
    """Illumination gradient and vignette, colour cast, blur, sensor noise, JPEG."""
    # illumination gradient and vignette
    g = cfg["gradient"]
    ga = rng.uniform(0, 2 * np.pi)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    half = np.hypot(w, h) / 2
    u = ((xx - w / 2) * np.cos(ga) + (yy - h / 2) * np.sin(ga)) / half
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / half ** 2
    image *= (1.0 + g * u - 0.08 * r2)[:, :, None]
    if cfg["cast"]:       # the light's colour: a white-balance error
        image *= np.clip(1.0 + rng.normal(0, cfg["cast"], 3), 0.8, 1.2).astype(np.float32)
    image = cv2.GaussianBlur(image, (0, 0), cfg["blur"])
    image += rng.normal(0, cfg["noise"], image.shape).astype(np.float32)
    out = np.clip(image, 0, 255).astype(np.uint8)
    quality = cfg["jpeg"] if jpeg == -1 else jpeg
    if quality:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)

    return out, quality


def _contour(mask, offset):
    cs, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not cs:
        return [], 0
    c = max(cs, key=cv2.contourArea)
    c = cv2.approxPolyDP(c, 0.8, True).reshape(-1, 2) + np.asarray(offset)
    return [[int(x), int(y)] for x, y in c], len(cs)


def _pt(a):
    return [round(float(a[0]), 2), round(float(a[1]), 2)]


def _own_areas(parts, full_masks, w, h):
    """Pixels of every part visible when its item (assembly or loose part) is drawn alone:
    what the part shows of itself in its assembly (its mates hide a bolt's shaft)."""
    own = [0] * len(parts)
    groups = {}
    for k, (it, _p) in enumerate(parts):
        groups.setdefault(id(it), []).append(k)
    for ks in groups.values():
        boxes = [full_masks[k][0] for k in ks if full_masks[k][1].size]
        if not boxes:
            continue
        x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
        x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
        buf = np.zeros((y1 - y0, x1 - x0), np.int32)
        for k in ks:
            bb, m = full_masks[k]
            if m.size:
                buf[bb[1] - y0:bb[3] - y0, bb[0] - x0:bb[2] - x0][m] = k + 1
        ids, counts = np.unique(buf, return_counts=True)
        for i, c in zip(ids, counts):
            if i:
                own[i - 1] = int(c)
    return own


def _truth(parts, ids, full_masks, items, specs, w, h, seed, difficulty, s0, clutter, quality):
    out_parts = []
    own = _own_areas(parts, full_masks, w, h)
    loose_count = 0
    for k, (it, p) in enumerate(parts):
        bb, m = full_masks[k]
        full_area = int(np.count_nonzero(m)) if m.size else 0
        if m.size:
            vis = (ids[bb[1]:bb[3], bb[0]:bb[2]] == k + 1)
            vis_area = int(np.count_nonzero(vis))
            poly, pieces = _contour(vis, (bb[0], bb[1])) if vis_area else ([], 0)
            full_poly, _ = _contour(m, (bb[0], bb[1]))
        else:
            vis_area, poly, pieces, full_poly = 0, [], 0, []
        feats = {}
        for name, v in p.features().items():
            if isinstance(v, list):
                feats[name] = [_pt(it.to_image([q])[0]) for q in v]
            else:
                feats[name] = _pt(it.to_image([v])[0])
        e2 = it.to_image([p.e2])[0] - it.to_image([[0, 0]])[0]
        e2 = e2 / np.linalg.norm(e2)
        if p.kind == "BOLT":
            feats["direction"] = _pt(e2)
        entry = {
            "id": k + 1,
            "name": p.name,
            "label": p.kind,
            "color": p.colour,
            "assembly": it.assembly,
            "polygon": poly,
            "full_polygon": full_poly,
            "visible_fraction": round(min(1.0, vis_area / own[k]), 4) if own[k] else 0.0,
            "visible_area": vis_area,
            "own_area": own[k],
            "full_area": full_area,
            "pieces": pieces,
            "z": k,
            "features": feats,
        }
        if p.kind == "BAR":
            entry["holes"] = p.holes
        if p.kind == "BOLT":
            entry["length_mm"] = float(p.shape.length - P.BOLT_HEAD_HEIGHT)
            entry["chain"] = list(p.chain)
        if it.assembly is None:
            loose_count += 1
        out_parts.append(entry)
    assemblies = []
    for it in items:
        if it.assembly is None:
            continue
        spec = specs[it.assembly]
        names = {p.name for p in it.placed}
        entry = {
            "index": it.assembly,
            "plan": spec.text,
            "parts": [e["id"] for e in out_parts if e["assembly"] == it.assembly and e["name"] in names],
            "chains": {b: [link.obj for link in ch] for b, ch in spec.chains.items()},
        }
        if getattr(it, "how", "plane") != "plane":
            entry["layout"] = it.how
        assemblies.append(entry)
    assemblies.sort(key=lambda a: a["index"])
    return {
        "format": "ernest-baufix-truth",
        "version": 1,
        "image": {"width": w, "height": h},
        "seed": int(seed),
        "difficulty": difficulty,
        "jpeg": quality,
        "scale": round(float(s0), 4),
        "parts": out_parts,
        "assemblies": assemblies,
        "clutter": [[_pt(q) for q in poly] for poly in clutter],
    }
