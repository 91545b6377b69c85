"""Procedural textures made with numpy: periodic noise, wood grain, table cloths.

Every texture tiles seamlessly (noise is filtered white noise in the Fourier domain, so it is
periodic), is drawn from the ``numpy.random.Generator`` it is given, and is returned as a
float32 array in *linear* RGB (albedo, H×W×3) or a height map (H×W, about 0…1).

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> wood = wood_grain(rng, shape=(64, 256))
>>> wood.shape, wood.dtype, bool(0 < wood.min() and wood.max() < 1)
((64, 256, 3), dtype('float32'), True)
>>> sorted(TABLES)[:3]
['beige linen', 'dark felt', 'dark wood']
"""
from __future__ import annotations

import numpy as np


def noise(rng, shape, scale_px: float = 8.0, aspect: float = 1.0, beta: float = 2.0) -> np.ndarray:
    """Periodic smooth noise, zero mean and unit variance. ``scale_px`` is the feature size
    along the rows (v); ``aspect`` > 1 stretches features along the columns (u)."""
    h, w = shape
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.fftfreq(w)[None, :]
    r2 = (fy * scale_px) ** 2 + (fx * scale_px * aspect) ** 2
    amp = 1.0 / (1.0 + r2) ** (beta / 2.0)
    amp[0, 0] = 0.0
    white = rng.standard_normal((h, w)) + 1j * rng.standard_normal((h, w))
    out = np.fft.ifft2(white * amp).real
    return (out - out.mean()) / (out.std() + 1e-12)


def _mix(a, b, t):
    a = np.asarray(a, np.float32)
    b = np.asarray(b, np.float32)
    return a + (b - a) * t[..., None]


def srgb_to_linear(c):
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def wood_grain(rng, shape=(128, 512), mm_per_px: float = 0.25, light=None, dark=None,
               ring_mm: float | None = None, wander: float = 2.5) -> np.ndarray:
    """Wood seen along the grain: growth rings as stripes along ``u`` (the columns) that
    wander, plus fine fibres. ``light``/``dark`` are sRGB colours (0…1) of early and late
    wood."""
    h, w = shape
    light = srgb_to_linear(light if light is not None else (0.90, 0.76, 0.55))
    dark = srgb_to_linear(dark if dark is not None else (0.72, 0.52, 0.30))
    ring = ring_mm if ring_mm is not None else float(rng.uniform(1.2, 3.0))
    v = np.arange(h)[:, None] * mm_per_px + np.zeros((1, w))
    wander = noise(rng, shape, scale_px=h / 4, aspect=4.0, beta=6.0) * ring * wander
    wiggle = noise(rng, shape, scale_px=8, aspect=6.0, beta=4.0) * ring * 0.15
    r = (v + wander + wiggle) / ring
    phase = r - np.floor(r)
    late = np.clip((phase - 0.62) / 0.3, 0, 1) ** 1.5 * (1 - np.clip((phase - 0.93) / 0.07, 0, 1))
    fibres = noise(rng, shape, scale_px=1.5, aspect=40.0)
    t = np.clip(0.85 * late + 0.10 * fibres + 0.06 * noise(rng, shape, scale_px=h / 4, aspect=1), 0, 1)
    tone = 1.0 + 0.06 * noise(rng, shape, scale_px=h / 2, aspect=0.5)
    img = _mix(light, dark, t) * tone[..., None]
    return np.clip(img, 0.01, 0.95).astype(np.float32)


# ---------------------------------------------------------------- tables
# Every maker draws a 512×512 tile; TABLES gives the tile's size in mm (so features have
# physical sizes: a cloth's grain ~1 mm, a weave's ripples ~7 mm, wood planks 150 mm).
def _cloth(rng, shape, base, var=0.05, grain=6.0):
    n = noise(rng, shape, scale_px=grain) * 0.6 + noise(rng, shape, scale_px=grain * 10) * 0.4
    col = srgb_to_linear(base)[None, None, :] * (1.0 + var * n)[..., None]
    height = 0.5 + 0.15 * noise(rng, shape, scale_px=grain) + 0.1 * noise(rng, shape, scale_px=grain * 6)
    return col, height


def _woven(rng, shape, base, ripple_px=44, weave_px=6, ripple=1.0):
    h, w = shape
    y, x = np.mgrid[0:h, 0:w].astype(float)
    wx = np.sin(2 * np.pi * x / weave_px)
    wy = np.sin(2 * np.pi * y / weave_px)
    weave = np.where(wx * wy > 0, np.abs(wx), np.abs(wy))
    k = int(rng.integers(1, 3))                 # ripples at an angle, periodic in the tile
    phase = 2 * np.pi * (x * k + y * (h // ripple_px)) / w + 1.5 * noise(rng, shape, scale_px=60, beta=4.0)
    wave = 0.5 + 0.5 * np.sin(phase) ** 3
    height = ripple * 0.6 * wave + 0.3 * weave + 0.06 * noise(rng, shape, scale_px=2)
    n = 0.06 * noise(rng, shape, scale_px=3) + 0.10 * (weave - 0.6) + ripple * 0.12 * (wave - 0.5)
    col = srgb_to_linear(base)[None, None, :] * (1.0 + n)[..., None]
    return col, height


def _planks(rng, shape, light, dark, planks=4, wander=(0.4, 1.0)):
    h, w = shape
    img = np.zeros((h, w, 3), np.float32)
    height = np.ones((h, w), np.float32) * 0.5
    edges = np.linspace(0, h, planks + 1).astype(int)
    for a, b in zip(edges[:-1], edges[1:]):
        tint = 1.0 + rng.uniform(-0.12, 0.12)
        g = wood_grain(rng, (b - a, w), mm_per_px=1.0, light=np.clip(np.array(light) * tint, 0, 1),
                       dark=np.clip(np.array(dark) * tint, 0, 1), ring_mm=rng.uniform(6, 16),
                       wander=float(rng.uniform(*wander)))
        img[a:b] = g
        height[a:a + 2] = 0.0
        height[b - 2:b] = 0.0
        img[a:a + 1] *= 0.55
    return img, height


def _table_grey_cloth(rng, shape):
    g = rng.uniform(0.50, 0.66)
    return _cloth(rng, shape, (g, g * rng.uniform(0.99, 1.03), g * rng.uniform(0.97, 1.02)))


def _table_woven(rng, shape):
    g = rng.uniform(0.42, 0.6)
    return _woven(rng, shape, (g, g * rng.uniform(0.95, 1.0), g * rng.uniform(0.92, 1.0)))


def _table_wood(rng, shape):
    return _planks(rng, shape, (0.55, 0.38, 0.24), (0.30, 0.18, 0.09), wander=(0.1, 0.4))


def _table_dark_wood(rng, shape):
    return _planks(rng, shape, (0.40, 0.27, 0.17), (0.17, 0.10, 0.05))


def _table_light_wood(rng, shape):
    return _planks(rng, shape, (0.85, 0.74, 0.58), (0.66, 0.50, 0.32))


def _table_dark_felt(rng, shape):
    return _cloth(rng, shape, (rng.uniform(0.12, 0.2), rng.uniform(0.16, 0.22), rng.uniform(0.14, 0.2)),
                  var=0.08, grain=4.0)


def _table_beige_linen(rng, shape):
    return _woven(rng, shape, (0.82, 0.76, 0.64), ripple_px=40, weave_px=6, ripple=0.3)


def _table_white_laminate(rng, shape):
    g = rng.uniform(0.78, 0.88)
    return _cloth(rng, shape, (g, g, g * rng.uniform(0.97, 1.0)), var=0.015, grain=10.0)


def _table_green_felt(rng, shape):
    return _cloth(rng, shape, (rng.uniform(0.14, 0.2), rng.uniform(0.26, 0.33), rng.uniform(0.17, 0.23)),
                  var=0.08, grain=4.0)


#: name → (maker, tile size in mm, roughness or None for matte, bump scale, textured?)
TABLES = {
    "grey cloth": (_table_grey_cloth, 200.0, None, 0.25, False),
    "woven cloth": (_table_woven, 160.0, None, 0.35, True),
    "wood": (_table_wood, 600.0, 0.3, 0.02, True),
    "dark wood": (_table_dark_wood, 600.0, 0.25, 0.02, True),
    "light wood": (_table_light_wood, 600.0, 0.3, 0.02, False),
    "dark felt": (_table_dark_felt, 150.0, None, 0.2, False),
    "beige linen": (_table_beige_linen, 60.0, None, 0.15, True),
    "white laminate": (_table_white_laminate, 300.0, 0.25, 0.01, False),
    "green felt": (_table_green_felt, 150.0, None, 0.2, False),
}


def table_texture(name: str, rng, size: int = 512):
    """(albedo H×W×3 linear, height H×W) of the table material ``name``."""
    maker = TABLES[name][0]
    col, height = maker(rng, (size, size))
    return np.clip(col, 0.005, 0.95).astype(np.float32), np.asarray(height, np.float32)
