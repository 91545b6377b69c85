"""Colour segmentation of baufix images into labeled regions.

A pipeline of small functions (thesis 3.2, Fig. 3.9: elementary objects appear as
clusters of labeled regions that touch or nest):

1. :func:`normalize_illumination` fits a smooth (quadratic) illumination field to the
   dominant unsaturated background and divides it out;
2. :func:`classify_pixels` maps every pixel through a colour look-up table built from the
   kit's colours (nearest prototype in Lab) and marks dark rims, holes and valleys
   (morphological black top-hat) as separators;
3. :func:`components` finds the connected regions of each colour;
4. :func:`region_features` measures area, elongation, convexity, extent, Hu moments, holes
   and the principal axis;
5. :mod:`.classify` labels them; :func:`adjacency` links regions that touch or nearly
   touch (a small dilation) and :func:`clusters` groups them.

:func:`segment_colour` runs all of it and returns the ``regions.json`` dict
(``docs/formats.md``); :func:`baufix_kb.vision.segmenter.segment_image` chooses between it and
the learned classifier of :mod:`.photoseg`.

Examples
--------
>>> import numpy as np, cv2
>>> img = np.full((120, 160, 3), (122, 110, 98), np.uint8)
>>> _ = cv2.rectangle(img, (40, 40), (70, 70), (35, 215, 240), -1)
>>> r = segment_colour(img)
>>> [(x["color"], x["label"]) for x in r["regions"]]
[('yellow', 'CUBE')]
"""
from __future__ import annotations


import cv2
import networkx as nx
import numpy as np

from ..geometry import side_angle
from . import parts as P
from .classify import classify_region

DARK, BACKGROUND, SHADOW, OTHER = 0, 1, 2, 3
COLOUR_CLASSES = list(P.PALETTE)            # class 4 + i
CLASS_NAMES = ["dark", "background", "shadow", "other"] + COLOUR_CLASSES
#: the classes of colours that only small parts come in (RING: purple)
SMALL_KINDS = ("RING",)
SMALL_CLASSES = [4 + COLOUR_CLASSES.index(c) for c in COLOUR_CLASSES
                 if all(k in SMALL_KINDS for k, cs in P.KIND_COLOURS.items() if c in cs)
                 and any(c in cs for cs in P.KIND_COLOURS.values())]
#: the colours of the rhomb-nut (orange): at small scales its face between its dark outline is
#: a rhombus of a few dozen pixels, so regions of these colours may be smaller
SMALL_FACE_KINDS = ("RNUT", "BOLT")
SMALL_FACE_CLASSES = [4 + COLOUR_CLASSES.index(c) for c in COLOUR_CLASSES
                      if any(c in P.KIND_COLOURS[k] for k in SMALL_FACE_KINDS)]
#: the least area of such a region, as a fraction of the least area of any other
SMALL_FACE = 0.3
WOOD = 4 + COLOUR_CLASSES.index("wood")
#: the least area of a piece of a bar (joined to the rest of it, or dropped), as a fraction
#: of the least area of a region
BAR_PIECE = 0.25
BACKGROUND_LEVEL = 122.0
#: colours farther than this (weighted Lab) from every prototype are of no kit colour
FAR = 24.0
_BG = np.array((122, 110, 98), np.float32)
RIM_RESCUE = True


def normalize_illumination(image: np.ndarray) -> np.ndarray:
    """Divide out a smooth illumination field estimated on the background.

    The background is taken to be the dominant unsaturated colour; a quadratic surface
    is fitted to the logarithm of its brightness (trimmed least squares, thesis-free
    engineering) and the image is scaled so that the background has brightness
    :data:`BACKGROUND_LEVEL` everywhere; finally the channels are scaled so that the
    background's mean colour is the reference grey (a grey-world white balance on the
    table).

    Returns a uint8 BGR image (saturated).
    """
    h, w = image.shape[:2]
    sw, sh = max(8, w // 8), max(8, h // 8)
    small = cv2.resize(image, (sw, sh), interpolation=cv2.INTER_AREA).astype(np.float32)
    mx = small.max(axis=2)
    mn = small.min(axis=2)
    sat = (mx - mn) / np.maximum(mx, 1.0)
    yy, xx = np.mgrid[0:sh, 0:sw].astype(np.float32)
    xn, yn = xx / sw - 0.5, yy / sh - 0.5
    basis = np.stack([np.ones_like(xn), xn, yn, xn * xn, xn * yn, yn * yn], axis=-1).reshape(-1, 6)
    logv = np.log(np.maximum(mx, 1.0)).reshape(-1)
    keep = (sat.reshape(-1) < 0.3) & (mx.reshape(-1) > 20)
    if keep.sum() < 12:
        return image.copy()
    med = np.median(logv[keep])
    keep &= np.abs(logv - med) < 0.5
    coef = None
    for _ in range(4):
        if keep.sum() < 12:
            break
        a = basis[keep]
        coef = np.linalg.solve(a.T @ a + 1e-6 * np.eye(6), a.T @ logv[keep])
        r = logv - basis @ coef
        s = 1.4826 * np.median(np.abs(r[keep])) + 1e-3
        keep = keep & (np.abs(r) < max(2.5 * s, 0.04))
    if coef is None:
        return image.copy()
    field = np.exp(basis @ coef).reshape(sh, sw).astype(np.float32)
    # white balance: the background's mean colour becomes the reference grey
    flat = (small * (BACKGROUND_LEVEL / field)[:, :, None]).reshape(-1, 3)[keep]
    wb = np.clip(_BG / np.maximum(flat.mean(axis=0), 1.0), 0.7, 1.4).astype(np.float32)
    gain = cv2.resize(BACKGROUND_LEVEL / field, (w, h), interpolation=cv2.INTER_LINEAR)
    gains = cv2.merge([gain * float(wb[0]), gain * float(wb[1]), gain * float(wb[2])])
    return cv2.multiply(image, gains, dtype=cv2.CV_8U)


#: weights of L, a, b in the distance of a colour to a prototype
LAB_WEIGHTS = np.array([0.55, 1.0, 1.0], np.float32)


def colour_prototypes() -> tuple[np.ndarray, list]:
    """The prototypes of the pixel classes in Lab (each kit colour at 10 brightnesses, the
    background at 6, shadow at 6) and the class of each."""
    protos, classes = [], []
    for i, name in enumerate(COLOUR_CLASSES):
        for f in np.linspace(0.7, 1.15, 10):
            protos.append(np.clip(np.array(P.PALETTE[name], np.float32) * f, 0, 255))
            classes.append(4 + i)
    for lo, hi, c in ((0.85, 1.2, BACKGROUND), (0.45, 0.78, SHADOW)):
        for f in np.linspace(lo, hi, 6):
            protos.append(_BG * f)
            classes.append(c)
    lab = cv2.cvtColor((np.array(protos, np.float32).reshape(-1, 1, 3) / 255.0),
                       cv2.COLOR_BGR2Lab).reshape(-1, 3)
    return lab, classes


def _build_lut() -> np.ndarray:
    """Class of every colour quantised to 32 levels per channel (index b<<10 | g<<5 | r)."""
    levels = np.arange(32, dtype=np.float32) * 8 + 4
    b, g, r = np.meshgrid(levels, levels, levels, indexing="ij")
    bgr = np.stack([b, g, r], axis=-1).reshape(-1, 1, 3)
    lab = cv2.cvtColor((bgr / 255.0).astype(np.float32), cv2.COLOR_BGR2Lab).reshape(-1, 3)
    pl, classes = colour_prototypes()
    wts = LAB_WEIGHTS
    # nearest prototype by |a|^2 - 2 a.q + |q|^2 in float64: one matrix product instead of a
    # 32768 x 112 x 3 array (0.24 -> 0.05 s, the first image of every process); the distance
    # to the one chosen is then computed as before, for the FAR test
    a, q = (lab * wts).astype(np.float64), (pl * wts).astype(np.float64)
    best = ((q * q).sum(axis=1)[None, :] - 2.0 * (a @ q.T)).argmin(axis=1)
    d = (((lab - pl[best]) * wts) ** 2).sum(axis=-1)
    lut = np.array(classes, np.uint8)[best]
    lut[np.sqrt(d) > FAR] = OTHER
    v = bgr.reshape(-1, 3).max(axis=1)
    lut[v < 58] = DARK
    return lut


_LUT = None


def _lut():
    global _LUT
    if _LUT is None:
        _LUT = _build_lut()
    return _LUT


#: how dark a face's outline is where it blurs into the face (a fraction of the face colour)
RIM_SHADE = 0.35
_RIM_OF = None


def rim_class(c: int) -> int:
    """The pixel class a kit colour's outline falls into where it blurs into the face
    (:data:`RIM_SHADE` of the colour): orange and yellow darken into wood, blue into shadow,
    green stays green. :data:`DARK` for the classes that are no kit colour.

    >>> CLASS_NAMES[rim_class(COLOUR_CLASSES.index("orange") + 4)]
    'wood'
    """
    global _RIM_OF
    if _RIM_OF is None:
        cols = np.array([P.PALETTE[n] for n in COLOUR_CLASSES], np.float32) * RIM_SHADE
        q = cols.astype(np.int32)
        idx = ((q[:, 0] >> 3) << 10) | ((q[:, 1] >> 3) << 5) | (q[:, 2] >> 3)
        _RIM_OF = {4 + i: int(k) for i, k in enumerate(_lut()[idx])}
    return _RIM_OF.get(int(c), DARK)


def classify_pixels(norm: np.ndarray) -> np.ndarray:
    """Per-pixel class index (:data:`CLASS_NAMES`) of an illumination-normalised image."""
    img = cv2.medianBlur(norm if norm.dtype == np.uint8 else
                         np.clip(norm, 0, 255).astype(np.uint8), 3)
    b, g, r = cv2.split(img)
    idx = ((b.astype(np.int32) >> 3) << 10) | ((g.astype(np.int32) >> 3) << 5) | (r >> 3)
    cls = _lut()[idx]
    v = cv2.max(cv2.max(b, g), r)
    k = max(5, int(round(min(img.shape[:2]) / 480 * 7)) | 1)
    bh = cv2.morphologyEx(v, cv2.MORPH_BLACKHAT, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    valley = (bh.astype(np.int32) * 100 > 25 * (v.astype(np.int32) + bh)) & (bh > 20)
    cls = cls.copy()
    cls[valley & (cls != SHADOW) & (cls != BACKGROUND)] = DARK
    return cls


#: the colours the rims of small parts are looked for in (the colours rhomb-nuts and rings
#: come in): where such a part is drawn at a small scale, its face is a few pixels between
#: its dark outline, and the part is found as its outline
RIM_KINDS = ("RING",)
RIM_CLASSES = [4 + COLOUR_CLASSES.index(c) for c in COLOUR_CLASSES
               if any(c in P.KIND_COLOURS[k] for k in RIM_KINDS)]
#: how far (in chromaticity, the sum-normalised BGR) a dark pixel may lie from the nearest
#: kit colour to count as that colour's outline
RIM_CHROMA = 0.08
#: dark pixels darker than this carry no colour (holes, the deepest part of a rim)
RIM_MIN_VALUE = 30
#: the least area of a small part found as its outline, as a fraction of the least area of a region
RIM_AREA = 0.6


def rim_colours(norm: np.ndarray, cls: np.ndarray) -> np.ndarray:
    """The colour class of every dark pixel that is a darker shade of a kit colour (an
    outline keeps its part's chromaticity), 0 elsewhere.

    Grey (the table in shadow, holes) is a prototype too, so that dark pixels between a
    colour and grey stay unclassed.

    >>> import numpy as np
    >>> img = np.zeros((3, 3, 3), np.uint8); img[:] = (34, 14, 34)     # dark purple
    >>> cl = np.zeros((3, 3), np.uint8)                                   # all DARK
    >>> CLASS_NAMES[int(rim_colours(img, cl)[1, 1])]
    'purple'
    """
    img = cv2.medianBlur(norm, 3)
    out = np.zeros(cls.shape, np.uint8)
    # only the dark pixels bright enough to show a colour (a few per cent of the image)
    where = (cls == DARK) & (img.max(axis=2) >= RIM_MIN_VALUE)
    px = img[where].astype(np.float32)
    if not len(px):
        return out
    chroma = px / (px.sum(axis=1) + 1.0)[:, None]
    protos = [np.array(P.PALETTE[c], np.float32) for c in COLOUR_CLASSES] + [_BG]
    protos = np.array([q / q.sum() for q in protos], np.float32)
    d = ((chroma[:, None, :] - protos[None]) ** 2).sum(axis=-1)
    best = d.argmin(axis=1)
    ok = (best < len(COLOUR_CLASSES)) & (np.sqrt(d.min(axis=1)) < RIM_CHROMA)
    out[where] = np.where(ok, best + 4, 0).astype(np.uint8)
    return out


#: the opening that cleans a small part's face and outline: a cross, not a square (a ring at
#: 0.9 px/mm is a band of outline 3 px wide, which a 3 x 3 square opens away where it runs
#: diagonally)
RIM_OPEN = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def rim_components(comps, cls, rims, min_area: int) -> list:
    """``comps`` with the regions of the small parts' colours (:data:`RIM_CLASSES`) found
    as their face and outline together (pixels of the colour or of its outline,
    :func:`rim_colours`) where the face alone was too small to be a region: such a region
    takes the place of the slivers of face it holds; one that holds a region of its
    colour of ``min_area`` or more (a part at a larger scale) is not made."""
    kernel = RIM_OPEN
    out = list(comps)
    for c in RIM_CLASSES:
        m = ((cls == c) | (rims == c)).astype(np.uint8)
        if not m.any():
            continue
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, kernel)
        found = []
        _crop_components(m, (0, 0), max(4, int(min_area * RIM_AREA)), c, found)
        for new in found:
            x, y, w, h = new[1]
            inside = []
            for k, old in enumerate(out):
                if old[0] != c:
                    continue
                ox, oy, ow, oh = old[1]
                x0, y0, x1, y1 = max(x, ox), max(y, oy), min(x + w, ox + ow), min(y + h, oy + oh)
                if x0 < x1 and y0 < y1 and (new[2][y0 - y:y1 - y, x0 - x:x1 - x]
                                            & old[2][y0 - oy:y1 - oy, x0 - ox:x1 - ox]).any():
                    inside.append(k)
            if any(out[k][2].sum() >= min_area for k in inside):
                continue
            parts = _split_by_faces(new, [out[k] for k in inside], min_area // 2)
            if len(parts) == 1:
                parts = _split_side_by_side(new, min_area)
            out = [o for k, o in enumerate(out) if k not in inside] + parts
    return out


#: a ring is 18 by 5 mm; two side by side on a bolt, 18 by 10, are less elongated than this
MAX_RINGS_ELONGATION = 2.5


#: a ring's outline region at least this many times the least region area, and stout
#: (:data:`MAX_RINGS_ELONGATION`), is two rings side by side (at 0.9 px/mm one ring's outline is
#: 45-55 px, two 80-105)
TWO_RINGS_AREA = 1.6
SPLIT_SIDE_BY_SIDE = True


def _split_side_by_side(comp, min_area: int) -> list:
    """A region of outline and face too stout and too large for one ring, with no faces to
    split it by (at 0.9 px/mm a ring's face is a pixel or less), cut in two along its major
    axis: two rings side by side on a bolt, 18 by 10 mm; kept whole otherwise.

    >>> m = np.zeros((12, 20), bool); m[1:11, 2:18] = True          # 16 x 10 px
    >>> [int(p[2].sum()) for p in _split_side_by_side((8, (0, 0, 20, 12), m), 40)]
    [80, 80]
    >>> m[6:11] = False                                               # one ring, 16 x 5
    >>> len(_split_side_by_side((8, (0, 0, 20, 12), m), 40))
    1
    """
    c, (x, y, w, h), mask = comp[:3]
    centre, d, width, length = _axis_of(mask, (0, 0))
    if not SPLIT_SIDE_BY_SIDE or mask.sum() < TWO_RINGS_AREA * min_area \
            or length > MAX_RINGS_ELONGATION * width:
        return [comp]
    ys, xs = np.nonzero(mask)
    side = (xs - centre[0]) * -d[1] + (ys - centre[1]) * d[0] >= 0
    pieces = []
    for sel in (side, ~side):
        px, py = xs[sel], ys[sel]
        if len(px) < RIM_AREA * min_area:
            return [comp]
        pm = np.zeros((py.max() - py.min() + 1, px.max() - px.min() + 1), bool)
        pm[py - py.min(), px - px.min()] = True
        pieces.append((c, (x + int(px.min()), y + int(py.min()), pm.shape[1], pm.shape[0]), pm))
    return pieces


def _split_by_faces(comp, faces, min_area: int) -> list:
    """A region of face and outline holding two or more slivers of face split among them,
    every pixel to the nearest sliver, if it is too stout for one ring (rings side by side
    on a bolt: their outlines touch; :data:`MAX_RINGS_ELONGATION`); kept whole if a piece
    would be smaller than ``min_area``."""
    c, (x, y, w, h), mask = comp[:3]
    if len(faces) < 2 or _axis_of(mask, (0, 0))[3] > MAX_RINGS_ELONGATION * _axis_of(mask, (0, 0))[2]:
        return [comp]
    seeds = np.zeros((h, w), np.int32)
    for i, (_, (fx, fy, fw, fh), fm, *_) in enumerate(faces):
        x0, y0, x1, y1 = max(x, fx), max(y, fy), min(x + w, fx + fw), min(y + h, fy + fh)
        if x0 < x1 and y0 < y1:
            seeds[y0 - y:y1 - y, x0 - x:x1 - x][fm[y0 - fy:y1 - fy, x0 - fx:x1 - fx]] = i + 1
    src = (seeds == 0).astype(np.uint8)
    _, near = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 3, labelType=cv2.DIST_LABEL_PIXEL)
    ids = np.concatenate([[0], seeds[seeds > 0]])
    owner = ids[near]
    pieces = []
    for i in range(1, len(faces) + 1):
        pm = mask & (owner == i)
        if pm.any():
            ys, xs = np.nonzero(pm)
            pieces.append((c, (x + int(xs.min()), y + int(ys.min()), int(np.ptp(xs)) + 1, int(np.ptp(ys)) + 1),
                           pm[ys.min():ys.max() + 1, xs.min():xs.max() + 1]))
    if len(pieces) < 2 or min(p[2].sum() for p in pieces) < min_area:
        return [comp]
    return pieces


def _crop_components(mask, offset, min_area, c, out):
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=4)
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        if area >= min_area:
            out.append((c, (int(x + offset[0]), int(y + offset[1]), int(w), int(h)),
                        lab[y:y + h, x:x + w] == i))


FG_OPEN = RIM_OPEN


def components(cls: np.ndarray, min_area: int):
    """Connected regions of every colour class and of shadow: list of
    (class index, bbox (x, y, w, h), crop mask).

    One labelling of all coloured pixels finds the candidate areas; only where an area
    holds several colours is it split by colour (4-connectivity throughout).
    """
    out = []
    kernel = np.ones((3, 3), np.uint8)
    for c in SMALL_CLASSES:
        # a colour only small parts have (rings): seen whole only at a large scale, between
        # the dark rims of a drawing its face may be a strip of a pixel or two -- no opening
        _crop_components(cls == c, (0, 0), max(4, min_area // 6), c, out)
    fg = cv2.morphologyEx(((cls >= OTHER) & ~np.isin(cls, SMALL_CLASSES)).astype(np.uint8),
                          cv2.MORPH_OPEN, FG_OPEN)
    small = max(4, int(min_area * SMALL_FACE))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=4)
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        if area < small:
            continue
        inside = lab[y:y + h, x:x + w] == i
        sub = np.where(inside, cls[y:y + h, x:x + w], 255)
        present, counts = np.unique(sub[inside], return_counts=True)
        face = _small_face(present, counts, area, min_area)
        if face is not None:
            out.append((face, (int(x), int(y), int(w), int(h)), inside))
            continue
        for c, cnt in zip(present, counts):
            need = min_area * (3 if c == OTHER else 1)
            if c in SMALL_FACE_CLASSES:
                need = small
            elif c == WOOD:
                need = max(4, int(min_area * BAR_PIECE))
            if cnt < need:
                continue
            m = sub == c
            if len(present) == 1:
                out.append((int(c), (int(x), int(y), int(w), int(h)), m))
            else:
                m = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, kernel)
                _crop_components(m, (x, y), need, int(c), out)
    sh = (cls == SHADOW).astype(np.uint8)
    if sh.any():
        sh = cv2.morphologyEx(sh, cv2.MORPH_OPEN, kernel)
        _crop_components(sh, (0, 0), 4 * min_area, SHADOW, out)
    return out


#: how near (px) a small face must be to a larger one of its colour to count as a piece of it:
#: the faces of two parts are at least one outline apart (2 px: a bolt's neck drawn over the
#: cube it enters), the pieces of one face split by a dark line or valley closer
FRAGMENT_RADIUS = 2
#: the least width (px) of a small face (:data:`SMALL_FACE_CLASSES`, below the least area of a
#: region; it is outlined, :func:`drop_fragments`): a rhomb-nut's face at 0.9 px/mm is 3 px
#: across, the other regions' slivers must be 3.5
SMALL_FACE_WIDTH = 2.5
#: the least share of a small part's own colour in an area of it and its outline's colour
SMALL_FACE_SHARE = 0.4


def _small_face(present, counts, area: int, min_area: int):
    """The colour of a small outlined area (below ``min_area``) that holds only a small-face
    colour (:data:`SMALL_FACE_CLASSES`) and its :func:`rim_class` (at 0.9 px/mm a rhomb-nut's
    face is a dozen orange pixels in as many of its outline blurred to wood), or None."""
    if area >= min_area or len(present) < 2:
        return None
    share = dict(zip((int(c) for c in present), (int(n) for n in counts)))
    for c in SMALL_FACE_CLASSES:
        rim = rim_class(c)
        if c in share and rim != DARK and set(share) <= {c, rim, OTHER} \
                and share[c] >= SMALL_FACE_SHARE * area:
            return c
    return None


def drop_fragments(comps, shape, min_area: int, radius: int, cls=None) -> list:
    """Drop the small faces (:data:`SMALL_FACE_CLASSES`, smaller than ``min_area``) that lie
    within ``radius`` of a larger region of their colour: there they are a piece of it, or
    the sliver between two such parts, not a small part of their own (at a large scale
    every part's face is large); with the pixel classes ``cls``, also those not outlined
    (:func:`_outlined`)."""
    small = [k for k, c in enumerate(comps) if c[0] in SMALL_FACE_CLASSES and c[2].sum() < min_area]
    if not small:
        return comps
    big = np.zeros(shape, np.uint8)
    for c, (x, y, w, h), mask, *_ in comps:
        if c in SMALL_FACE_CLASSES and mask.sum() >= min_area:
            big[y:y + h, x:x + w][mask] = c
    drop = set()
    for k in small:
        c, (x, y, w, h), mask = comps[k][:3]
        if cls is not None and not _outlined(cls, comps[k]):
            drop.add(k)
            continue
        x0, y0 = max(0, x - radius), max(0, y - radius)
        zone = big[y0:y + h + radius, x0:x + w + radius] == c
        if zone.any():
            grown = np.zeros_like(zone)
            grown[y - y0:y - y0 + h, x - x0:x - x0 + w] = mask
            grown = cv2.dilate(grown.astype(np.uint8), np.ones((2 * radius + 1,) * 2, np.uint8)) > 0
            if (grown & zone).any():
                drop.add(k)
    return [c for k, c in enumerate(comps) if k not in drop]


#: the least share of dark pixels around a small face: a small part is drawn with its dark
#: outline all round, a sliver of a larger part's face lies beside other colours or table
OUTLINED = 0.4


def _outlined(cls, comp) -> bool:
    """Whether the pixels just around a face (two pixels wide) are mostly dark or of its
    colour's :func:`rim_class` (:data:`OUTLINED`)."""
    _, (x, y, w, h), mask = comp[:3]
    H, W = cls.shape
    x0, y0, x1, y1 = max(0, x - 3), max(0, y - 3), min(W, x + w + 3), min(H, y + h + 3)
    m = np.zeros((y1 - y0, x1 - x0), np.uint8)
    m[y - y0:y - y0 + h, x - x0:x - x0 + w] = mask
    ring = (cv2.dilate(m, np.ones((5, 5), np.uint8)) > 0) & (m == 0)
    sub = cls[y0:y1, x0:x1][ring]
    rim = rim_class(comp[0])
    return sub.size > 0 and np.count_nonzero((sub == DARK) | (sub == rim)) >= OUTLINED * sub.size


def principal_axis(mom) -> tuple[float, float, np.ndarray, np.ndarray]:
    """From ``cv2.moments``: the centroid (x, y), the unit direction of the major axis, and
    the eigenvalues (ascending) of the second central moments -- the one place the
    orientation of a region is computed."""
    m00 = max(mom["m00"], 1e-9)
    theta = 0.5 * np.arctan2(2 * mom["mu11"], mom["mu20"] - mom["mu02"])
    lam = np.linalg.eigvalsh(np.array([[mom["mu20"], mom["mu11"]], [mom["mu11"], mom["mu02"]]]))
    return mom["m10"] / m00, mom["m01"] / m00, np.array([np.cos(theta), np.sin(theta)]), lam


def _axis_of(mask, offset):
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    cx, cy, d, lam = principal_axis(m)
    lam = lam / m["m00"]
    return np.array([cx + offset[0], cy + offset[1]]), d, 4 * np.sqrt(max(lam[0], 0)), \
        4 * np.sqrt(max(lam[1], 0))


def _bridge_is_occluded(comps, a, b, cls, shadow_is_table=True, near=False) -> bool:
    """Whether the gap between pieces ``a`` and ``b`` is covered (by another part, its rim
    or a hole) rather than open table: only then were they one bar. With
    ``shadow_is_table`` shadow in the gap counts as table, unless the pieces are ``near``
    (a bar broken at a hole: the hole's blurred rim looks like shadow); open table never
    bridges."""
    (_, (xa, ya, wa, ha), ma), (_, (xb, yb, wb, hb), mb) = comps[a][:3], comps[b][:3]
    x0, y0 = min(xa, xb), min(ya, yb)
    x1, y1 = max(xa + wa, xb + wb), max(ya + ha, yb + hb)
    both = np.zeros((y1 - y0, x1 - x0), np.uint8)
    for (x, y, w, h), m in (((xa, ya, wa, ha), ma), ((xb, yb, wb, hb), mb)):
        piece = m.astype(np.uint8)
        cs, _ = cv2.findContours(piece, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(piece, cs, -1, 1, -1)      # a piece's own holes are no gap
        both[y - y0:y - y0 + h, x - x0:x - x0 + w] |= piece
    hull = np.zeros_like(both)
    cv2.fillConvexPoly(hull, cv2.convexHull(cv2.findNonZero(both)), 1)
    bridge = (hull > 0) & (both == 0)
    n = int(bridge.sum())
    if n == 0:
        return True
    sub = cls[y0:y1, x0:x1][bridge]
    background = np.count_nonzero(sub == BACKGROUND)
    if shadow_is_table and near:
        return background <= 0.05 * n
    table = (sub == BACKGROUND) | (sub == SHADOW) if shadow_is_table else sub == BACKGROUND
    return np.count_nonzero(table) <= 0.2 * n


def _extent_along(comp, d):
    ys, xs = np.nonzero(comp[2])
    t = (xs + comp[1][0]) * d[0] + (ys + comp[1][1]) * d[1]
    return float(t.min()), float(t.max())


def _one_bar(comps, members, geo) -> bool:
    """Whether pieces put together form one bar: no wider than its pieces."""
    pts = np.concatenate([np.stack(np.nonzero(comps[k][2])[::-1], axis=1) + comps[k][1][:2]
                          for k in members]).astype(np.float64)
    c = pts.mean(axis=0)
    cov = np.cov((pts - c).T)
    lam, vec = np.linalg.eigh(cov)
    minor = vec[:, 0]
    s = (pts - c) @ minor
    width = float(s.max() - s.min()) + 1.0
    piece = float(np.median([geo[k][2] for k in members]))
    return width <= 1.4 * piece + 2.0


def _split_group(members, links, comps, geo) -> list:
    """Pieces of two or more bars that touch (a crossing, an L) joined into one group:
    take the links of one direction at a time and keep the chains that form one bar."""
    left = set(members)
    mine = [(a, b, d) for a, b, d in links if a in left and b in left]
    out = []
    for _ in range(4):
        mine = [(a, b, d) for a, b, d in mine if a in left and b in left]
        if not mine:
            break
        dirs = [d for _, _, d in mine]
        best = max(dirs, key=lambda d: sum(abs(float(np.dot(d, e))) > np.cos(np.radians(12))
                                           for e in dirs))
        sel = [(a, b) for a, b, d in mine if abs(float(np.dot(d, best))) > np.cos(np.radians(12))]
        par = {}

        def f(k):
            par.setdefault(k, k)
            while par[k] != k:
                k = par[k]
            return k
        for a, b in sel:
            par[f(b)] = f(a)
        chains = {}
        for k in par:
            chains.setdefault(f(k), []).append(k)
        took = False
        for chain in chains.values():
            if len(chain) > 1 and _one_bar(comps, chain, geo):
                out.append(sorted(chain))
                left -= set(chain)
                took = True
        mine = [(a, b, d) for a, b, d in mine
                if abs(float(np.dot(d, best))) <= np.cos(np.radians(12))] if not took else mine
    out.extend([k] for k in sorted(left))
    return out


def merge_collinear(comps, colour_class: int, cls=None) -> list:
    """Join pieces of one bar that an occluding part (or a hole) cut apart.

    Regions of class ``colour_class`` (wood) whose principal axes are nearly collinear and
    whose ends are close, with the gap between them covered (not open table: two bars
    lying end to end stay two), are one bar seen in pieces: they are merged, the gap between
    them filled (the convex hull of the pieces without their holes), so the bar's length
    -- and the number of its holes, thesis 3.2.1 -- is that of the whole bar. A merged
    entry carries a fourth element, the bridged mask its shape features are measured on
    (its pixels, for adjacency, stay those seen).
    """
    bars = [k for k, c in enumerate(comps) if c[0] == colour_class]
    if len(bars) < 2:
        return comps
    geo = {k: _axis_of(comps[k][2], comps[k][1][:2]) for k in bars}
    links = []
    for i, a in enumerate(bars):
        for b in bars[i + 1:]:
            d = _join_direction(comps, geo, a, b, cls)
            if d is not None:
                links.append((a, b, d))
    joined = nx.Graph()
    joined.add_nodes_from(bars)
    joined.add_edges_from((a, b) for a, b, _ in links)
    final = []
    for members in sorted(sorted(c) for c in nx.connected_components(joined)):
        if len(members) > 1 and not _one_bar(comps, members, geo):
            final.extend(_split_group(members, links, comps, geo))
        else:
            final.append(members)
    out = [c for k, c in enumerate(comps) if k not in geo]
    for members in final:
        out.append(comps[members[0]] if len(members) == 1 else _bridged(comps, members, colour_class))
    return out


#: pieces of a bar closer than this (in bar widths) may be one bar broken at a hole: at
#: small scales a hole (half the bar's width across) and its blurred rim leave a gap of up
#: to about a width, mixed pixels that look like shadow, and no open table
NEAR_GAP = 0.9
#: the widest gap (in bar widths) between a short piece of a bar and the next: a hole with
#: its blurred rim, at 0.9 px/mm 7 px across a face 8 px wide
SHORT_GAP = 1.0


def _join_direction(comps, geo, a, b, cls):
    """The direction along which pieces ``a`` and ``b`` are one bar, or None."""
    ca, da, wa, la = geo[a]
    cb, db, wb, lb = geo[b]
    long_a, long_b = la > 1.8 * wa, lb > 1.8 * wb
    v = cb - ca
    if long_a and long_b:
        # two long pieces: collinear, the gap between them covered (a hole, an
        # occluder) -- two bars touching end to end leave table in the notches
        # between their rounded ends
        if abs(float(np.dot(da, db))) < np.cos(np.radians(8)):
            return None
        d = da if la >= lb else db
    else:
        # a short piece: a bar broken at a hole (at small scales only a pixel or two
        # of wood is left beside a hole) or an end cut off by an occluder
        u = v / max(np.linalg.norm(v), 1e-9)
        if long_a or long_b:
            d = da if long_a else db
            if abs(float(np.dot(u, d))) < np.cos(np.radians(12)):
                return None
        else:
            d = u
    width = max(wa, wb)
    off = abs(v[0] * d[1] - v[1] * d[0])
    ta, tb = _extent_along(comps[a], d), _extent_along(comps[b], d)
    gap = max(tb[0] - ta[1], ta[0] - tb[1])
    hi_gap = 1.5 * width if long_a and long_b else SHORT_GAP * width
    # (between the small pieces of a bar broken at its holes, dim mixed pixels look
    # like shadow; between two long pieces, shadow in the gap is table)
    if off < 0.35 * width and -0.2 * width <= gap < hi_gap and (
            cls is None or _bridge_is_occluded(comps, a, b, cls, shadow_is_table=long_a and long_b,
                                               near=gap < NEAR_GAP * width)):
        return d
    return None


def _bridged(comps, members, colour_class):
    """One entry for the pieces of a bar: the pixels seen, and the bridged mask (the convex
    hull of the pieces without their holes) its shape features are measured on."""
    x0 = min(comps[k][1][0] for k in members)
    y0 = min(comps[k][1][1] for k in members)
    x1 = max(comps[k][1][0] + comps[k][1][2] for k in members)
    y1 = max(comps[k][1][1] + comps[k][1][3] for k in members)
    union = np.zeros((y1 - y0, x1 - x0), np.uint8)
    holes = np.zeros_like(union)
    for k in members:
        x, y, w, h = comps[k][1]
        piece = comps[k][2].astype(np.uint8)
        filled = piece.copy()
        cs, _ = cv2.findContours(piece, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(filled, cs, -1, 1, -1)
        union[y - y0:y + h - y0, x - x0:x + w - x0] |= piece
        holes[y - y0:y + h - y0, x - x0:x + w - x0] |= filled & (1 - piece)
    hull = np.zeros_like(union)
    cv2.fillConvexPoly(hull, cv2.convexHull(cv2.findNonZero(union)), 1)
    merged = (hull & (1 - holes)).astype(bool)
    return (colour_class, (x0, y0, x1 - x0, y1 - y0), union.astype(bool), merged)


def region_features(mask: np.ndarray, offset) -> dict:
    """Shape features of one region given as a crop mask at ``offset`` (x, y)."""
    m = np.pad(mask.astype(np.uint8), 1)
    cs, hier = cv2.findContours(m, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    outer_i = max((i for i in range(len(cs)) if hier[0][i][3] < 0), key=lambda i: cv2.contourArea(cs[i]))
    outer = cs[outer_i]
    ox, oy = offset[0] - 1, offset[1] - 1
    holes = [c for i, c in enumerate(cs) if hier[0][i][3] == outer_i and cv2.contourArea(c) >= 4]
    area = int(mask.sum())
    filled = max(float(cv2.contourArea(outer)), 1.0)
    hull = cv2.convexHull(outer)
    hull_area = max(float(cv2.contourArea(hull)), 1.0)
    mom = cv2.moments(outer)
    if mom["m00"] <= 0:
        mom = cv2.moments(m, binaryImage=True)
    cx, cy, d, lam = principal_axis(mom)
    pts = outer.reshape(-1, 2).astype(np.float64)
    rel = pts - (cx, cy)
    t = rel @ d
    s = rel @ np.array([-d[1], d[0]])
    length = float(t.max() - t.min()) + 1.0
    width = float(s.max() - s.min()) + 1.0
    elong = float(np.sqrt(max(lam[1], 1e-9) / max(lam[0], 1e-9)))
    perim = float(cv2.arcLength(outer, True))
    (_, _), (rw, rh), _ = cv2.minAreaRect(outer)
    rect_area = (rw + 1.0) * (rh + 1.0)
    hu = cv2.HuMoments(mom).reshape(-1)
    hu = [float(-np.sign(x) * np.log10(abs(x))) if x != 0 else 0.0 for x in hu]
    p0 = np.array([cx, cy]) + d * t.min()
    p1 = np.array([cx, cy]) + d * t.max()
    # which end is wider (a bolt's head): compare the widths near both ends
    sel0 = s[t < t.min() + 0.25 * (length - 1)]
    sel1 = s[t > t.max() - 0.25 * (length - 1)]
    w0 = float(sel0.max() - sel0.min()) + 1.0 if sel0.size else 1.0
    w1 = float(sel1.max() - sel1.min()) + 1.0 if sel1.size else 1.0
    ys, xs = np.nonzero(mask)
    sm = (xs + 1 - cx) * -d[1] + (ys + 1 - cy) * d[0]
    sd = float(sm.std()) + 1e-9
    skew = float(np.mean((sm / sd) ** 3))
    poly = cv2.approxPolyDP(outer, 1.0, True).reshape(-1, 2) + (ox, oy)
    hole_pts = []
    for c in holes:
        hm = cv2.moments(c)
        if hm["m00"] > 0:
            hole_pts.append([hm["m10"] / hm["m00"] + ox, hm["m01"] / hm["m00"] + oy])
    return {
        "area": area,
        "filled_area": filled,
        "perimeter": perim,
        "center": [cx + ox, cy + oy],
        "axis": [[float(p0[0] + ox), float(p0[1] + oy)], [float(p1[0] + ox), float(p1[1] + oy)]],
        "length": length,
        "width": width,
        "elongation": elong,
        "aspect": length / width,
        "solidity": filled / hull_area,
        "extent": filled / max(rect_area, 1.0),
        "compactness": 4 * np.pi * filled / max(perim * perim, 1e-9),
        "hu": hu,
        "holes": len(holes),
        "hole_points": hole_pts,
        "end_widths": [w0, w1],
        "taper": max(w0, w1) / max(min(w0, w1), 1.0),
        "skew_minor": skew,
        "minor": [float(-d[1]), float(d[0])],
        "extent_minor": [float(s.min()), float(s.max())],
        "polygon": [[int(x), int(y)] for x, y in poly],
    }


def shadow_features(mask: np.ndarray, offset) -> dict:
    """The few features kept for a shadow region: outline, area, centre, axis."""
    m = np.pad(mask.astype(np.uint8), 1)
    cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    outer = max(cs, key=cv2.contourArea)
    ox, oy = offset[0] - 1, offset[1] - 1
    mom = cv2.moments(m, binaryImage=True)
    cx, cy, d, lam = principal_axis(mom)
    t = (outer.reshape(-1, 2) - (cx, cy)) @ d
    p0, p1 = np.array([cx, cy]) + d * t.min(), np.array([cx, cy]) + d * t.max()
    poly = cv2.approxPolyDP(outer, 1.5, True).reshape(-1, 2) + (ox, oy)
    return {"area": int(mask.sum()), "center": [cx + ox, cy + oy],
            "axis": [[float(p0[0] + ox), float(p0[1] + oy)], [float(p1[0] + ox), float(p1[1] + oy)]],
            "elongation": float(np.sqrt(max(lam[1], 1e-9) / max(lam[0], 1e-9))),
            "polygon": [[int(x), int(y)] for x, y in poly]}


def _label_image(regions, shape):
    lab = np.zeros(shape, np.int32)
    for r in regions:
        x, y, w, h = r["_bbox"]
        lab[y:y + h, x:x + w][r["_mask"]] = r["id"]
    return lab


def adjacency(label_image: np.ndarray, regions=None, radius: int = 5) -> list:
    """Pairs of region ids whose regions come within about ``2 * radius`` pixels of each
    other: touching, nearly touching or nested regions.

    Every pixel within ``radius`` of some region is given to its nearest region (one
    distance transform); two regions are adjacent where their zones meet. This is the
    dilation of every region by ``radius`` without dilating region by region.
    """
    full = np.asarray(label_image, np.int32)
    ys, xs = np.nonzero(full.any(axis=1))[0], np.nonzero(full.any(axis=0))[0]
    if not len(ys):
        return []
    m = radius + 2                      # work on the labelled part of the image only
    y0, y1 = max(0, ys[0] - m), min(full.shape[0], ys[-1] + m + 1)
    x0, x1 = max(0, xs[0] - m), min(full.shape[1], xs[-1] + m + 1)
    lab = np.ascontiguousarray(full[y0:y1, x0:x1])
    src = (lab == 0).astype(np.uint8)
    dist, near = cv2.distanceTransformWithLabels(src, cv2.DIST_L2, 3,
                                                 labelType=cv2.DIST_LABEL_PIXEL)
    ids = np.concatenate([[0], lab[lab > 0]]).astype(np.int32)
    owner = ids[near]
    owner[dist > radius] = 0
    pairs = set()
    base = int(owner.max()) + 1          # pair codes lo * base + hi (any id, int64)
    for a, b in ((owner[:, :-1], owner[:, 1:]), (owner[:-1, :], owner[1:, :]),
                 (owner[:-1, :-1], owner[1:, 1:]), (owner[:-1, 1:], owner[1:, :-1])):
        sel = (a != b) & (a > 0) & (b > 0)
        if sel.any():
            lo = np.minimum(a[sel], b[sel]).astype(np.int64)
            hi = np.maximum(a[sel], b[sel]).astype(np.int64)
            for code in np.unique(lo * base + hi):
                pairs.add((int(code // base), int(code % base)))
    return sorted(pairs)


def clusters(region_ids, pairs) -> list:
    """Connected components of the adjacency graph, each a sorted list of ids, ordered by
    their smallest id."""
    graph = nx.Graph()
    graph.add_nodes_from(region_ids)
    graph.add_edges_from((a, b) for a, b in pairs if a in graph and b in graph)
    return sorted((sorted(c) for c in nx.connected_components(graph)), key=lambda g: g[0])


def bar_holes(axis, n: int) -> list:
    """Hole positions of a bar: its principal axis divided into ``n`` equal ranges, the
    centres of the ranges (thesis 3.2.1, Fig. 3.11(a)).

    >>> bar_holes([[0, 0], [100, 0]], 5)
    [[10.0, 0.0], [30.0, 0.0], [50.0, 0.0], [70.0, 0.0], [90.0, 0.0]]
    """
    p0, p1 = np.asarray(axis[0], float), np.asarray(axis[1], float)
    return [[round(float(v), 2) for v in p0 + (p1 - p0) * (i + 0.5) / n] for i in range(n)]


def _round(v, nd=2):
    if isinstance(v, (list, tuple)):
        return [_round(x, nd) for x in v]
    if isinstance(v, float):
        return round(v, nd)
    return v


def adjacency_radius(shape) -> int:
    """Dilation radius (px) used for adjacency: about 1 % of the image's smaller side."""
    return max(3, int(round(min(shape[:2]) / 480 * 5)))


#: the most a bolt's axis is turned towards the contact with the object on its thread (deg)
MAX_AXIS_TURN = 40.0
#: a bolt region less elongated than this is nearly round: its moment axes and its skew are
#: no guide, and the contact decides its axis alone
ROUND_BOLT = 1.3


def refine_bolt_axes(raw, lab, neighbours, radius: int) -> None:
    """Turn the axis of every bolt seen in an assembly (a "T": head and neck) towards the
    middle of its contact with the object its neck enters.

    A small T is nearly round, so its minor axis -- the direction :func:`bolt_geometry`
    takes -- is a few pixels' guess; the object the thread goes into touches the neck
    symmetrically about the axis, so the centre of the contact lies on it. The neighbour
    whose contact is nearest the estimated direction (within :data:`MAX_AXIS_TURN`) is
    taken; without one the estimate stays. Where that contact lies at the region's wide end
    (the head, :func:`_neck_ratio`) and another at a clearly narrow end, the narrow one (the
    neck) is taken, however far from the estimate.
    """
    by_id = {r["id"]: r for r in raw}
    for r in raw:
        f = r.get("features") or {}
        maybe = r["label"] == "BOLT" or any(a == "BOLT" for a, _ in r.get("alternatives") or ())
        if not maybe or "direction" not in f or (
                f.get("taper", 1.0) >= 1.6 and f.get("elongation", 1.0) >= 2.0):
            continue                                   # a free bolt (a nail) has a sure axis
        x, y, w, h = r["_bbox"]
        ys, xs = np.nonzero(r["_mask"])
        pts = np.stack([xs + x, ys + y], axis=1).astype(float)
        c = pts.mean(axis=0)
        d0 = np.asarray(f["direction"], float)
        turn = MAX_AXIS_TURN if f.get("elongation", 2.0) >= ROUND_BOLT else 180.0
        best, best_dot, entered = None, np.cos(np.radians(turn)) - 1e-9, None
        cands = []
        for nid in neighbours.get(r["id"], []):
            n = by_id[nid]
            if n["label"] in ("SHADOW", "BOLT", "UNKNOWN"):
                continue
            contact = _contact(lab, pts, nid, radius)
            if contact is None:
                continue
            u = contact - c
            norm = float(np.hypot(*u))
            if norm < 1e-6:
                continue
            u = u / norm
            cands.append((u, nid))
            if float(u @ d0) > best_dot:
                best, best_dot, entered = u, float(u @ d0), nid
        if cands:
            necks = [(_neck_ratio(pts, c, u), -float(u @ d0), k) for k, (u, _) in enumerate(cands)]
            here = _neck_ratio(pts, c, best) if best is not None else 2.0
            ratio, _, k = min(necks)
            if here >= NECK_WIDE and ratio < NECK_NARROW:
                best, entered = cands[k]
        if best is None:
            continue
        if entered is not None and len(pts) < ENTRY_MAX_PX:
            best = entry_direction(c, by_id[entered], best)
        t = (pts - c) @ best
        head, tip = c + best * t.min() * 0.5, c + best * t.max()
        f["head"], f["tip"] = _round([float(head[0]), float(head[1])]), _round([float(tip[0]), float(tip[1])])
        f["direction"] = _round([float(best[0]), float(best[1])], 3)
        if r["label"] == "BOLT":
            r["axis"] = [f["head"], f["tip"]]


#: the most the direction in which a bolt enters a bar or a cube may differ from the direction
#: towards its contact (deg)
MAX_ENTRY_SNAP = 45.0
#: a bolt region (a "T") of fewer pixels than this takes its direction from the object it
#: enters (:func:`entry_direction`); a larger one's own shape and contact give it better
#: (bolts of 22-81 px at 0.9-1 px/mm, 500-1600 px at 2.4-3 px/mm)
ENTRY_MAX_PX = 150


def entry_direction(c, obj, u) -> np.ndarray:
    """The direction of a bolt whose region's centre is ``c`` and which enters ``obj`` (a
    raw region) in about the direction ``u``: where the object's shape fixes it, that.

    In a top view of a flat assembly a bolt crosses a bar, a ring, a felly and a rhomb-nut
    at a right angle to the object's long axis, runs along a socket's axis and enters a cube
    through the middle of a face (the flat renderer's truth: 90.0 and 0.0 degrees, and within
    2 degrees of a face normal of every cube). These are measured on more pixels, or on a
    clearer shape, than a bolt's T of 30 pixels at 0.9 px/mm, so the object's normal (or
    axis) towards the object, or the cube's face normal nearest the direction towards its
    centre, is the bolt's direction -- for objects elongated enough to have an axis
    (:data:`ENTRY_ELONGATION`), and unless it is more than :data:`MAX_ENTRY_SNAP` off ``u``
    (then the contact was not the neck's, and ``u`` stays).

    >>> bar = {"label": "BAR", "center": [25.0, 12.0], "axis": [[0.0, 10.0], [50.0, 14.0]],
    ...        "features": {"elongation": 6.0}}
    >>> [round(float(v), 3) for v in entry_direction(np.array([20.0, 0.0]), bar, np.array([0.3, 0.95]))]
    [-0.08, 0.997]
    """
    u = np.asarray(u, float)
    kind = obj["label"]
    to = np.asarray(obj["center"], float) - c
    if kind == "CUBE":
        base = side_angle(obj.get("polygon"))
        if base is None:
            return u
        k = round((np.arctan2(to[1], to[0]) - base) / (np.pi / 2))
        d = np.array([np.cos(base + k * np.pi / 2), np.sin(base + k * np.pi / 2)])
    elif kind in ACROSS_KINDS + ALONG_KINDS:
        norm = float(np.hypot(*to))
        if float((obj.get("features") or {}).get("elongation", 1.0)) < ENTRY_ELONGATION:
            if norm < 1e-6:
                return u
            d = to / norm                       # no axis: the line runs through the centre
            return d if float(d @ u) >= np.cos(np.radians(MAX_ENTRY_SNAP)) else u
        a0, a1 = (np.asarray(p, float) for p in obj["axis"])
        v = a1 - a0
        if float(np.hypot(*v)) < 1e-6:
            return u
        v = v / float(np.hypot(*v))
        d = np.array([-v[1], v[0]]) if kind in ACROSS_KINDS else v
        if float(to @ d) < 0:
            d = -d
    else:
        return u
    return d if float(d @ u) >= np.cos(np.radians(MAX_ENTRY_SNAP)) else u


#: objects a bolt crosses at a right angle to their long axis, and along whose axis it runs
ACROSS_KINDS = ("BAR", "RING", "FELLY", "RNUT")
ALONG_KINDS = ("SOCKET",)
#: an object less elongated than this has no axis to take the bolt's direction from
ENTRY_ELONGATION = 1.5


#: a bolt's neck end is narrower than its head end: the side of a contact whose third of the
#: region is at least this much wider than the opposite third is the head's
NECK_WIDE = 1.0
NECK_NARROW = 0.75


def _neck_ratio(pts, c, u) -> float:
    """Width of the third of ``pts`` farthest along ``u`` over the width of the nearest third
    (below 1: ``u`` points to the narrow end, a T's neck)."""
    t = (pts - c) @ u
    s = (pts - c) @ np.array([-u[1], u[0]])
    lo, hi = t.min(), t.max()
    span = max(hi - lo, 1e-6)
    far, near = s[t >= hi - span / 3], s[t <= lo + span / 3]
    if len(far) == 0 or len(near) == 0:
        return 1.0
    return float((np.ptp(far) + 1.0) / (np.ptp(near) + 1.0))


def _contact(lab, pts, other: int, radius: int):
    """The centre of the pixels of ``pts`` within ``radius`` of region ``other``, or None."""
    h, w = lab.shape
    xi = np.clip(pts[:, 0].astype(int), 0, w - 1)
    yi = np.clip(pts[:, 1].astype(int), 0, h - 1)
    x0, x1 = max(0, xi.min() - radius), min(w, xi.max() + radius + 1)
    y0, y1 = max(0, yi.min() - radius), min(h, yi.max() + radius + 1)
    near = cv2.dilate((lab[y0:y1, x0:x1] == other).astype(np.uint8),
                      np.ones((2 * radius + 1, 2 * radius + 1), np.uint8))
    sel = near[yi - y0, xi - x0].astype(bool)
    if sel.sum() < 2:
        return None
    return pts[sel].mean(axis=0)


def assemble_regions(raw, shape, refine_bolts: bool = False) -> dict:
    """Adjacency, clusters and the output dict from regions carrying ``_bbox``/``_mask``;
    with ``refine_bolts`` the axes of bolts in assemblies are refined from their contacts
    (:func:`refine_bolt_axes`; made for top views, where the contact is the neck's)."""
    h, w = shape[:2]
    lab = _label_image(raw, (h, w))
    pairs = adjacency(lab, raw, adjacency_radius((h, w)))
    objs = [r["id"] for r in raw if r["label"] != "SHADOW"]
    cl = clusters(objs, [p for p in pairs if p[0] in set(objs) and p[1] in set(objs)])
    neighbours = {r["id"]: [] for r in raw}
    for a, b in pairs:
        neighbours[a].append(b)
        neighbours[b].append(a)
    if refine_bolts:
        refine_bolt_axes(raw, lab, neighbours, adjacency_radius((h, w)))
    regions = []
    for r in raw:
        out = {k: v for k, v in r.items() if not k.startswith("_")}
        out["adjacent"] = sorted(neighbours[r["id"]])
        regions.append(out)
    cluster_of = {i: k for k, g in enumerate(cl) for i in g}
    for out in regions:
        out["cluster"] = cluster_of.get(out["id"])
    return {
        "format": "ernest-baufix-regions",
        "version": 1,
        "image": {"width": int(w), "height": int(h)},
        "regions": regions,
        "clusters": cl,
        "adjacency": [list(p) for p in pairs],
    }


def _checked_image(image) -> np.ndarray:
    from ernest.errors import InputError

    from .imageio import MAX_SIDE, MIN_SIDE
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 \
            or image.shape[2] != 3:
        raise InputError("expected an 8-bit BGR image (H x W x 3 array of uint8)")
    h, w = image.shape[:2]
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise InputError(f"image size {w}x{h} out of range ({MIN_SIDE}..{MAX_SIDE} pixels a side)")
    return np.ascontiguousarray(image)


#: the colours cubes come in (bolts too: a bolt in a cube of its colour)
CUBE_CLASSES = [4 + COLOUR_CLASSES.index(c) for c in P.KIND_COLOURS["CUBE"]]
#: a cube's region cut off at a neck: at least this solid, filling this much of its least
#: rectangle, and no more elongated than this (a square seen from above)
CUBE_SOLIDITY, CUBE_EXTENT, CUBE_ASPECT = 0.92, 0.82, 1.35
#: the neck cut: shorter than this fraction of the cube's side (a bolt's shaft is 7 mm, a
#: cube 26 mm), between two concavities at least this deep (fraction of the cube's side)
NECK_CUT, NECK_DEPTH = 0.6, 0.08


def _shape_of(mask):
    """(solidity, extent in the least rectangle, aspect, side) of a binary mask's outline
    (filled: holes count as the region's)."""
    cs, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not cs:
        return 0.0, 0.0, 99.0, 0.0
    c = max(cs, key=cv2.contourArea)
    area = float(cv2.contourArea(c)) + 0.5 * len(c)          # filled: a cube's hole counts
    hull = max(float(cv2.contourArea(cv2.convexHull(c))) + 0.5 * len(cv2.convexHull(c)), 1.0)
    (_, _), (rw, rh), _ = cv2.minAreaRect(c)
    rw, rh = rw + 1.0, rh + 1.0
    return area / hull, area / max(rw * rh, 1.0), max(rw, rh) / max(min(rw, rh), 1.0), float(np.sqrt(area))


def split_at_neck(comp, min_area: int) -> list:
    """A region of a cube's colour that is a cube and a bolt of its colour in one (the bolt's
    neck entering the cube, the outline between them blurred away) cut in two where the
    neck meets the cube: the cut between two deep concavities of the outline, short against
    the cube's side, that leaves a square, solid piece (the cube) and a piece of at least
    ``min_area`` (the bolt); the region kept whole otherwise, or if it is a cube already.

    >>> m = np.zeros((40, 60), bool); m[5:35, 5:35] = True       # a cube
    >>> m[16:24, 35:45] = True; m[8:32, 45:51] = True            # a bolt's neck and head
    >>> [p[1] for p in split_at_neck((4, (0, 0, 60, 40), m), 40)]
    [(5, 5, 30, 30), (37, 8, 14, 24)]
    """
    c, (x, y, w, h), mask = comp[:3]
    if len(comp) > 3 or mask.sum() < 4 * min_area:
        return [comp]
    sol, ext, asp, _ = _shape_of(mask)
    if sol >= CUBE_SOLIDITY and ext >= CUBE_EXTENT and asp <= CUBE_ASPECT:
        return [comp]
    m = np.pad(mask.astype(np.uint8), 1)
    cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outer = max(cs, key=cv2.contourArea)
    try:
        defects = cv2.convexityDefects(outer, cv2.convexHull(outer, returnPoints=False))
    except cv2.error:
        return [comp]
    if defects is None:
        return [comp]
    side0 = float(np.sqrt(mask.sum()))
    deep = [(int(outer[f][0][0]), int(outer[f][0][1])) for _, _, f, d in defects.reshape(-1, 4)
            if d / 256.0 >= max(2.0, NECK_DEPTH * side0)]
    best = None
    for i in range(len(deep)):
        for j in range(i + 1, len(deep)):
            a, b = np.asarray(deep[i], float), np.asarray(deep[j], float)
            cut = m.copy()
            cv2.line(cut, deep[i], deep[j], 0, 2)
            n, lab, stats, _ = cv2.connectedComponentsWithStats(cut, connectivity=4)
            if n < 3:
                continue
            order = sorted(range(1, n), key=lambda k: -stats[k, 4])[:2]
            big, small = (lab == order[0]), (lab == order[1])
            if small.sum() < min_area:
                continue
            sol, ext, asp, side = _shape_of(big)
            if float(np.hypot(*(a - b))) > NECK_CUT * side or sol < CUBE_SOLIDITY \
                    or ext < CUBE_EXTENT or asp > CUBE_ASPECT:
                continue
            if best is None or sol > best[0]:
                best = (sol, big, small)
    if best is None:
        return [comp]
    out = []
    for piece in best[1:]:
        piece = piece[1:-1, 1:-1] & mask
        ys, xs = np.nonzero(piece)
        x0, y0 = int(xs.min()), int(ys.min())
        out.append((c, (x + x0, y + y0, int(np.ptp(xs)) + 1, int(np.ptp(ys)) + 1),
                    piece[y0:ys.max() + 1, x0:xs.max() + 1]))
    return out


def split_necks(comps, min_area: int) -> list:
    """:func:`split_at_neck` on every region of a cube's colour."""
    out = []
    for comp in comps:
        out.extend(split_at_neck(comp, min_area) if comp[0] in CUBE_CLASSES and SPLIT_NECKS else [comp])
    return out


SPLIT_NECKS = True


def segment_colour(image: np.ndarray) -> dict:
    """The colour segmentation (steps 1–5 of the module docstring) of a BGR image."""
    image = _checked_image(image)
    h, w = image.shape[:2]
    norm = normalize_illumination(image)
    cls = classify_pixels(norm)
    min_area = max(12, int(round(40 * (w * h) / (640 * 480))))
    raw = []
    comps = merge_collinear(split_necks(components(cls, min_area), min_area),
                            4 + COLOUR_CLASSES.index("wood"), cls)
    # pieces of wood too small to be a bar count only as part of one (the end of a bar
    # beyond its last hole, cut off by the hole at small scales)
    comps = [c for c in comps if not (c[0] == WOOD and len(c) == 3 and c[2].sum() < min_area)]
    comps = drop_fragments(comps, cls.shape, min_area, min(FRAGMENT_RADIUS, adjacency_radius((h, w))), cls)
    if RIM_RESCUE:
        comps = rim_components(comps, cls, rim_colours(norm, cls), min_area)
    for c, bbox, mask, *bridged in comps:
        if c == SHADOW:
            f = shadow_features(mask, bbox[:2])
            raw.append({"id": 0, "label": "SHADOW", "color": None, "confidence": 0.8,
                        "alternatives": [], "polygon": f["polygon"], "center": _round(f["center"]),
                        "area": f["area"], "axis": _round(f["axis"]),
                        "features": {"area": f["area"], "elongation": round(f["elongation"], 3)},
                        "_bbox": bbox, "_mask": mask})
            continue
        colour = CLASS_NAMES[c] if c >= 4 else None
        f = region_features(bridged[0] if bridged else mask, bbox[:2])
        min_width = 1.0 if c in SMALL_CLASSES else SMALL_FACE_WIDTH \
            if c in SMALL_FACE_CLASSES and mask.sum() < min_area else 3.5
        if f["width"] < min_width:          # a sliver along an edge, not an object
            continue
        label, conf, alts = classify_region(colour if c >= 4 else CLASS_NAMES[c], f)
        raw.append(region_entry(label, colour, conf, alts, mask, bbox, features=f, min_width=min_width,
                                bolt_alternative=True))
    size_alternatives(raw)
    extend_cut_bars(raw, cls)
    raw.sort(key=lambda r: (r["_bbox"][1] + r["_bbox"][3] / 2, r["_bbox"][0] + r["_bbox"][2] / 2))
    for i, r in enumerate(raw):
        r["id"] = i + 1
    return assemble_regions(raw, (h, w), refine_bolts=True)


#: how far beyond a bar's end (in bar widths) the hole that cut the end off and the sliver of
#: wood around it may reach
CUT_END = 1.5
#: the band about a bar's axis (in bar widths either side) searched beyond its ends
CUT_BAND = 0.35
#: the most of that band before the sliver that may be neither the hole (dark, or its rim
#: read as shadow) nor wood
CUT_FOREIGN = 0.1


def cut_end(cls, taken, end, d, width: float) -> float:
    """How far beyond ``end`` (going along the unit vector ``d``) a bar reaches past a hole
    that cut its end off: the farthest pixel of wood, in no region, in a band about the axis
    within :data:`CUT_END` widths that lies beyond a dark pixel (the hole); 0 if there is none.

    At 0.9 px/mm a bar's hole (half its width across) and its blurred rim leave of the end
    beyond the last hole a sliver of a few wood pixels, too small to be a piece; without
    it the bar is half a pitch short, its holes drift and its count may be wrong.

    >>> cls = np.full((9, 40), BACKGROUND, np.uint8)
    >>> cls[2:7, 0:20] = WOOD; cls[3:6, 20:25] = DARK; cls[3:6, 25:27] = WOOD
    >>> taken = np.zeros(cls.shape, bool); taken[2:7, 0:20] = True
    >>> cut_end(cls, taken, np.array([19.0, 4.0]), np.array([1.0, 0.0]), 5.0)
    7.0
    >>> cls[3:6, 20:25] = BACKGROUND          # open table, then wood: not this bar's
    >>> cut_end(cls, taken, np.array([19.0, 4.0]), np.array([1.0, 0.0]), 5.0)
    0.0
    """
    h, w = cls.shape
    reach = CUT_END * width
    r = int(np.ceil(reach + width))
    x0, x1 = max(0, int(end[0]) - r), min(w, int(end[0]) + r + 1)
    y0, y1 = max(0, int(end[1]) - r), min(h, int(end[1]) + r + 1)
    if x0 >= x1 or y0 >= y1:
        return 0.0
    ys, xs = np.mgrid[y0:y1, x0:x1]
    t = (xs - end[0]) * d[0] + (ys - end[1]) * d[1]
    s = (xs - end[0]) * -d[1] + (ys - end[1]) * d[0]
    band = (t > 0) & (t <= reach) & (np.abs(s) <= CUT_BAND * width)
    c = cls[y0:y1, x0:x1]
    wood = band & (c == WOOD) & ~taken[y0:y1, x0:x1]
    if wood.sum() < 3:
        return 0.0
    dark_t = t[band & (c == DARK)]
    table_t = t[band & (c == BACKGROUND)]
    far = float(t[wood].max())
    if dark_t.size == 0 or dark_t.min() >= far:
        return 0.0
    if table_t.size and table_t.min() < far:
        return 0.0                      # open table between: another object's wood
    before = band & (t < far)
    foreign = before & (c != DARK) & (c != WOOD) & (c != SHADOW)
    if foreign.sum() > CUT_FOREIGN * before.sum():
        return 0.0                      # another part's colour between: its blurred outline
    other = t[band & (c == WOOD) & taken[y0:y1, x0:x1]]
    if other.size and other.min() < far + CUT_BAND * width:
        return 0.0                      # another bar's wood beside the sliver: its piece
    return far


def extend_cut_bars(raw, cls) -> None:
    """Bars whose end beyond the last hole the hole cut off (:func:`cut_end`) get their
    length back: the axis reaches to the sliver, and the holes (their number unchanged) are
    laid out again along it (the 8-per-image drawings at 0.9 px/mm: 22 % of the bars had an
    end short by about 12 mm)."""
    taken = np.zeros(cls.shape, bool)
    for r in raw:
        x, y, w, h = r["_bbox"]
        taken[y:y + h, x:x + w] |= r["_mask"]
    for r in raw:
        if r["label"] != "BAR":
            continue
        f = r["features"]
        a0, a1 = (np.asarray(p, float) for p in r["axis"])
        length = float(np.linalg.norm(a1 - a0))
        if length < 1.0:
            continue
        d = (a1 - a0) / length
        e0 = cut_end(cls, taken, a0, -d, float(f["width"]))
        e1 = cut_end(cls, taken, a1, d, float(f["width"]))
        if e0 == 0.0 and e1 == 0.0:
            continue
        a0, a1 = a0 - d * e0, a1 + d * e1
        axis = [[float(a0[0]), float(a0[1])], [float(a1[0]), float(a1[1])]]
        f["hole_positions"] = bar_holes(axis, f["bar_holes"])
        r["axis"] = _round(axis)


#: a bolt region smaller than this fraction of the image's typical bolt may be a rhomb-nut,
#: a rhomb-nut not smaller than it a bolt: every bolt head of the kit is the same size, and
#: a rhomb-nut's face is about half a bolt's
SIZE_DOUBT = 0.7
#: the probability the other reading then gets
SIZE_ALTERNATIVE = 0.4
#: an orange bolt smaller than this fraction of the typical bolt is read as a rhomb-nut first
#: (the bolt kept as the alternative): a bolt's head alone is larger (in the 8-per-image
#: drawings the smallest orange bolt was 0.54 of the typical one, 27 of 42 orange "bolts"
#: below 0.7 were rhomb-nuts, all those below 0.5)
SIZE_SWAP = 0.5
#: a bolt region longer than this many times its width shows its shaft (a loose bolt): not
#: a measure of the head's size (the knowledge base's ``max_free_shaft_ratio``)
FREE_SHAFT = 2.2


def size_alternatives(raw) -> None:
    """Where colour and shape cannot tell a bolt from a rhomb-nut (orange, a few dozen
    pixels at small scales), the size can: an orange bolt well below the median size of
    the image's sure bolts gets the rhomb-nut as an alternative, an orange rhomb-nut not
    well below it the bolt (so that the analysis tries both labelings, thesis 3.3.3)."""
    # the sure bolts that show a head and a neck ("T"), not a loose bolt's whole shaft
    sizes = [r["area"] for r in raw if r["label"] == "BOLT" and r["confidence"] >= 0.9
             and r["features"]["elongation"] < FREE_SHAFT]
    if len(sizes) < 3:
        return
    typical = float(np.median(sizes))
    other = {"BOLT": "RNUT", "RNUT": "BOLT"}
    for r in raw:
        alt = other.get(r["label"])
        if alt is None or r["color"] not in P.KIND_COLOURS[alt]:
            continue
        small = r["area"] < SIZE_DOUBT * typical
        if r["label"] == "BOLT" and r["area"] < SIZE_SWAP * typical:
            nut = region_entry(alt, r["color"], 1.0 - SIZE_ALTERNATIVE, [("BOLT", SIZE_ALTERNATIVE)],
                               r["_mask"], r["_bbox"], bolt_alternative=True)
            if nut is not None:
                r.clear()
                r.update(nut)
                continue
        if (r["label"] == "BOLT") != small or any(a == alt and p >= SIZE_ALTERNATIVE
                                                  for a, p in r["alternatives"]):
            continue
        # (an alternative the shape gave, but too unlikely for the analysis to try, is
        # raised to the size's)
        r["confidence"] = round(min(float(r["confidence"]), 1.0 - SIZE_ALTERNATIVE), 3)
        r["alternatives"] = sorted([[a, p] for a, p in r["alternatives"] if a != alt]
                                   + [[alt, SIZE_ALTERNATIVE]], key=lambda a: -a[1])
        if alt == "BOLT" and "direction" not in r["features"] and "_mask" in r:
            r["features"].update(bolt_geometry(region_features(r["_mask"], r["_bbox"][:2])))


FEATURE_KEYS = ("area", "filled_area", "perimeter", "length", "width", "elongation", "aspect",
                "solidity", "extent", "compactness", "hu", "holes", "end_widths", "taper",
                "skew_minor")


def region_entry(label, colour, conf, alts, mask, bbox, features=None, min_width: float = 3.5,
                 bolt_alternative: bool = False):
    """One region of the output (with the private ``_bbox`` and ``_mask`` that
    :func:`assemble_regions` needs) from its label, colour, confidence, ranked
    ``alternatives`` [(label, p)], pixel mask (bbox crop) and bbox (x, y, w, h); bars get
    their number of holes and hole positions, bolts head, tip and direction (with
    ``bolt_alternative`` also the regions with the bolt among their alternatives: a labeling
    that reads them as a bolt needs its axis). ``features`` are the shape features if
    already measured. None for a sliver (narrower than 3.5 px).
    """
    f = features if features is not None else region_features(mask, bbox[:2])
    if f["width"] < min_width:
        return None
    feats = {k: _round(f[k], 3) for k in FEATURE_KEYS}
    feats["hole_points"] = _round(f["hole_points"])
    axis = f["axis"]
    if label == "BAR":
        n = alts_holes(f)
        feats["bar_holes"] = n
        feats["hole_positions"] = bar_holes(f["axis"], n)
    if label == "BOLT":
        feats.update(bolt_geometry(f))
        axis = [feats["head"], feats["tip"]]
    elif bolt_alternative and any(a == "BOLT" for a, _ in alts):
        feats.update(bolt_geometry(f))
    return {
        "id": 0,
        "label": label,
        "color": colour,
        "confidence": round(float(conf), 3),
        "alternatives": [[a, round(float(p), 3)] for a, p in alts],
        "polygon": f["polygon"],
        "center": _round(f["center"]),
        "area": int(f["area"]),
        "axis": _round(axis),
        "features": feats,
        "_bbox": tuple(int(v) for v in bbox),
        "_mask": mask,
    }


def bolt_geometry(f) -> dict:
    """Head point, tip point and direction (head to tip) of a bolt region.

    A bolt lying free shows head and shaft (a nail: its principal axis is the bolt axis,
    the head at the wider end); a bolt in an assembly shows its head and a short neck (a
    "T" wider than long: the bolt axis is the minor axis, pointing to the side the neck
    sticks out, i.e. the side the distribution of the region is skewed to).
    """
    c = np.asarray(f["center"], float)
    a0, a1 = np.asarray(f["axis"][0], float), np.asarray(f["axis"][1], float)
    if f["taper"] >= 1.6 and f["elongation"] >= 2.0:
        w0, w1 = f["end_widths"]
        head_end, tip = (a0, a1) if w0 >= w1 else (a1, a0)
        d = (tip - head_end) / max(np.linalg.norm(tip - head_end), 1e-9)
        head = head_end + d * min(f["width"] * 0.25, np.linalg.norm(tip - head_end) / 2)
    else:
        m = np.asarray(f["minor"], float)
        lo, hi = f["extent_minor"]
        if f["skew_minor"] < 0:
            m, lo, hi = -m, -hi, -lo
        d = m
        head = c + d * lo * 0.5
        tip = c + d * hi
    return {"head": _round([float(head[0]), float(head[1])]),
            "tip": _round([float(tip[0]), float(tip[1])]),
            "direction": _round([float(d[0]), float(d[1])], 3)}


def border_points(polygon, point, direction) -> list:
    """Where the line through ``point`` along ``direction`` crosses the border of
    ``polygon``, ordered along the direction.

    Thesis 3.3.1: the mating features of a cube are where the lines of the bolts' objects
    meet the border of the cube's region (Fig. 3.18(a)).

    >>> square = [[0, 0], [10, 0], [10, 10], [0, 10]]
    >>> border_points(square, [-5, 5], [1, 0])
    [[0.0, 5.0], [10.0, 5.0]]
    """
    p = np.asarray(point, float)
    d = np.asarray(direction, float)
    d = d / max(np.linalg.norm(d), 1e-12)
    poly = np.asarray(polygon, float).reshape(-1, 2)
    hits = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        den = d[0] * -e[1] - d[1] * -e[0]
        if abs(den) < 1e-12:
            continue
        r = a - p
        t = (r[0] * -e[1] - r[1] * -e[0]) / den
        u = (d[0] * r[1] - d[1] * r[0]) / den
        if -1e-9 <= u <= 1 + 1e-9:
            hits.append(t)
    hits = sorted(set(round(t, 6) for t in hits))
    return [[round(float(v), 2) for v in p + t * d] for t in hits]


def alts_holes(f) -> int:
    """Number of holes of a bar region.

    The pitch in pixels comes from the bar's width (pitch = width x
    :data:`parts.BAR_PITCH` / :data:`parts.BAR_WIDTH`), refined by the spacing of the
    holes seen when there are two or more (each spacing is a whole number of pitches); the
    count is the kit's size (3, 5, 7) nearest to the length over the pitch among those
    not smaller than the number of holes seen.
    """
    L = f["length"]
    pitch = max(f["width"], 1.0) * P.BAR_PITCH / P.BAR_WIDTH
    pts = f.get("hole_points") or []
    if len(pts) >= 2:
        a0, a1 = np.asarray(f["axis"][0], float), np.asarray(f["axis"][1], float)
        d = (a1 - a0) / max(np.linalg.norm(a1 - a0), 1e-9)
        t = np.sort(np.asarray(pts, float) @ d)
        est = [gap / round(gap / pitch) for gap in np.diff(t) if round(gap / pitch) >= 1]
        if est:
            pitch = float(np.median(est))
    n = L / pitch
    sizes = [h for h in P.BAR_HOLES if h >= f["holes"]] or [max(P.BAR_HOLES)]
    return min(sizes, key=lambda h: (abs(h - n), h))
