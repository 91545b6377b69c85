"""Learned segmentation of camera images: a pixel classifier and regions from it.

A small fully convolutional network (``baufix_kb/models/photoseg.onnx``, trained by
``tools/train_photoseg.py`` on physically based renders of our own, run through OpenCV's
``cv2.dnn``) gives every pixel of the image, scaled to :data:`INPUT_SIZE`, two softmax
distributions: one over :data:`CLASSES` (the table, the seven kinds of part, and ``EDGE``,
the thin boundary where two parts meet) and one over the kit's :data:`COLOURS`.

:func:`regions_from_probabilities` turns them into instance regions: the connected
components of every part class (a cube's two or three faces are one class, so one region;
a bar's grain does not change its class), parts touching kept apart by the edge class and
by a watershed on the distance transform where one component holds two or more blobs of
the same class. Every region's label is the class of largest mean probability over its
pixels -- combined, where there is a crop classifier (:mod:`.partcrops`, packaged as
``photoparts.onnx``), with that classifier's opinion of the region's whole crop -- its
``confidence`` that probability, and its ``alternatives`` the runners-up; its colour
is the mean colour distribution, restricted to the colours the label's kind comes in
(:data:`parts.KIND_COLOURS`). Shape features, bar holes, bolt heads, adjacency and
clusters are those of :mod:`.segment` (``region_features`` and ``assemble_regions``).

Examples
--------
>>> CLASSES[:3], len(COLOURS)
(('table', 'BOLT', 'CUBE'), 8)
>>> import numpy as np
>>> m = np.zeros((6, 6), np.uint8); m[1:5, 1:3] = 1; m[1:5, 3:5] = 2
>>> cls, col = label_targets(m, [{"id": 1, "label": "CUBE", "color": "red"},
...                              {"id": 2, "label": "BAR", "color": "wood"}])
>>> cls[2].tolist()
[0, 2, 8, 8, 3, 0]
>>> col[2].tolist()
[255, 0, 0, 7, 7, 255]
"""
from __future__ import annotations

import os

import cv2
import numpy as np

from . import partcrops
from . import parts as P

#: pixel classes of the network's first head
CLASSES = ("table", "BOLT", "CUBE", "BAR", "RNUT", "RING", "FELLY", "SOCKET", "EDGE")
EDGE = CLASSES.index("EDGE")
PART_CLASSES = CLASSES[1:EDGE]
#: colours of the second head (the kit's colours, wood and ivory)
COLOURS = ("red", "orange", "yellow", "green", "blue", "purple", "ivory", "wood")
#: (width, height) the network sees: images are scaled to this size (a 640×480 image by one
#: half), trained on renders of this size
INPUT_SIZE = (320, 240)
MODEL_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "models", "photoseg.onnx")
IGNORE = 255
#: an image whose mean probability of "flat drawing" (:meth:`PhotoSegmenter.domain`)
#: exceeds this goes to the colour segmenter (below the middle, as a flat drawing read as a
#: photo loses more than the other way round)
FLAT_THRESHOLD = 0.3
#: the size the domain head decides at (half the pixels of :data:`INPUT_SIZE`). Measured on
#: 134 photo renders and photographs and 149 fresh flat drawings (1-12 bolts, up to 8 per
#: image, every difficulty): at 224×168 the photos reach at most 0.10 and the drawings are
#: at least 0.92; at :data:`INPUT_SIZE` one held-out photo render reached 0.39, over the
#: threshold; at 160×120 a drawing came down to 0.41
DOMAIN_SIZE = (224, 168)
#: an edge blob the part classes read as one class becomes a part of its own from this share
#: of the fragment size (:func:`_edge_slivers`); 0 turns it off
SLIVER_RATIO = 0.25
#: touching fragments of one colour with different labels are joined when one of them is
#: less sure of its label than this (:func:`_merge_unsure`); 0 turns it off. Off: at 0.6
#: it gained 3 points of parts labelled on the val split, but lost 2 on the held-out seeds
#: and 2.5 on the reference photos (docs/vision.md)
MERGE_CONF = 0.0
#: touching instances are one part read as two (a bolt head half "bolt", half "cube") when the
#: network's ``EDGE`` probability along their common border is below this on average and
#: their colour distributions agree (:func:`_merge_by_boundary`); 0 turns it off. 0.1 since
#: the eighth round's model (tuning sets, parts labelled: eval test 80.4 -> 81.0 %, reference
#: 77.5 -> 80.0 %, through the reader 268 -> 271 of 322; 0.2 was set with the third round's)
BOUNDARY_EDGE = 0.1
#: ... and the Bhattacharyya coefficient of their mean colour distributions is at least this
BOUNDARY_COLOUR = 0.9
#: the image's own hue splits a region that holds two parts of different colours (a blue
#: bolt head inside the region of the green cube it enters: the network gives both the
#: cube's class and colour) where its saturated pixels form two hue peaks at least this far
#: apart (OpenCV hue, 0-180) with a valley between (:func:`_split_by_hue`); 0 turns it off
HUE_SPLIT = 15
#: the kit's colours as hue (OpenCV, 0-180), medians over training renders (train cache,
#: saturated pixels of each truth part): for the colour of a part split off by hue
KIT_HUES = {"red": 0.7, "orange": 6.0, "yellow": 22.0, "green": 60.0, "blue": 117.0, "purple": 144.0}
#: a region's class distribution (mean over its pixels) is softened by this temperature
#: before its label, confidence and alternatives are read off it: the net is often
#: confidently wrong (a bolt head read as a cube at 0.8), and the detector's labelings only
#: try alternatives of at least half the top score (``detect._options``)
TEMPERATURE = 1.0
#: test-time augmentation: the mean of the image's and its mirror image's distributions
#: (off: with the packaged ensemble it gained nothing measurable and doubles the time)
FLIP = False
#: a region's kind distribution with the crop classifier (partcrops): the weighted
#: geometric mean of both opinions, pixels^(1 - w) · crop^w, softened by the temperature
#: (to the power 1/T). Both are confidently wrong at times; on the test and table sets
#: (467 regions) w = 0.5, T = 2 gave the most right labels (86.3 %, pixels alone 73.2 %)
#: and kept the true label within half the top score (what the detector's labelings try,
#: ``detect._options``) most often: 97.4 %, pixels alone 93.6 %, the plain product 89.3 %
PART_WEIGHT = 0.5
PART_TEMPERATURE = 2.0
#: a model may carry an instance head after the domain logits (Panoptic-DeepLab's centre
#: and offset targets, :func:`instance_targets`): a centre heat map and, per part pixel, the
#: offset (dy, dx) to the centre of its part, in output-grid pixels divided by this
OFFSET_SCALE = 16.0
#: the centre heat map's Gaussian (output-grid pixels)
CENTRE_SIGMA = 2.0
INSTANCE_CHANNELS = 3
#: the least centre heat of a peak that may take part of a region (:func:`_split_by_centres`);
#: 0 turns the split and the join (:func:`_join_by_centres`) off. Off: on the tuning renders
#: at 0.3 it halved the regions holding two bars (with the split of bars alone) but labelled
#: fewer parts (test split 81.6 -> 79.2 %) and recovered no more assemblies (docs/vision.md)
CENTRE_MIN = 0.0
#: two pieces of a bar or bolt region stay one when together they are less than this many
#: times as wide as the wider piece (:func:`_end_to_end`)
CENTRE_WIDTH = 1.5
#: pieces of one part are joined when their votes point to one spot within this many grid
#: pixels (:func:`_join_by_centres`); 0 turns it off
CENTRE_JOIN = 2.5
#: ... when they are at most this share of the image's smaller side apart (the width of a
#: bolt head in front of a bar)
JOIN_GAP = 0.04
#: the least area of a region (pixels of a 640×480 image, scaled by the image's area; the
#: instances below it are still used while regions form). Smaller ones were spurious on the
#: tuning renders: the 3 regions of 36 images it leaves out (60 to 150) were the main region
#: of no part, and one of them made its assembly fail (3 -> 4 of 42 recovered; held out 5 -> 7
#: of 50, the same parts labelled)
MIN_REGION_AREA = 150


def label_targets(mask: np.ndarray, parts: list, edges: bool = True):
    """Training targets from an instance mask: (class map, colour map), uint8.

    ``parts`` are truth entries (``id``, ``label``, ``color``). Pixels of a part next to a
    pixel of another part (4-neighbourhood) are ``EDGE`` when ``edges``; the colour map is
    :data:`IGNORE` on the table.
    """
    lut_c = np.zeros(256, np.uint8)
    lut_k = np.full(256, IGNORE, np.uint8)
    for p in parts:
        pid = int(p["id"])
        if 0 < pid < 256:
            lut_c[pid] = CLASSES.index(p["label"]) if p["label"] in CLASSES else 0
            lut_k[pid] = COLOURS.index(p["color"]) if p.get("color") in COLOURS else IGNORE
    m = np.asarray(mask, np.uint8)
    cls = lut_c[m]
    col = lut_k[m]
    col[cls == 0] = IGNORE
    if edges:
        e = np.zeros(m.shape, bool)
        for a, b in ((m[:, :-1], m[:, 1:]), (m[:-1, :], m[1:, :])):
            d = (a != b) & (a > 0) & (b > 0)
            if a.shape[1] != m.shape[1]:
                e[:, :-1] |= d
                e[:, 1:] |= d
            else:
                e[:-1, :] |= d
                e[1:, :] |= d
        cls = cls.copy()
        cls[e & (cls > 0)] = EDGE
    return cls, col


def instance_targets(mask: np.ndarray, sigma: float = CENTRE_SIGMA):
    """Targets of the instance head from an instance mask: (centre heat map H×W, offsets
    2×H×W, part pixels H×W bool). Every part's centre is the mean of its pixels in
    ``mask`` (so the pieces of a part cut in two by another one point to one centre); the
    heat map is the maximum over parts of a Gaussian of ``sigma`` around it, and a part
    pixel's offsets are (centre - pixel) / :data:`OFFSET_SCALE`.

    >>> m = np.zeros((5, 9), np.uint8); m[1:4, 0:3] = 1; m[1:4, 4:9] = 2
    >>> heat, off, fg = instance_targets(m, sigma=1.0)
    >>> [int(v) for v in np.argwhere(heat == 1).ravel()]
    [2, 1, 2, 6]
    >>> round(float(off[1, 2, 8] * OFFSET_SCALE), 1), int(fg.sum())
    (-2.0, 24)
    """
    m = np.asarray(mask)
    H, W = m.shape
    heat = np.zeros((H, W), np.float32)
    off = np.zeros((2, H, W), np.float32)
    fg = m > 0
    ys, xs = np.nonzero(fg)
    if not len(ys):
        return heat, off, fg
    ids = m[ys, xs].astype(np.int64)
    cnt = np.maximum(np.bincount(ids), 1)
    cy = np.bincount(ids, weights=ys) / cnt
    cx = np.bincount(ids, weights=xs) / cnt
    off[0, ys, xs] = (cy[ids] - ys) / OFFSET_SCALE
    off[1, ys, xs] = (cx[ids] - xs) / OFFSET_SCALE
    yy = np.arange(H, dtype=np.float32)[:, None]
    xx = np.arange(W, dtype=np.float32)[None, :]
    for i in np.unique(ids):
        g = np.exp(-((yy - cy[i]) ** 2 + (xx - cx[i]) ** 2) / (2.0 * sigma * sigma))
        np.maximum(heat, g.astype(np.float32), out=heat)
    return heat, off, fg


class PhotoSegmenter:
    """The network (ONNX, OpenCV ``cv2.dnn``) and the regions built from its output.

    ``PhotoSegmenter(path)`` loads the model once; :meth:`probabilities` gives the class,
    colour and domain distributions, :meth:`segment` the ``regions.json`` dict.
    """

    def __init__(self, path: str = MODEL_PATH, parts_path: str | None = partcrops.MODEL_PATH):
        from ernest.errors import UsageError
        if not os.path.exists(path):
            raise UsageError(f"{path}: no photo segmentation model (train it with "
                             "tools/train_photoseg.py)")
        self.path = path
        self.net = cv2.dnn.readNetFromONNX(path)
        # the crop classifier (partcrops), where there is one: None reads kinds by pixels only
        self.parts = partcrops.PartClassifier(parts_path) if parts_path and \
            os.path.exists(parts_path) else None

    def probabilities(self, image: np.ndarray, flip: bool = FLIP):
        """(class probabilities K×h×w, colour probabilities C×h×w, P(flat drawing)) on
        the network's output grid (half the size of the scaled input). With ``flip`` the
        network also sees the mirrored image (one batch of two) and the distributions are
        the mean of both (test-time augmentation: fewer isolated misreadings)."""
        return self.outputs(image, flip)[:3]

    def outputs(self, image: np.ndarray, flip: bool = FLIP):
        """:meth:`probabilities` and the instance head's output, where the model has one
        (else None): 3×h×w, the centre heat map and the offsets (dy, dx) to a pixel's centre
        in grid pixels (:func:`instance_targets`)."""
        small = _scaled(image, INPUT_SIZE)
        batch = [small, np.ascontiguousarray(small[:, ::-1])] if flip else [small]
        self.net.setInput(cv2.dnn.blobFromImages(batch))
        outs = self.net.forward()
        nk, nc = len(CLASSES), len(COLOURS)
        nb = nk + nc + 2
        cps, kps, fls, cts = [], [], [], []
        for i, out in enumerate(outs):
            if i == 1:
                out = out[:, :, ::-1]
            cps.append(_softmax(out[:nk]))
            kps.append(_softmax(out[nk:nk + nc]))
            fls.append(float(_softmax(out[nk + nc:nb])[1].mean()))
            if out.shape[0] >= nb + INSTANCE_CHANNELS:
                c = out[nb:nb + INSTANCE_CHANNELS] * np.array([1.0, OFFSET_SCALE, OFFSET_SCALE],
                                                              np.float32)[:, None, None]
                if i == 1:
                    c[2] = -c[2]
                cts.append(c)
        centres = None if not cts else cts[0] if len(cts) == 1 else (cts[0] + cts[1]) * 0.5
        if len(cps) == 1:
            return cps[0], kps[0], fls[0], centres
        return ((cps[0] + cps[1]) * 0.5, (kps[0] + kps[1]) * 0.5, 0.5 * (fls[0] + fls[1]), centres)

    def domain(self, image: np.ndarray) -> float:
        """P(flat drawing) of ``image`` from the network's domain head on the image scaled
        to :data:`DOMAIN_SIZE` (half the pixels: the switch between the segmenters costs
        about half the full pass, and it separates better, see :data:`DOMAIN_SIZE`)."""
        self.net.setInput(cv2.dnn.blobFromImages([_scaled(image, DOMAIN_SIZE)]))
        out = self.net.forward()[0]
        nk = len(CLASSES) + len(COLOURS)
        return float(_softmax(out[nk:nk + 2])[1].mean())     # not the instance head after it

    def segment(self, image: np.ndarray, return_classes: bool = False):
        """The ``regions.json`` dict of a camera image (and, with ``return_classes``, the
        class index of every pixel by the label of its region, 0 outside regions)."""
        cp, kp, _, centres = self.outputs(image)
        return self.regions(cp, kp, image, return_classes, centres)

    def regions(self, cp: np.ndarray, kp: np.ndarray, image: np.ndarray,
                return_classes: bool = False, centres: np.ndarray | None = None):
        """The ``regions.json`` dict of ``image`` from its :meth:`outputs`, with this
        segmenter's crop classifier."""
        return regions_from_probabilities(cp, kp, image.shape[:2], return_classes, image=image,
                                          part_classifier=self.parts, centres=centres)


def _scaled(image: np.ndarray, size) -> np.ndarray:
    """``image`` resized to about ``size`` (W, H) pixels in all, its sides multiples of 16."""
    h, w = image.shape[:2]
    s = np.sqrt(size[0] * size[1] / float(w * h))
    nw = max(32, int(round(w * s / 16)) * 16)
    nh = max(32, int(round(h * s / 16)) * 16)
    return cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)


def _softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=0, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=0, keepdims=True)


_DEFAULT = None


def default_segmenter() -> PhotoSegmenter:
    """The packaged model, loaded once per process."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = PhotoSegmenter(MODEL_PATH)
    return _DEFAULT


def _upsample(p: np.ndarray, shape) -> np.ndarray:
    """K×h×w probabilities resized (bilinear) to K×H×W."""
    h, w = shape
    chans = [cv2.resize(np.ascontiguousarray(c), (w, h), interpolation=cv2.INTER_LINEAR) for c in p]
    return np.stack(chans)


def _absorb_fragments(lab: np.ndarray, n: int, min_keep: int, enclosed: float = 0.6,
                      ratio: float = 2.0) -> np.ndarray:
    """Merge fragments into the part they belong to: a component smaller than
    ``min_keep`` pixels, or one at most half the size of a neighbour it shares more than
    ``enclosed`` of its outline with (an island of one class inside a part of another, with
    no edge or table between: a highlight, a shaded face), goes to the neighbour it shares
    the longest border with. Small components with no neighbour are dropped."""
    if n <= 1:
        return lab
    areas = np.bincount(lab.ravel(), minlength=n)
    pairs, outline = [], np.zeros(n, np.int64)
    for a, b in ((lab[:, :-1], lab[:, 1:]), (lab[:-1, :], lab[1:, :])):
        diff = a != b
        outline += np.bincount(a[diff], minlength=n) + np.bincount(b[diff], minlength=n)
        sel = diff & (a > 0) & (b > 0)
        pairs.append(np.stack([a[sel], b[sel]], axis=1))
    pairs = np.concatenate(pairs).astype(np.int64)
    pairs = np.concatenate([pairs, pairs[:, ::-1]])
    code = pairs[:, 0] * n + pairs[:, 1]
    uniq, cnt = np.unique(code, return_counts=True)
    border = {}
    for c, k in zip(uniq, cnt):
        border.setdefault(int(c // n), []).append((int(k), -int(c % n)))
    target = np.arange(n)
    for i in sorted(range(1, n), key=lambda i: (areas[i], i)):
        cands = [(k, -j) for k, j in border.get(i, []) if areas[-j] >= areas[i]]
        if areas[i] < min_keep:
            target[i] = max(cands)[1] if cands else 0
            continue
        cands = [(k, j) for k, j in cands if areas[j] >= ratio * areas[i]]
        if cands:
            k, j = max(cands)
            if k >= enclosed * outline[i]:
                target[i] = j
    for _ in range(6):                     # resolve chains (a fragment given to a fragment)
        target = target[target]
    return target[lab]


def kind_colour(label: str, pcol: np.ndarray) -> str:
    """The colour of largest probability in ``pcol`` (over :data:`COLOURS`) among the
    colours parts of kind ``label`` come in.

    >>> pcol = np.zeros(len(COLOURS)); pcol[COLOURS.index("orange")] = .6; pcol[0] = .3
    >>> kind_colour("BOLT", pcol), kind_colour("CUBE", pcol), kind_colour("BAR", pcol)
    ('orange', 'red', 'wood')
    """
    kinds = P.KIND_COLOURS.get(label, COLOURS)
    return max(kinds, key=lambda c: (float(pcol[COLOURS.index(c)]) if c in COLOURS else -1.0))


def _edge_slivers(part_cls: np.ndarray, cls: np.ndarray, inst: np.ndarray, info: list, n: int,
                  min_px: int) -> int:
    """A part seen only as a thin sliver next to other parts (a bolt's head behind a cube,
    the end of a shaft) is all ``EDGE`` to the network. Every 8-connected blob of edge
    pixels (``cls``) that the part classes (``part_cls``, the argmax over them) give one
    class, at least ``min_px`` pixels, not touching an instance (``inst``) of that class,
    becomes an instance of its own (edge strips between two parts touch their parts).
    ``info[i - 1]`` is the class of instance ``i``; ``inst`` and ``info`` are updated in
    place; returns the new instance count + 1.

    >>> cls = np.zeros((8, 12), np.uint8); cls[1:7, 1:5] = 2; cls[1:7, 5:8] = EDGE
    >>> part = np.full((8, 12), 2, np.uint8); part[1:7, 6:8] = 1   # a bolt sliver
    >>> inst = np.zeros((8, 12), np.int32); inst[1:7, 1:5] = 1
    >>> info = [2]
    >>> _edge_slivers(part, cls, inst, info, 2, 6), info
    (3, [2, 1])
    >>> inst[3].tolist()
    [0, 1, 1, 1, 1, 0, 2, 2, 0, 0, 0, 0]
    """
    edge = cls == EDGE
    if not edge.any():
        return n
    kernel = np.ones((3, 3), np.uint8)
    cls_of = np.asarray([0] + list(info), np.int32)
    for k in range(1, EDGE):
        m = (edge & (part_cls == k)).astype(np.uint8)
        if int(m.sum()) < min_px:
            continue
        cnt, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        for j in range(1, cnt):
            x, y, w, h, area = (int(v) for v in stats[j])
            if area < min_px:
                continue
            y0, x0 = max(0, y - 1), max(0, x - 1)
            y1, x1 = min(cls.shape[0], y + h + 1), min(cls.shape[1], x + w + 1)
            blob = lab[y0:y1, x0:x1] == j
            ring = cv2.dilate(blob.astype(np.uint8), kernel).astype(bool) & ~blob
            near = inst[y0:y1, x0:x1][ring]
            if np.any(cls_of[near[near > 0]] == k):
                continue                  # an edge strip of a part of this class
            inst[y0:y1, x0:x1][blob] = n
            info.append(k)
            cls_of = np.append(cls_of, k)
            n += 1
    return n


def _merge_unsure(inst: np.ndarray, small_inst: np.ndarray, cp: np.ndarray, kp: np.ndarray,
                  max_conf: float, min_contact: float = 0.2) -> np.ndarray:
    """Join touching fragments of one part: two instances that touch directly (no edge or
    table pixel between), have the same most likely colour and different labels, at least
    one of them unsure (label confidence below ``max_conf``), sharing at least
    ``min_contact`` of the smaller one's outline, are one part read as two (a bolt head
    half "cube", half "bolt"). ``small_inst`` is ``inst`` on the grid of ``cp``/``kp``
    (class and colour probabilities); returns the new instance map.

    >>> cp = np.zeros((len(CLASSES), 4, 8), np.float32); kp = np.zeros((len(COLOURS), 4, 8), np.float32)
    >>> cp[CLASSES.index("CUBE"), :, :4] = .5; cp[CLASSES.index("BOLT"), :, :4] = .4
    >>> cp[CLASSES.index("BOLT"), :, 4:] = .5; cp[CLASSES.index("CUBE"), :, 4:] = .4
    >>> kp[0] = 1                                      # all red
    >>> inst = np.zeros((4, 8), np.int32); inst[:, :4] = 1; inst[:, 4:] = 2
    >>> _merge_unsure(inst, inst, cp, kp, 0.6)[0].tolist()
    [1, 1, 1, 1, 1, 1, 1, 1]
    >>> kp[0, :, 4:] = 0; kp[3, :, 4:] = 1                # the right one green: two parts
    >>> _merge_unsure(inst, inst, cp, kp, 0.6)[0].tolist()
    [1, 1, 1, 1, 2, 2, 2, 2]
    """
    n = int(inst.max()) + 1
    if n <= 2 or max_conf <= 0:
        return inst
    flat = small_inst.ravel()
    cnt = np.bincount(flat, minlength=n).astype(np.float64)
    pk = list(range(1, EDGE))
    pcs = np.stack([np.bincount(flat, weights=cp[k].ravel(), minlength=n) for k in pk])
    cols = np.stack([np.bincount(flat, weights=kp[c].ravel(), minlength=n) for c in range(kp.shape[0])])
    tot = np.maximum(pcs.sum(axis=0), 1e-9)
    conf = pcs.max(axis=0) / tot
    top = pcs.argmax(axis=0)
    colour = cols.argmax(axis=0)
    outline, codes, _ = _borders(inst, n)
    if not len(codes):
        return inst
    code, contact = np.unique(codes, return_counts=True)
    joined = []
    for c, k in zip(code.tolist(), contact.tolist()):
        a, b = c // n, c % n
        if cnt[a] == 0 or cnt[b] == 0 or top[a] == top[b] or colour[a] != colour[b]:
            continue
        if min(conf[a], conf[b]) >= max_conf or k < min_contact * min(outline[a], outline[b]):
            continue
        joined.append((a, b))
    return _joined(n, joined)[inst]


def _borders(inst: np.ndarray, n: int, edge: np.ndarray | None = None):
    """The borders of the instances of ``inst`` (``n`` ids, 0 the background): per instance
    the pixel sides on its outline (next to another id, the background's too), and per pair of 4-neighbour
    pixels of two instances the code ``lo * n + hi`` of the pair -- with the larger
    ``edge`` probability of the two pixels where ``edge`` is given.

    >>> inst = np.array([[1, 1, 2], [0, 2, 2]])
    >>> outline, codes, _ = _borders(inst, 3)
    >>> outline.tolist(), codes.tolist()
    ([2, 3, 3], [5, 5])
    """
    outline = np.zeros(n, np.int64)
    codes, weights = [], []
    for da, db in (((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
                   ((slice(None, -1), slice(None)), (slice(1, None), slice(None)))):
        a, b = inst[da], inst[db]
        diff = a != b
        outline += np.bincount(a[diff], minlength=n) + np.bincount(b[diff], minlength=n)
        sel = diff & (a > 0) & (b > 0)
        lo, hi = np.minimum(a[sel], b[sel]).astype(np.int64), np.maximum(a[sel], b[sel]).astype(np.int64)
        codes.append(lo * n + hi)
        if edge is not None:
            weights.append(np.maximum(edge[da][sel], edge[db][sel]).astype(np.float64))
    return outline, np.concatenate(codes), np.concatenate(weights) if edge is not None else None


def _joined(n: int, pairs) -> np.ndarray:
    """Per id of ``n``, the least id it is joined to through ``pairs`` (connected components).

    >>> _joined(5, [(3, 1), (4, 3)]).tolist()
    [0, 1, 2, 1, 1]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    if not pairs:
        return np.arange(n)
    a, b = np.array(pairs).T
    _, comp = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)), directed=False)
    least = np.full(n, n)
    np.minimum.at(least, comp, np.arange(n))
    return least[comp]


def _merge_by_boundary(inst: np.ndarray, small_inst: np.ndarray, edge: np.ndarray,
                       kp: np.ndarray, max_edge: float, min_colour: float,
                       min_contact: float = 0.1) -> np.ndarray:
    """Join instances that are fragments of one part: two instances that touch (4-neighbours
    in ``inst``), where the network's ``EDGE`` probability (``edge``, on the grid of
    ``inst``) along their common border is below ``max_edge`` on average -- the net sees no
    boundary between two parts there -- and whose mean colour distributions (``kp`` on the
    grid of ``small_inst``) have a Bhattacharyya coefficient of at least ``min_colour``, over
    a border of at least ``min_contact`` of the smaller one's outline. Pairs are joined
    weakest border first (union-find); the label is then voted over the union. Returns the
    new instance map.

    >>> inst = np.zeros((4, 8), np.int32); inst[:, :4] = 1; inst[:, 4:] = 2
    >>> edge = np.zeros((4, 8), np.float32)
    >>> kp = np.zeros((len(COLOURS), 4, 8), np.float32); kp[0] = 1      # all red
    >>> _merge_by_boundary(inst, inst, edge, kp, 0.3, 0.8)[0].tolist()
    [1, 1, 1, 1, 1, 1, 1, 1]
    >>> edge[:, 3:5] = 0.9                                # the net sees a boundary
    >>> _merge_by_boundary(inst, inst, edge, kp, 0.3, 0.8)[0].tolist()
    [1, 1, 1, 1, 2, 2, 2, 2]
    >>> edge[:] = 0; kp[0, :, 4:] = 0; kp[3, :, 4:] = 1      # the right one green
    >>> _merge_by_boundary(inst, inst, edge, kp, 0.3, 0.8)[0].tolist()
    [1, 1, 1, 1, 2, 2, 2, 2]
    """
    n = int(inst.max()) + 1
    if n <= 2 or max_edge <= 0:
        return inst
    outline, code, weight = _borders(inst, n, edge)
    if not len(code):
        return inst
    uniq, inv, contact = np.unique(code, return_inverse=True, return_counts=True)
    mean_edge = np.bincount(inv, weights=weight) / contact
    flat = small_inst.ravel()
    cnt = np.maximum(np.bincount(flat, minlength=n).astype(np.float64), 1e-9)
    cols = np.stack([np.bincount(flat, weights=kp[c].ravel(), minlength=n) for c in range(kp.shape[0])])
    cols = cols / np.maximum(cols.sum(axis=0, keepdims=True), 1e-9)
    joined = []
    for j in range(len(uniq)):
        if mean_edge[j] >= max_edge:
            continue
        a, b = int(uniq[j] // n), int(uniq[j] % n)
        if cnt[a] < 1 or cnt[b] < 1:
            continue
        if contact[j] < min_contact * min(outline[a], outline[b]):
            continue
        if float(np.sqrt(cols[:, a] * cols[:, b]).sum()) < min_colour:
            continue
        joined.append((a, b))
    return _joined(n, joined)[inst]


def _centre_peaks(heat: np.ndarray, min_heat: float) -> np.ndarray:
    """(row, column) of the local maxima (3×3) of the centre heat map of at least
    ``min_heat``, as float32 P×2.

    >>> h = np.zeros((5, 7), np.float32); h[1, 1] = 0.9; h[3, 5] = 0.5; h[3, 4] = 0.4
    >>> _centre_peaks(h, 0.3).tolist()
    [[1.0, 1.0], [3.0, 5.0]]
    """
    mx = cv2.dilate(heat, np.ones((3, 3), np.uint8))
    ys, xs = np.nonzero((heat >= mx) & (heat >= min_heat))
    return np.stack([ys, xs], 1).astype(np.float32)


def _vote_peak(vy: np.ndarray, vx: np.ndarray, sigma: float = 1.5):
    """Where the votes (grid coordinates) of one instance pile up most: the maximum of their
    histogram (one bin per grid pixel) smoothed by a Gaussian of ``sigma``, as (row, column).

    >>> vy = np.r_[np.full(50, 3.0), np.full(40, 3.0)]; vx = np.r_[np.full(50, 2.0), np.full(40, 12.0)]
    >>> _vote_peak(vy, vx)
    (3.0, 2.0)
    """
    pad = int(np.ceil(3 * sigma)) + 1
    y0, x0 = int(np.floor(vy.min())) - pad, int(np.floor(vx.min())) - pad
    h, w = int(np.ceil(vy.max())) - y0 + pad + 1, int(np.ceil(vx.max())) - x0 + pad + 1
    acc = np.zeros((h, w), np.float32)
    np.add.at(acc, (np.rint(vy).astype(int) - y0, np.rint(vx).astype(int) - x0), 1.0)
    y, x = np.unravel_index(int(np.argmax(cv2.GaussianBlur(acc, (0, 0), sigma))), acc.shape)
    return float(y + y0), float(x + x0)


def _main_class(cls: np.ndarray, ys, xs) -> int:
    """The part class most of the pixels (ys, xs) have in the class map ``cls``."""
    counts = np.bincount(cls[ys, xs], minlength=len(CLASSES))
    return int(np.argmax(counts[1:EDGE])) + 1


def _width(ys, xs) -> float:
    """The shorter side of the least-area rectangle around the pixels (ys, xs)."""
    if len(ys) < 3:
        return 1.0
    (_, _), (a, b), _ = cv2.minAreaRect(np.stack([xs, ys], 1).astype(np.float32))
    return float(min(a, b)) + 1.0


def _end_to_end(ys, xs, near, ratio: float) -> np.ndarray:
    """``near`` (each pixel's centre) with the pieces of two centres joined when, together,
    they are less than ``ratio`` times as wide as the wider of them (the least-area
    rectangle's short side): a bar cut across, not two bars side by side or crossing.

    >>> ys, xs = np.mgrid[0:4, 0:20]; ys, xs = ys.ravel(), xs.ravel()
    >>> sorted(set(_end_to_end(ys, xs, (xs >= 10).astype(int), 1.5).tolist()))   # across
    [0]
    >>> sorted(set(_end_to_end(ys, xs, (ys >= 2).astype(int), 1.5).tolist()))    # side by side
    [0, 1]
    """
    labels = sorted(set(near.tolist()))
    pairs = []
    for i, a in enumerate(labels):
        for b in labels[i + 1:]:
            sa, sb = near == a, near == b
            both = sa | sb
            if _width(ys[both], xs[both]) < ratio * max(_width(ys[sa], xs[sa]), _width(ys[sb], xs[sb])):
                pairs.append((a, b))
    return _joined(max(labels) + 1, pairs)[near] if pairs else near


def _instance_votes(inst, centres):
    """Per instance id: (pixel rows, pixel columns, vote rows, vote columns), the votes in
    grid coordinates (each pixel's position plus its offset, sampled bilinearly)."""
    from scipy.ndimage import find_objects
    H, W = inst.shape
    sy, sx = centres.shape[1] / H, centres.shape[2] / W
    dy, dx = np.ascontiguousarray(centres[1]), np.ascontiguousarray(centres[2])
    out = {}
    for k, sl in enumerate(find_objects(inst)):
        if sl is None:
            continue
        ys, xs = np.nonzero(inst[sl] == k + 1)
        ys, xs = ys + sl[0].start, xs + sl[1].start
        gy = ((ys + 0.5) * sy - 0.5).astype(np.float32)[None]
        gx = ((xs + 0.5) * sx - 0.5).astype(np.float32)[None]
        vy = gy[0] + cv2.remap(dy, gx, gy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]
        vx = gx[0] + cv2.remap(dx, gx, gy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]
        out[k + 1] = (ys, xs, vy, vx)
    return out


def _join_by_centres(inst: np.ndarray, centres: np.ndarray, cls: np.ndarray, min_area: int,
                     radius: float, gap: int = 8, support: float = 0.5) -> np.ndarray:
    """Instances joined that are pieces of one part: most of each one's votes pile up
    within ``radius`` grid pixels of one point (:func:`_vote_peak`), the two points are
    within ``radius`` of each other, and the instances are at most ``gap`` pixels apart (a
    rhomb-nut's two faces, a bar on both sides of the bolt head in front of it). Two bar
    pieces are joined only end to end (:func:`_end_to_end`): bars crossing at their middle
    holes point to one centre too.

    >>> inst = np.zeros((8, 24), np.int32); inst[2:6, 1:9] = 1; inst[2:6, 13:21] = 2
    >>> c = np.zeros((3, 8, 24), np.float32); c[2] = 11 - np.arange(24)   # all to column 11
    >>> cls = np.where(inst > 0, CLASSES.index("BAR"), 0).astype(np.uint8)
    >>> np.unique(_join_by_centres(inst, c, cls, 4, 2.5)).tolist()
    [0, 1]
    """
    votes = _instance_votes(inst, centres)
    spot = {}
    for i, (ys, xs, vy, vx) in votes.items():
        if len(ys) < min_area:
            continue
        py, px = _vote_peak(vy, vx)
        near = np.hypot(vy - py, vx - px) <= radius
        if near.mean() >= support:
            spot[i] = (float(vy[near].mean()), float(vx[near].mean()))
    if len(spot) < 2:
        return inst
    n = int(inst.max()) + 1
    kernel = np.ones((2 * gap + 1, 2 * gap + 1), np.uint8)
    pairs = []
    ids = sorted(spot)
    bar = CLASSES.index("BAR")
    for a_i, a in enumerate(ids):
        ya, xa = votes[a][:2]
        y0, y1 = max(0, ya.min() - gap), ya.max() + gap + 1
        x0, x1 = max(0, xa.min() - gap), xa.max() + gap + 1
        for b in ids[a_i + 1:]:
            if np.hypot(spot[a][0] - spot[b][0], spot[a][1] - spot[b][1]) > radius:
                continue
            win = inst[y0:y1, x0:x1]
            grown = cv2.dilate((win == a).astype(np.uint8), kernel).astype(bool)
            if not (grown & (win == b)).any():
                continue
            yb, xb = votes[b][:2]
            if _main_class(cls, ya, xa) == bar and _main_class(cls, yb, xb) == bar:
                ys, xs = np.r_[ya, yb], np.r_[xa, xb]
                near = np.r_[np.zeros(len(ya), int), np.ones(len(yb), int)]
                if len(set(_end_to_end(ys, xs, near, CENTRE_WIDTH).tolist())) > 1:
                    continue
            pairs.append((a, b))
    return _joined(n, pairs)[inst] if pairs else inst


def _split_by_centres(inst: np.ndarray, centres: np.ndarray, min_keep: int,
                      min_heat: float, min_share: float = 0.15,
                      elongated: np.ndarray | None = None) -> np.ndarray:
    """Instances split where their pixels point to two or more part centres.

    ``centres`` is the instance head's output on the grid (heat map, offsets dy and dx in
    grid pixels). Every pixel of an instance votes for the centre nearest to where its
    offset points (the peaks of the heat map, :func:`_centre_peaks`, as Panoptic-DeepLab
    groups); centres that win at least ``min_keep`` pixels and ``min_share`` of the
    instance each get a part of it -- the largest keeps the id -- and the other pixels go
    to the nearest of them. Two bars of one wood side by side are one component of the
    class map, but their pixels point to two centres. For instances flagged ``elongated``
    (bars and bolts: a long part's votes spread along it) two pieces stay one when they lie
    end to end, :func:`_end_to_end`.

    >>> inst = np.zeros((8, 16), np.int32); inst[2:6, 1:15] = 1
    >>> c = np.zeros((3, 8, 16), np.float32); c[0, 4, 4] = c[0, 4, 11] = 1
    >>> c[2, :, :8] = 4 - np.arange(8); c[2, :, 8:] = 11 - np.arange(8, 16)
    >>> _split_by_centres(inst, c, 8, 0.5)[3].tolist()
    [0, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 0]
    """
    peaks = _centre_peaks(np.ascontiguousarray(centres[0]), min_heat)
    if len(peaks) < 2:
        return inst
    out = inst
    nxt = int(inst.max()) + 1
    for i, (ys, xs, vy, vx) in _instance_votes(inst, centres).items():
        if len(ys) < 2 * min_keep:
            continue
        d2 = (vy[:, None] - peaks[None, :, 0]) ** 2 + (vx[:, None] - peaks[None, :, 1]) ** 2
        near = d2.argmin(axis=1)
        cnt = np.bincount(near, minlength=len(peaks))
        major = np.nonzero(cnt >= max(min_keep, min_share * len(ys)))[0]
        if len(major) < 2:
            continue
        near = major[d2[:, major].argmin(axis=1)]
        if elongated is not None and i < len(elongated) and elongated[i]:
            near = _end_to_end(ys, xs, near, CENTRE_WIDTH)
            major = np.unique(near)
            if len(major) < 2:
                continue
        cnt = np.bincount(near, minlength=len(peaks))
        if out is inst:
            out = inst.copy()
        for pk in major[np.argsort(-cnt[major], kind="stable")][1:]:
            sel = near == pk
            out[ys[sel], xs[sel]] = nxt
            nxt += 1
    return out


def _hue_dist(a, b):
    d = np.abs(np.asarray(a, float) - np.asarray(b, float)) % 180.0
    return np.minimum(d, 180.0 - d)


def _hue_peaks(hue: np.ndarray, min_sep: float, min_px: int):
    """The two hue peaks of ``hue`` (OpenCV hue of saturated pixels) when there are two at
    least ``min_sep`` apart, the second holding at least ``min_px`` pixels within 10 of it, and
    a valley between (below a quarter of the second peak); else None.

    >>> h = np.r_[np.full(300, 22), np.full(120, 117), np.full(30, 110)]
    >>> [round(x) for x in _hue_peaks(h, 15, 50)]
    [22, 117]
    >>> _hue_peaks(np.r_[np.full(300, 22), np.full(200, 16)], 15, 50) is None
    True
    """
    if len(hue) < 2 * min_px:
        return None
    hist = np.bincount((hue.astype(int) // 2) % 90, minlength=90).astype(float)
    sm = hist + 0.5 * (np.roll(hist, 1) + np.roll(hist, -1))
    centres = np.arange(90) * 2.0 + 1.0
    p1 = int(np.argmax(sm))
    far = _hue_dist(centres, centres[p1]) >= min_sep
    if not far.any():
        return None
    cand = np.where(far, sm, -1.0)
    p2 = int(np.argmax(cand))
    mass2 = hist[_hue_dist(centres, centres[p2]) <= 10].sum()
    if mass2 < min_px:
        return None
    # the shorter arc between the peaks must dip
    step = 1 if (p2 - p1) % 90 <= 45 else -1
    arc = [(p1 + step * k) % 90 for k in range(1, (step * (p2 - p1)) % 90)]
    if not arc or min(sm[a] for a in arc) >= 0.25 * sm[p2]:
        return None
    # peak positions refined as the mean hue near them
    def refine(p):
        near = hue[_hue_dist(hue, centres[p]) <= 6].astype(float)
        ang = np.angle(np.mean(np.exp(2j * np.pi * near / 180.0))) / (2 * np.pi) * 180.0
        return float(ang % 180.0)
    return refine(p1), refine(p2)


def _split_by_hue(inst: np.ndarray, image: np.ndarray, n: int, min_keep: int, min_sep: float,
                  colour_of=None):
    """Split instances holding two parts of different colours by the image's hue (in place):
    the saturated pixels of an instance of at least ``2 * min_keep`` pixels go to the nearer
    of two hue peaks (:func:`_hue_peaks`), the others to the nearest of those. The instance
    keeps the peak nearer the hue of its colour (``colour_of(id)``, the network's; else the
    larger peak); the largest 4-connected piece of the other, if at least ``min_keep`` pixels,
    joins a touching instance of its hue (the rest of that part) or becomes a new instance.
    Returns ``(next free id, {new id: (hue of the new piece, old id, hue of the rest)})``."""
    from scipy.ndimage import find_objects
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    H, W = inst.shape
    split = {}
    kernel = np.ones((3, 3), np.uint8)
    objs = find_objects(inst)
    for k, sl in enumerate(objs):
        if sl is None:
            continue
        rid = k + 1
        m = inst[sl] == rid
        if int(m.sum()) < 2 * min_keep:
            continue
        h, sat, val = hsv[sl][..., 0], hsv[sl][..., 1], hsv[sl][..., 2]
        ok = m & (sat >= 70) & (val >= 40)
        peaks = _hue_peaks(h[ok], min_sep, min_keep)
        if peaks is None:
            continue
        h1, h2 = peaks
        own = KIT_HUES.get(colour_of(rid)) if colour_of is not None else None
        if own is not None and _hue_dist(h2, own) < _hue_dist(h1, own):
            h1, h2 = h2, h1
        two = np.zeros(m.shape, np.uint8)           # 1: the instance's own hue, 2: the other
        hv = h[ok].astype(float)
        two[ok] = np.where(_hue_dist(hv, h2) < _hue_dist(hv, h1), 2, 1)
        rest = m & (two == 0)
        if rest.any():
            _, near = cv2.distanceTransformWithLabels((two == 0).astype(np.uint8), cv2.DIST_L2, 3,
                                                      labelType=cv2.DIST_LABEL_PIXEL)
            ids = np.concatenate([[0], two[two > 0]]).astype(np.uint8)
            two[rest] = ids[near[rest]]
        two[~m] = 0
        cnt, lab, stats, _ = cv2.connectedComponentsWithStats((two == 2).astype(np.uint8), connectivity=4)
        if cnt <= 1:
            continue
        j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        if int(stats[j, cv2.CC_STAT_AREA]) < min_keep or int((m & (lab != j)).sum()) < min_keep:
            continue
        piece = lab == j
        # a touching instance of the piece's hue: the rest of that part
        y0, x0 = max(0, sl[0].start - 1), max(0, sl[1].start - 1)
        y1, x1 = min(H, sl[0].stop + 1), min(W, sl[1].stop + 1)
        big = np.zeros((y1 - y0, x1 - x0), bool)
        big[sl[0].start - y0:sl[0].stop - y0, sl[1].start - x0:sl[1].stop - x0] = piece
        ring = cv2.dilate(big.astype(np.uint8), kernel).astype(bool) & ~big
        nb = inst[y0:y1, x0:x1][ring]
        nb = nb[(nb > 0) & (nb != rid)]
        target = None
        if len(nb):
            hb, sb, vb = hsv[..., 0], hsv[..., 1], hsv[..., 2]
            for q, _c in sorted(zip(*np.unique(nb, return_counts=True)), key=lambda t: (-t[1], t[0])):
                qs = objs[int(q) - 1] if int(q) <= len(objs) else None
                if qs is None:
                    continue
                qm = (inst[qs] == q) & (sb[qs] >= 70) & (vb[qs] >= 40)
                if int(qm.sum()) < 5:
                    continue
                ang = np.angle(np.mean(np.exp(2j * np.pi * hb[qs][qm].astype(float) / 180.0)))
                if float(_hue_dist(ang / (2 * np.pi) * 180.0 % 180.0, h2)) <= 8.0:
                    target = int(q)
                    break
        sub = inst[sl]
        if target is not None:
            sub[piece] = target
            continue
        sub[piece] = n
        split[n] = (h2, rid, h1)
        n += 1
    return n, split


def _hue_colour(hue: float, ref_hue: float, ref_colour: str) -> str | None:
    """The kit colour of a part of hue ``hue``, next to a part of hue ``ref_hue`` and colour
    ``ref_colour`` (the lighting's hue shift measured on that part and taken off).

    >>> _hue_colour(115, 64, "green"), _hue_colour(2, 29, "yellow")
    ('blue', 'red')
    """
    shift = 0.0
    if ref_colour in KIT_HUES:
        shift = float(((ref_hue - KIT_HUES[ref_colour] + 90.0) % 180.0) - 90.0)
    h = (hue - shift) % 180.0
    return min(KIT_HUES, key=lambda c: (float(_hue_dist(h, KIT_HUES[c])), c))


def regions_from_probabilities(cp: np.ndarray, kp: np.ndarray, shape, return_classes=False,
                               sliver_ratio: float = SLIVER_RATIO,
                               temperature: float | None = None,
                               merge_conf: float | None = None,
                               boundary_edge: float | None = None,
                               boundary_colour: float | None = None,
                               image: np.ndarray | None = None,
                               hue_split: float | None = None,
                               part_classifier=None,
                               centres: np.ndarray | None = None,
                               centre_min: float | None = None):
    """Regions (``regions.json`` dict) from class probabilities ``cp`` (K×h×w) and colour
    probabilities ``kp`` (C×h×w) for an image of ``shape`` (H, W). With ``image`` and a
    ``part_classifier`` (:class:`.partcrops.PartClassifier`) every region's kind
    distribution combines the pixel classifier's with the crop classifier's
    (:data:`PART_WEIGHT`, :data:`PART_TEMPERATURE`). With the instance head's ``centres``
    (:meth:`PhotoSegmenter.outputs`) and ``centre_min`` > 0 (default :data:`CENTRE_MIN`, off)
    a region whose pixels point to two or more centres is split between them
    (:func:`_split_by_centres`) and pieces whose votes meet are joined (:func:`_join_by_centres`).

    Examples
    --------
    >>> cp = np.zeros((len(CLASSES), 30, 40), np.float32); cp[0] = 1
    >>> cp[:, 10:20, 10:20] = 0; cp[CLASSES.index("CUBE"), 10:20, 10:20] = 1
    >>> kp = np.zeros((len(COLOURS), 30, 40), np.float32); kp[COLOURS.index("red")] = 1
    >>> r = regions_from_probabilities(cp, kp, (60, 80))
    >>> [(x["label"], x["color"], x["area"]) for x in r["regions"]]
    [('CUBE', 'red', 400)]
    """
    from .segment import assemble_regions
    temperature = float(TEMPERATURE if temperature is None else temperature)
    merge_conf = float(MERGE_CONF if merge_conf is None else merge_conf)
    boundary_edge = float(BOUNDARY_EDGE if boundary_edge is None else boundary_edge)
    boundary_colour = float(BOUNDARY_COLOUR if boundary_colour is None else boundary_colour)
    hue_split = float(HUE_SPLIT if hue_split is None else hue_split)
    H, W = shape[:2]
    sy, sx = cp.shape[1] / H, cp.shape[2] / W
    up = _upsample(cp, (H, W))
    cls, up_parts = _pixel_classes(up)
    up_edge = up[EDGE].copy()
    del up
    scale = (W * H) / float(640 * 480)
    min_area = max(12, int(round(60 * scale)))
    inst, info, n = _instances(cls)
    min_keep = max(min_area, int(round(250 * scale)))
    min_region = max(min_area, int(round(MIN_REGION_AREA * scale)))
    inst = _absorb_fragments(inst, n, min_keep)
    first_sliver = n
    if sliver_ratio > 0:
        n = _edge_slivers(up_parts, cls, inst, info, n, max(min_area, int(round(sliver_ratio * min_keep))))
    slivers = range(first_sliver, n)  # the instances made of edge pixels
    del up_parts
    _grow_into_free(cls, inst, scale)
    grid = ((np.arange(cp.shape[1]) / sy).astype(int)[:, None],
            (np.arange(cp.shape[2]) / sx).astype(int)[None, :])
    small_inst = inst[grid]
    if boundary_edge > 0:
        inst = _merge_by_boundary(inst, small_inst, up_edge, kp, boundary_edge, boundary_colour)
        small_inst = inst[grid]
    if merge_conf > 0:
        inst = _merge_unsure(inst, small_inst, cp, kp, merge_conf)
        small_inst = inst[grid]
    centre_min = float(CENTRE_MIN if centre_min is None else centre_min)
    if centres is not None and centre_min > 0:
        long_kinds = np.zeros(max(len(info) + 1, int(inst.max()) + 1), bool)
        for j, k in enumerate(info):          # ids 1 … of _instances; later ids: slivers
            long_kinds[j + 1] = CLASSES[k] in ("BAR", "BOLT") and CENTRE_WIDTH > 0
        inst = _split_by_centres(inst, centres, min_keep, centre_min, elongated=long_kinds)
        if CENTRE_JOIN > 0:
            inst = _join_by_centres(inst, centres, cls, min_area, CENTRE_JOIN,
                                    gap=max(8, int(round(JOIN_GAP * min(H, W)))))
        small_inst = inst[grid]
    hue_parts = {}
    if hue_split > 0 and image is not None and image.shape[:2] == (H, W):
        flat_inst = small_inst.ravel()
        cnt_k = max(int(inst.max()) + 1, 1)
        cols = np.stack([np.bincount(flat_inst, weights=kp[c].ravel(), minlength=cnt_k)[:cnt_k]
                         for c in range(kp.shape[0])])
        _, hue_parts = _split_by_hue(inst, image, int(inst.max()) + 1, min_keep, hue_split,
                                     lambda i: COLOURS[int(cols[:, i].argmax())] if i < cnt_k else None)
        if hue_parts:
            small_inst = inst[grid]
    from scipy.ndimage import find_objects
    # every instance's mask once (bounding-box crops), for the crop classifier and the entry
    items = [(k + 1, sl, inst[sl] == k + 1) for k, sl in enumerate(find_objects(inst))
             if sl is not None]
    crop_p = {}
    if part_classifier is not None and image is not None and image.shape[:2] == (H, W):
        # only instances large enough to be regions (:data:`MIN_REGION_AREA`)
        asked = [(rid, sl, m) for rid, sl, m in items if int(m.sum()) >= min_region]
        probs = part_classifier(image, [(m, sl[1].start, sl[0].start) for _, sl, m in asked])
        crop_p = {rid: p for (rid, _, _), p in zip(asked, probs)}
    raw = []
    for rid, sl, mask in items:
        e = _region(inst, small_inst, rid, sl, cp, kp, (sy, sx), min_region, temperature,
                    crop_p.get(rid), mask)
        if e is not None:
            e["_inst"] = rid
            raw.append(e)
    if hue_parts:
        _relabel_hue_parts(raw, hue_parts)
    raw = _drop_edge_strips(raw, inst, slivers, min_keep)
    for e in raw:
        e.pop("_inst", None)
    raw.sort(key=lambda r: (r["_bbox"][1] + r["_bbox"][3] / 2, r["_bbox"][0] + r["_bbox"][2] / 2))
    for i, r in enumerate(raw):
        r["id"] = i + 1
    out = assemble_regions(raw, (H, W))
    out["source"] = "photo segmenter"     # photogeom.PHOTO_SOURCE: the oblique views' geometry
    if return_classes:              # the class of every pixel as the regions label it
        labmap = np.zeros((H, W), np.uint8)
        for r in raw:
            x, y, w, h = r["_bbox"]
            labmap[y:y + h, x:x + w][r["_mask"]] = CLASSES.index(r["label"])
        return out, labmap
    return out


def _drop_edge_strips(raw: list, inst: np.ndarray, slivers: range, min_keep: int) -> list:
    """Regions made of edge pixels (:func:`_edge_slivers`, the instances in ``slivers``)
    that are smaller than a fragment (``min_keep``) and whose label, from the mean
    probabilities over their pixels, is that of a region they touch are left out: they are
    that region's edge strip (the sliver rule went by the pixels' most likely class, which
    may differ from the mean's), not a part of their own.

    >>> inst = np.zeros((6, 9), np.int32); inst[1:5, 1:5] = 1; inst[1:5, 5:6] = 2
    >>> raw = [{"_inst": 1, "label": "BAR", "_bbox": (1, 1, 4, 4)},
    ...        {"_inst": 2, "label": "BAR", "_bbox": (5, 1, 1, 4)}]
    >>> [e["_inst"] for e in _drop_edge_strips(raw, inst, range(2, 3), 100)]
    [1]
    >>> raw[1]["label"] = "BOLT"
    >>> [e["_inst"] for e in _drop_edge_strips(raw, inst, range(2, 3), 100)]
    [1, 2]
    """
    label_of = {e["_inst"]: e["label"] for e in raw}
    kernel = np.ones((3, 3), np.uint8)
    out = []
    for e in raw:
        k = e["_inst"]
        if k in slivers:
            x, y, w, h = e["_bbox"]          # the instance's bounding box, one pixel wider
            y0, x0 = max(0, y - 1), max(0, x - 1)
            near = inst[y0:y + h + 1, x0:x + w + 1]
            mask = near == k
            if int(mask.sum()) < min_keep:
                ring = cv2.dilate(mask.astype(np.uint8), kernel).astype(bool) & ~mask
                if any(label_of.get(int(j)) == e["label"] for j in np.unique(near[ring]) if j):
                    continue
        out.append(e)
    return out


def _relabel_hue_parts(raw: list, hue_parts: dict) -> None:
    """Parts split off by hue (:func:`_split_by_hue`) take the colour their hue says (the
    network gave them their neighbour's), and, read as the same kind as the part they were
    split from, their alternative BOLT when they have one: what sticks out of a cube or a bar
    in another colour is a bolt head."""
    by_inst = {e["_inst"]: e for e in raw}
    for new, (h2, old, h1) in hue_parts.items():
        e, o = by_inst.get(new), by_inst.get(old)
        if e is None or o is None:
            continue
        alts = [(a, p) for a, p in e["alternatives"]]
        if e["label"] == o["label"] and e["label"] != "BOLT" and any(a == "BOLT" for a, _ in alts):
            pb = next(p for a, p in alts if a == "BOLT")
            e["alternatives"] = [[e["label"], e["confidence"]]] + [[a, p] for a, p in alts if a != "BOLT"]
            e["label"], e["confidence"] = "BOLT", pb
            e["features"].pop("hole_positions", None)
            e["features"].pop("bar_holes", None)
            e["features"].pop("alt_colors", None)
        colour = _hue_colour(h2, h1, o["color"])
        kinds = P.KIND_COLOURS.get(e["label"], COLOURS)
        if colour in kinds:
            if colour in ("red", "orange") and "red" in kinds and "orange" in kinds:
                colour = e["color"] if e["color"] in ("red", "orange") else colour
            e["color"] = colour
        e["features"]["hue_split"] = True


def _pixel_classes(up):
    """Per pixel the most probable class (of all) and the most probable part class, from
    the upsampled probabilities (argmax channel by channel: fast, little memory)."""
    H, W = up.shape[1:]
    cls = np.zeros((H, W), np.uint8)
    best = up[0].copy()
    up_parts = np.ones((H, W), np.uint8)
    best_part = up[1].copy()
    for k in range(1, len(up)):
        better = up[k] > best
        cls[better] = k
        np.maximum(best, up[k], out=best)
        if 1 < k < EDGE:
            better = up[k] > best_part
            up_parts[better] = k
            np.maximum(best_part, up[k], out=best_part)
    return cls, up_parts


def _instances(cls):
    """Instances: the components of every part class (EDGE and the table separate them);
    ``(instance image, class of each instance, next free id)``."""
    H, W = cls.shape
    inst = np.zeros((H, W), np.int32)
    info = []
    n = 1
    kernel = np.ones((3, 3), np.uint8)
    for k in range(1, EDGE):
        m = (cls == k).astype(np.uint8)
        if not m.any():
            continue
        m = cv2.morphologyEx(m, cv2.MORPH_OPEN, kernel)
        cnt, lab = cv2.connectedComponents(m, connectivity=4)
        if cnt <= 1:
            continue
        sel = lab > 0
        inst[sel] = lab[sel] + (n - 1)
        info.extend([k] * (cnt - 1))
        n += cnt - 1
    return inst, info, n


def _grow_into_free(cls, inst, scale) -> None:
    """Edge (and opened-away) pixels of a part go to the nearest instance within a few
    pixels (in place; on the part of the image that holds parts)."""
    H, W = cls.shape
    free = (cls > 0) & (inst == 0)
    if not (free.any() and inst.any()):
        return
    rows, cols = np.nonzero((cls > 0).any(axis=1))[0], np.nonzero((cls > 0).any(axis=0))[0]
    m = 4
    y0, y1 = max(0, rows[0] - m), min(H, rows[-1] + m + 1)
    x0, x1 = max(0, cols[0] - m), min(W, cols[-1] + m + 1)
    sub = np.ascontiguousarray(inst[y0:y1, x0:x1])
    dist, near = cv2.distanceTransformWithLabels((sub == 0).astype(np.uint8), cv2.DIST_L2, 3,
                                                 labelType=cv2.DIST_LABEL_PIXEL)
    ids = np.concatenate([[0], sub[sub > 0]]).astype(np.int32)
    owner = ids[near]
    grow = free[y0:y1, x0:x1] & (dist <= max(2.0, 3.0 * np.sqrt(scale)))
    sub[grow] = owner[grow]
    inst[y0:y1, x0:x1] = sub


def _principal_axis(mask: np.ndarray, offset) -> list:
    """The two ends of the principal axis of a pixel mask (image coordinates)."""
    ys, xs = np.nonzero(mask)
    pts = np.stack([xs + offset[0] + 0.5, ys + offset[1] + 0.5], axis=1).astype(float)
    c = pts.mean(axis=0)
    if len(pts) < 3:
        return [[round(float(c[0]), 2), round(float(c[1]), 2)]] * 2
    _, v = np.linalg.eigh(np.cov((pts - c).T))
    t = (pts - c) @ v[:, 1]
    return [[round(float(x), 2) for x in c + v[:, 1] * float(t.min())],
            [round(float(x), 2) for x in c + v[:, 1] * float(t.max())]]


def _region(inst, small_inst, rid, sl, cp, kp, step, min_area, temperature, crop_p=None,
            mask=None):
    """The region entry of instance ``rid`` (bounding slices ``sl``): its label from the
    mean class probabilities over its pixels (combined with the crop classifier's ``crop_p``
    when given), the runner-ups as alternatives, its colour; None if it is smaller than
    ``min_area`` or a sliver. ``mask`` is ``inst[sl] == rid`` if already made."""
    from .segment import region_entry
    sy, sx = step
    if mask is None:
        mask = inst[sl] == rid
    if int(mask.sum()) < min_area:
        return None
    y0, y1, x0, x1 = sl[0].start, sl[0].stop, sl[1].start, sl[1].stop
    sel = small_inst == rid
    if sel.sum() < 2:
        ys, xs = np.nonzero(mask)
        yy = np.clip(((ys + y0) * sy).astype(int), 0, cp.shape[1] - 1)
        xx = np.clip(((xs + x0) * sx).astype(int), 0, cp.shape[2] - 1)
        pc, pcol = cp[:, yy, xx].mean(axis=1), kp[:, yy, xx].mean(axis=1)
    else:
        pc, pcol = cp[:, sel].mean(axis=1), kp[:, sel].mean(axis=1)
    pk = list(range(1, EDGE))
    pp = pc[pk] / max(float(pc[pk].sum()), 1e-9)
    if temperature != 1.0:          # softened: the runner-up becomes a live alternative
        pp = np.maximum(pp, 1e-9) ** (1.0 / temperature)
        pp = pp / float(pp.sum())
    if crop_p is not None:          # the whole outline's opinion (partcrops)
        pp = (np.maximum(pp, 1e-6) ** (1.0 - PART_WEIGHT) *
              np.maximum(np.asarray(crop_p, float), 1e-6) ** PART_WEIGHT) ** (1.0 / PART_TEMPERATURE)
        pp = pp / float(pp.sum())
    order = np.argsort(-pp, kind="stable")
    label = CLASSES[pk[order[0]]]
    conf = float(pp[order[0]])
    # the runner-up always, a third label when it has some weight
    alts = [(CLASSES[pk[j]], float(pp[j])) for k, j in enumerate(order[1:3])
            if k == 0 or pp[j] >= 0.05]
    colour = kind_colour(label, pcol)
    e = region_entry(label, colour, conf, alts, mask, (int(x0), int(y0), int(x1 - x0), int(y1 - y0)))
    if e is None:
        return None
    if label == "BOLT":             # the flat view's head and tip (a "T" seen from above) are
        for k in ("head", "tip", "direction"):   # wrong in oblique views: photogeom.complete
            e["features"].pop(k, None)           # finds them from the neighbours and camera
        e["axis"] = _principal_axis(mask, (int(x0), int(y0)))
    e["features"]["color_confidence"] = round(float(pcol[COLOURS.index(colour)] /
                                                   max(float(pcol.sum()), 1e-9)), 3)
    other = {a: kind_colour(a, pcol) for a, _ in alts if a in ("BOLT", "CUBE")}
    other = {a: c for a, c in other.items() if c != colour}
    if other:                   # the colour a relabelled region would have
        e["features"]["alt_colors"] = other
    return e