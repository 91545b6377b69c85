"""Ground truth of a photo render, in the format of ``../shared/photos`` (``docs/photo.md``).

From the scene, the camera, the instance mask and the depth map (distance from the camera
centre to the first surface through each pixel centre): per part its label, colour,
assembly, 3-D centre and pose, projected centre, a visible anchor pixel, its visible pixel
count, bolt and bar specifics, and the pixels of all its mating features (``features_px``,
``null`` when hidden).

Examples
--------
>>> import numpy as np
>>> mask = np.zeros((5, 6), np.uint8); mask[1:4, 1:4] = 7
>>> anchor(mask, 7, (0.2, 0.2))
([2.5, 2.5], 'interior')
>>> anchor(mask, 7, (1.5, 3.5))
([1.5, 3.5], 'center')
"""
from __future__ import annotations

import cv2
import numpy as np

from .camera import project

FORMAT = "photoreal-baufix-truth"
FEATURE_TOLERANCE_MM = 2.5
OWN_SURFACE_MM = 10.0
THIN_MM = 12.0


def thin_axis(part):
    """(world axis, half extent) of the part's thinnest side when it is thin (a bar's, ring's
    or rhomb-nut's hole axis), else None."""
    v = np.asarray(part.mesh.vertices, float)
    ext = v.max(axis=0) - v.min(axis=0)
    k = int(np.argmin(ext))
    if ext[k] >= THIN_MM:
        return None
    return np.asarray(part.pose, float)[:3, k], float(ext[k]) / 2


def _r(xy):
    return [round(float(xy[0]), 2), round(float(xy[1]), 2)]


def anchor(mask, pid, centre_px):
    """A visible pixel of part ``pid``: its projected centre if the part shows there, else
    the pixel deepest inside its largest visible piece. (None, 'hidden') if not visible."""
    h, w = mask.shape
    u, v = centre_px
    if 0 <= u < w and 0 <= v < h and mask[int(v), int(u)] == pid:
        return _r(centre_px), "center"
    sel = (mask == pid).astype(np.uint8)
    if not sel.any():
        return None, "hidden"
    dist = cv2.distanceTransform(np.pad(sel, 1), cv2.DIST_L2, 5)[1:-1, 1:-1]
    j, i = np.unravel_index(int(np.argmax(dist)), dist.shape)
    return [float(i) + 0.5, float(j) + 0.5], "interior"


def point_seen(P, eye, point, depth, mask=None, pid=None, tol=FEATURE_TOLERANCE_MM) -> bool:
    """Inside the image, and no surface more than ``tol`` mm in front of ``point`` on the
    line of sight through its pixel (``depth``: distance to the first surface per pixel),
    or the surface seen there is the part's own (``mask == pid``) within ``OWN_SURFACE_MM``
    of it (a domed head's apex seen from the side)."""
    uv = project(P, [point])[0]
    h, w = depth.shape
    if not (0 <= uv[0] < w and 0 <= uv[1] < h):
        return False
    j, i = int(uv[1]), int(uv[0])
    dist = float(np.linalg.norm(np.asarray(point, float) - eye))
    hit = float(depth[j, i])
    if hit >= dist - tol:
        return True
    return bool(mask is not None and mask[j, i] == pid and dist - hit <= OWN_SURFACE_MM)


def feature_visible(P, eye, point, depth, thin=None, mask=None, pid=None):
    """Pixel of a feature point and whether it is seen (:func:`point_seen`). In a thin part
    (``thin``: axis and half thickness, see :func:`thin_axis`) a hole is seen when one of
    its mouths is."""
    point = np.asarray(point, float)
    uv = project(P, [point])[0]
    pts = [point]
    if thin is not None:
        axis, half = thin
        pts += [point + half * axis, point - half * axis]
    return uv, any(point_seen(P, eye, p, depth, mask, pid) for p in pts)


def build_truth(scene, camera, mask, depth, *, seed, samples, table, light, difficulty,
                jpeg=None, image_file=None, extra=None) -> dict:
    P = camera.P_mm()
    eye = camera.eye()
    h, w = mask.shape
    parts = []
    for part in scene.parts:
        c = part.center()
        cpx = project(P, [c])[0]
        e = {"id": int(part.id), "name": part.name, "label": part.label, "color": part.color,
             "assembly": part.assembly}
        info = dict(part.info or {})
        feats = dict(part.features or {})
        if part.label == "BOLT":
            e["length_mm"] = info.get("length_mm")
            e["hex_head"] = bool(info.get("hex_head", False))
            if "tip" in feats:
                e["tip_px"] = _r(project(P, [feats["tip"]])[0])
        if part.label == "BAR":
            holes = info.get("holes")
            e["holes"] = holes
            keys = sorted((k for k in feats if k.startswith("hole") and k[4:].isdigit()),
                          key=lambda k: int(k[4:]))
            e["holes_px"] = [_r(project(P, [feats[k]])[0]) for k in keys]
        e["center_mm"] = [round(float(x), 2) for x in c]
        e["center_px"] = _r(cpx)
        e["visible_px"] = int(np.count_nonzero(mask == part.id))
        e["anchor_px"], e["anchor_source"] = anchor(mask, part.id, cpx)
        fpx = {}
        thin = thin_axis(part)
        for name in sorted(feats):
            uv, seen = feature_visible(P, eye, feats[name], depth, thin, mask, part.id)
            fpx[name] = _r(uv) if seen else None
        e["features_px"] = fpx
        e["pose"] = [[round(float(x), 4) for x in row] for row in np.asarray(part.pose)]
        parts.append(e)
    truth = {"format": FORMAT, "version": 1, "id": None, "group": difficulty, "seed": int(seed),
             "image": {"file": image_file, "width": int(w), "height": int(h)},
             "camera": camera.to_truth(), "table": table,
             "light": {k: light[k] for k in ("elevation_deg", "size_m", "env", "azimuth_deg") if k in light},
             "assemblies": [dict(a) for a in scene.assemblies],
             "loose": [dict(x) for x in scene.loose],
             "parts": parts, "samples": int(samples), "jpeg": jpeg}
    if extra:
        truth["sensor"] = extra
    return truth
