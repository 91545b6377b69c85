"""Physically based renders of a :class:`~baufix_kb.scene3d.model.Scene3D` with Mitsuba 3.

One Mitsuba scene holds the parts (``mi.Mesh`` built from numpy arrays, posed in the world),
the table (a large textured rectangle at ``z = 0``), a square area light (the key light, its
size sets soft or hard shadows) and a constant environment. It has two sensors with the same
camera: the beauty pass is path traced with ``samples`` per pixel (``path`` integrator,
multi-jittered sampler seeded from ``seed``); the label pass traces one ray through every
pixel centre (``aov`` integrator: shape index and depth; stratified sampler without jitter,
box filter), which gives the instance mask and a depth map that agree with the image and
with ``P_mm`` exactly. Then sensor noise (shot and read noise), vignetting, sRGB and
optional JPEG.

Everything random is drawn from ``numpy.random.default_rng(seed)`` and Mitsuba's sampler is
seeded from it: a seed gives the same image, mask and truth on every run.
"""
from __future__ import annotations

import cv2
import numpy as np

from ernest.errors import UsageError

from .camera import Camera, fit_distance, project
from .meshprep import longest_axis, prepare
from .presets import preset as get_preset

INSTALL_HINT = "render-photo needs Mitsuba 3: pip install 'ernest[photo]'"
TABLE_EXTENT_MM = 6000.0
LIGHT_DISTANCE_MM = 1500.0
MIN_DISTANCE_MM = 200.0         # the camera comes no closer (a bolt and a cube fill a third)
MAX_DEPTH = 3                    # path length: 2 = direct light only, 3 = one bounce
KEY_WEIGHT = 30.0               # emitter sampling weight of the key light (environment: 1)


class MissingRenderer(UsageError):
    """Mitsuba is not installed."""


_MI = None


def mitsuba():
    """The ``mitsuba`` module with the ``scalar_rgb`` variant set (or MissingRenderer)."""
    global _MI
    if _MI is None:
        try:
            import mitsuba as mi
        except ImportError:
            raise MissingRenderer(INSTALL_HINT) from None
        mi.set_variant("scalar_rgb")
        mi.set_log_level(mi.LogLevel.Error)     # Mitsuba logs to stdout; keep it clean
        _MI = mi
    return _MI


# ------------------------------------------------------------------ scene assembly
def _part_mesh(mi, name, part, bsdf):
    grain = longest_axis(part.mesh.vertices) if (part.material == "wood" or part.color == "wood") else None
    return _mi_mesh(mi, name, part.mesh.vertices, part.mesh.faces, part.pose, bsdf, grain)


def _mi_mesh(mi, name, vertices, faces, pose, bsdf, grain=None):
    """A Mitsuba mesh from numpy arrays, posed (4×4), with crease-angle normals and box uv."""
    import drjit as dr
    pos, nrm, uv, faces = prepare(vertices, faces, pose, grain_axis=grain)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    mesh = mi.Mesh(name, len(pos), len(faces), props=props, has_vertex_normals=True,
                   has_vertex_texcoords=True)
    p = mi.traverse(mesh)
    p["vertex_positions"] = dr.scalar.ArrayXf(pos.astype(np.float32).ravel())
    p["vertex_normals"] = dr.scalar.ArrayXf(nrm.astype(np.float32).ravel())
    p["vertex_texcoords"] = dr.scalar.ArrayXf(uv.astype(np.float32).ravel())
    p["faces"] = dr.scalar.ArrayXu(faces.astype(np.uint32).ravel())
    p.update()
    return mesh


def sampler_count(n: int) -> int:
    """The sample count the multi-jittered sampler takes for ``n`` (an a × b grid with
    a = ⌊√n⌋, b = ⌈n / a⌉; 16 stays 16, 32 becomes 35)."""
    n = max(1, int(n))
    a = max(1, int(np.floor(np.sqrt(n))))
    return a * int(np.ceil(n / a))


def random_light(rng, pre, target) -> dict:
    """Key light and environment drawn from a preset: elevation, azimuth, size, env."""
    return {"elevation_deg": round(float(rng.uniform(*pre.light_elevation)), 1),
            "azimuth_deg": round(float(rng.uniform(0, 360)), 1),
            "size_m": round(float(rng.uniform(*pre.light_size_m)), 3),
            "env": round(float(rng.uniform(*pre.env)), 3),
            "strength": round(float(rng.uniform(0.85, 1.15)), 3),
            "warmth": round(float(rng.uniform(-0.06, 0.06)), 3),
            "env_seed": int(rng.integers(0, 2 ** 31 - 1))}


def _light_dicts(mi, light, target):
    el, az = np.radians(light["elevation_deg"]), np.radians(light["azimuth_deg"])
    d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    pos = np.asarray(target, float) + LIGHT_DISTANCE_MM * d
    side = light["size_m"] * 1000.0
    # radiance so that the key light's irradiance at the target does not depend on its size
    irradiance = 2.2 * light.get("strength", 1.0)
    radiance = irradiance * LIGHT_DISTANCE_MM ** 2 / (side * side)
    w = light.get("warmth", 0.0)
    tint = np.array([1.0 + w, 1.0, 1.0 - w])
    up = [0, 0, 1] if abs(d[2]) < 0.99 else [1, 0, 0]
    key = {"type": "rectangle",
           "to_world": mi.ScalarTransform4f().look_at(origin=[float(x) for x in pos],
                                                      target=[float(x) for x in target], up=up)
           .scale([side / 2, side / 2, 1.0]),
           "emitter": {"type": "area", "sampling_weight": KEY_WEIGHT, "radiance": {"type": "rgb",
                                                    "value": [float(x) for x in radiance * tint]}}}
    return key, _envmap(mi, light)


def _envmap(mi, light):
    """A soft room: brighter above than at the horizon, a few broad bright patches (windows,
    lamps) that glossy plastic reflects; mean radiance ``env``."""
    rng = np.random.default_rng(int(light.get("env_seed", 0)))
    h, w = 64, 128
    theta = (np.arange(h) + 0.5) / h * np.pi                 # 0 = zenith
    phi = (np.arange(w) + 0.5) / w * 2 * np.pi
    sky = 0.55 + 0.9 * np.clip(np.cos(theta), 0, 1) ** 0.7
    sky = np.where(theta > np.pi / 2, 0.25, sky)[:, None] * np.ones((1, w))
    for _ in range(int(rng.integers(2, 5))):
        t0, p0 = rng.uniform(0.3, 1.3), rng.uniform(0, 2 * np.pi)
        dt = theta[:, None] - t0
        dp = np.angle(np.exp(1j * (phi[None, :] - p0)))
        sky += rng.uniform(0.4, 1.2) * np.exp(-(dt / rng.uniform(0.2, 0.4)) ** 2
                                                - (dp / rng.uniform(0.3, 0.7)) ** 2)
    wm = light.get("warmth", 0.0)
    img = sky[..., None] * np.array([1.0 - wm, 1.0, 1.0 + wm])[None, None, :]
    img *= float(light["env"]) / img[: h // 2].mean()
    return {"type": "envmap", "bitmap": mi.Bitmap(img.astype(np.float32)),
            "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], 90.0)}


def _sensor(mi, cam: Camera, sampler: dict, rfilter: dict, fmt="rgb"):
    film = {"type": "hdrfilm", "width": cam.width, "height": cam.height, "rfilter": rfilter,
            "pixel_format": fmt, "component_format": "float32"}
    return {"type": "perspective", "fov": cam.fov_x_deg(), "fov_axis": "x",
            "near_clip": 0.01, "far_clip": 1e5,
            "to_world": mi.ScalarTransform4f().look_at(origin=[float(x) for x in cam.eye()],
                                                       target=[float(x) for x in cam.target],
                                                       up=[float(x) for x in cam.up()]),
            "film": film, "sampler": sampler}


# ------------------------------------------------------------------ camera
def scene_points(scene) -> np.ndarray:
    """The corners of the scene's convex hull (what decides whether all parts are in view)."""
    if not scene.parts:
        return np.zeros((1, 3))
    pts = np.concatenate([p.world_vertices() for p in scene.parts])
    try:
        from scipy.spatial import ConvexHull
        return pts[ConvexHull(pts).vertices]
    except Exception:                      # degenerate (flat) point sets: use them all
        return pts


def random_camera(scene, rng, difficulty="b", size=(640, 480), elevation=None) -> Camera:
    """A camera at the preset's elevation, random azimuth, aimed near the scene's centre and
    as close as it can be with every part in the image."""
    pre = get_preset(difficulty)
    pts = scene_points(scene)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    centre[2] = 0.0
    jitter = rng.uniform(-0.08, 0.08, 2) * (hi[:2] - lo[:2])
    target = (float(centre[0] + jitter[0]), float(centre[1] + jitter[1]), float(rng.uniform(0, 8)))
    el = float(elevation if elevation is not None else rng.uniform(*pre.elevation))
    cam = Camera(el, float(rng.uniform(0, 360)), 500.0, target, width=int(size[0]), height=int(size[1]),
                 roll_deg=float(rng.uniform(-4, 4)))
    margin = float(rng.uniform(0.06, 0.16))
    offset = rng.uniform(-0.04, 0.04, 2) * [cam.width, cam.height]    # composition, pixels
    for _ in range(4):     # fit, then move the target so that the parts sit centred, refit
        cam.distance_mm = max(fit_distance(cam, pts, margin=margin), MIN_DISTANCE_MM)
        uv = project(cam.P_mm(), pts)
        want = (uv.min(axis=0) + uv.max(axis=0)) / 2 - offset
        H = np.linalg.inv(cam.P_mm()[:, [0, 1, 3]] + cam.P_mm()[:, [2]] @ [[0, 0, cam.target[2]]])
        a = H @ [want[0], want[1], 1.0]
        b = H @ [cam.width / 2, cam.height / 2, 1.0]
        shift = a[:2] / a[2] - b[:2] / b[2]
        cam.target = (cam.target[0] + float(shift[0]), cam.target[1] + float(shift[1]), cam.target[2])
    cam.distance_mm = max(fit_distance(cam, pts, margin=margin), MIN_DISTANCE_MM)
    return cam


# ------------------------------------------------------------------ post
def _to_srgb(img):
    img = np.clip(img, 0, 1)
    return np.where(img <= 0.0031308, 12.92 * img, 1.055 * np.power(img, 1 / 2.4) - 0.055)


def _from_srgb(s):
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def remove_fireflies(linear, mask=None, ratio: float = 2.5, table_ratio: float = 1.35):
    """Isolated over-bright pixels (paths that found the small key light by chance, e.g.
    through a glossy part onto the table) become the median of their neighbourhood: on
    parts above ``ratio`` × the 3×3 median, on the table (``mask == 0``) above
    ``table_ratio`` × the 5×5 median (the table has no highlights of its own that small)."""
    w = np.array([0.2126, 0.7152, 0.0722])
    lin32 = np.ascontiguousarray(linear, dtype=np.float32)
    lum = linear @ w
    med3 = cv2.medianBlur(lin32, 3).astype(np.float64)
    bad = lum > ratio * (med3 @ w) + 0.05
    out = linear.copy()
    out[bad] = med3[bad]
    if mask is not None:
        med5 = cv2.medianBlur(lin32, 5).astype(np.float64)
        bad = (mask == 0) & (lum > table_ratio * (med5 @ w) + 0.02)
        out[bad] = med5[bad]
    return out


PLASTIC_DENOISE = 2.5            # plain plastic takes this many times the denoising


def denoise(linear, strength: float, smooth=None):
    """Monte Carlo noise off (non-local means on the tone-mapped image), before the sensor
    noise goes on; 0 leaves the image as rendered. Where ``smooth`` (a boolean mask: the
    pixels of plain plastic, which has no texture to lose) is set, ``PLASTIC_DENOISE`` times
    stronger."""
    if strength <= 0:
        return linear
    srgb8 = np.clip(np.round(_to_srgb(linear) * 255), 0, 255).astype(np.uint8)
    out = cv2.fastNlMeansDenoisingColored(srgb8, None, strength, strength, 5, 13)
    if smooth is not None and smooth.any():
        ys, xs = np.nonzero(smooth)
        y0, y1 = max(ys.min() - 8, 0), ys.max() + 9
        x0, x1 = max(xs.min() - 8, 0), xs.max() + 9
        k = strength * PLASTIC_DENOISE
        strong = cv2.fastNlMeansDenoisingColored(np.ascontiguousarray(srgb8[y0:y1, x0:x1]), None,
                                                 k, k, 5, 13)
        sub = smooth[y0:y1, x0:x1]
        out[y0:y1, x0:x1][sub] = strong[sub]
    # keep what clipped at white (highlights) as it was
    return np.where(linear >= 1.0, linear, _from_srgb(out.astype(np.float64) / 255.0))


def _post(linear, rng, pre, jpeg, denoise_strength=0.0, sensor_noise=True, mask=None, smooth=None):
    h, w, _ = linear.shape
    img = denoise(remove_fireflies(np.clip(linear, 0, None).astype(np.float64), mask),
                  denoise_strength, smooth)
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / (0.25 * (w * w + h * h))
    img *= (1.0 - float(rng.uniform(0.08, 0.2)) * r2)[..., None]
    full_well = float(rng.uniform(*pre.full_well))
    read = float(rng.uniform(*pre.read_noise))
    if sensor_noise:
        electrons = np.clip(img, 0, 1.5) * full_well
        img = (electrons + np.sqrt(electrons) * rng.standard_normal(img.shape)) / full_well
        img += read * rng.standard_normal(img.shape)
    srgb = _to_srgb(img)
    out = np.clip(np.round(srgb * 255), 0, 255).astype(np.uint8)[:, :, ::-1].copy()   # BGR
    if jpeg:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg)])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    info = {"full_well": round(full_well, 1), "read_noise": round(read, 5),
            "denoise": round(float(denoise_strength), 2)} if sensor_noise else {"denoise": round(float(denoise_strength), 2)}
    return out, info


# ------------------------------------------------------------------ main entry
def render_photo(scene, camera: Camera | None = None, *, seed: int = 0, size=(640, 480),
                 samples: int | None = None, difficulty: str = "b", table: str | None = None,
                 light: dict | None = None, jpeg: int | None | bool = True, noise: bool = True,
                 exposure: float | None = None, denoise: float | None = None,
                 image_file: str | None = None, mitsuba_seed: int | None = None,
                 clutter: int | None = None):
    """Render ``scene`` (a Scene3D); returns ``(image BGR uint8, mask uint8, truth dict)``.

    ``camera`` defaults to :func:`random_camera` for ``difficulty``; ``table`` (a name of
    :data:`textures.TABLES`), ``light`` (see :func:`random_light`) and ``jpeg`` (a quality,
    ``None``/``False`` for none, ``True`` for the preset's) default to random choices of the
    preset. ``samples`` defaults to the preset's (16). ``denoise`` is the strength of the
    Monte Carlo denoiser (default: by ``samples``, 0 = off); ``noise`` adds sensor noise.
    ``clutter`` is the number of non-part objects on the table (default: the preset's range).
    """
    from .textures import TABLES
    from .materials import part_bsdf, table_bsdf
    from .truth import build_truth
    mi = mitsuba()
    pre = get_preset(difficulty)
    rng = np.random.default_rng(seed)
    if len(scene.parts) > 255:
        raise UsageError("render-photo: at most 255 parts fit an 8-bit mask")
    if camera is None:
        camera = random_camera(scene, rng, difficulty, size)
    samples = sampler_count(int(samples or pre.samples))
    if table is None:
        table = pre.tables[int(rng.integers(len(pre.tables)))]
    if table not in TABLES:
        raise UsageError(f"unknown table {table!r}; one of {', '.join(sorted(TABLES))}")
    if light is None:
        light = random_light(rng, pre, camera.target)
    if jpeg is True:
        jpeg = int(rng.integers(pre.jpeg[0], pre.jpeg[1] + 1)) if pre.jpeg else None
    jpeg = int(jpeg) if jpeg else None
    exposure = float(exposure if exposure is not None else rng.uniform(1.1, 1.5))

    d = {"type": "scene"}
    names = {}
    for part in scene.parts:
        name = f"part{part.id:03d}"
        names[name] = part.id
        d[name] = _part_mesh(mi, name, part, part_bsdf(mi, part, rng))
    if clutter is None:
        clutter = int(rng.integers(pre.clutter[0], pre.clutter[1] + 1))
    from .clutter import place_clutter
    items = place_clutter(rng, camera, scene.parts, int(clutter)) if clutter else []
    for k, item in enumerate(items):
        d[f"clutter{k:02d}"] = _mi_mesh(mi, f"clutter{k:02d}", item["vertices"], item["faces"], np.eye(4), item["bsdf"])
    d["table"] = {"type": "rectangle",
                  "to_world": mi.ScalarTransform4f().scale([TABLE_EXTENT_MM / 2, TABLE_EXTENT_MM / 2, 1.0]),
                  "bsdf": table_bsdf(mi, table, rng, TABLE_EXTENT_MM)}
    d["key"], d["env"] = _light_dicts(mi, light, camera.target)
    mi_seed = int(rng.integers(0, 2 ** 31 - 1))
    if mitsuba_seed is not None:                 # same scene, other Monte Carlo noise
        mi_seed = int(mitsuba_seed)
    d["beauty"] = _sensor(mi, camera, {"type": "multijitter", "sample_count": samples},
                          {"type": "box"})
    d["labels"] = _sensor(mi, camera, {"type": "stratified", "sample_count": 1, "jitter": False},
                          {"type": "box"})
    d["integrator"] = {"type": "path", "max_depth": MAX_DEPTH}
    ms = mi.load_dict(d)
    sensors = {s.id(): s for s in ms.sensors()}
    beauty = np.array(mi.render(ms, sensor=sensors["beauty"], seed=mi_seed, spp=samples))[:, :, :3]
    aov = mi.load_dict({"type": "aov", "aovs": "si:shape_index,dd:depth"})
    labels = np.array(mi.render(ms, sensor=sensors["labels"], integrator=aov, seed=0, spp=1))
    mask, depth = _mask(ms, names, labels)
    linear = beauty * exposure
    if denoise is None:
        denoise = float(np.clip(2.0 * (16.0 / samples) ** 0.5, 0.0, 4.0))
    plastic = [p.id for p in scene.parts if not (p.material == "wood" or p.color == "wood")]
    image, sensor = _post(linear, rng, pre, jpeg, denoise, sensor_noise=noise, mask=mask,
                          smooth=np.isin(mask, plastic) if plastic else None)
    truth = build_truth(scene, camera, mask, depth, seed=seed, samples=samples, table=table,
                        light=light, difficulty=difficulty, jpeg=jpeg, image_file=image_file,
                        extra={"exposure": round(exposure, 3), **sensor})
    truth["clutter"] = [{k: it[k] for k in ("kind", "center_mm", "angle_deg", "radius_mm")} for it in items]
    return image, mask, truth


def _mask(ms, names, labels):
    """Instance mask and depth from the label pass (channels: shape index, depth)."""
    shapes = ms.shapes()
    lut = np.zeros(len(shapes) + 2, np.uint8)
    for i, s in enumerate(shapes):          # the AOV counts shapes from 1 (0: no hit)
        lut[i + 1] = names.get(s.id(), 0)
    idx = labels[:, :, -2]
    depth = labels[:, :, -1].astype(np.float64)
    hit = depth > 0
    k = np.clip(np.round(idx).astype(np.int64), 0, len(shapes) + 1)
    mask = np.where(hit, lut[k], 0).astype(np.uint8)
    depth = np.where(hit, depth, np.inf)
    return mask, depth
