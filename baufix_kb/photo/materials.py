"""Materials of the kit and of the table, as Mitsuba BSDF dictionaries.

Plastic parts are a rough dielectric coating over a coloured diffuse base (Mitsuba's
``roughplastic``): highlights keep the light's colour, the body keeps the part's. Every
part gets its own small jitter of hue, saturation, brightness and roughness, so a learned
classifier cannot key on one exact RGB value. Bars are lacquered wood: the same coating
over a procedural grain bitmap, different for every bar.

Examples
--------
>>> import numpy as np
>>> rgb = jitter_colour("red", np.random.default_rng(1))
>>> bool(rgb[0] > 5 * rgb[1])
True
"""
from __future__ import annotations

import colorsys

import numpy as np

from .textures import TABLES, srgb_to_linear, table_texture, wood_grain

#: base colours of the kit's plastic, sRGB 0…1 (albedo; what a white-balanced photo shows
#: for a face lit head-on by a neutral light)
KIT_SRGB = {
    "red": (0.88, 0.10, 0.09),
    "orange": (0.95, 0.38, 0.05),
    "yellow": (0.96, 0.86, 0.10),
    "green": (0.10, 0.48, 0.16),
    "blue": (0.10, 0.30, 0.76),
    "purple": (0.50, 0.20, 0.58),
    "ivory": (0.92, 0.88, 0.76),
}


def jitter_colour(colour: str, rng, hue=0.015, sat=0.08, val=0.08) -> np.ndarray:
    """Linear RGB albedo of kit colour ``colour`` with a random jitter."""
    r, g, b = KIT_SRGB.get(colour, KIT_SRGB["ivory"])
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    h = (h + rng.uniform(-hue, hue)) % 1.0
    s = float(np.clip(s * (1 + rng.uniform(-sat, sat)), 0, 1))
    v = float(np.clip(v * (1 + rng.uniform(-val, val)), 0, 1))
    return np.clip(srgb_to_linear(colorsys.hsv_to_rgb(h, s, v)), 0.003, 0.9)


def _bitmap(mi, array, to_uv=None):
    d = {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(array, dtype=np.float32)),
         "raw": True, "filter_type": "bilinear", "wrap_mode": "repeat"}
    if to_uv is not None:
        d["to_uv"] = to_uv
    return d


def plastic_bsdf(mi, colour: str, rng) -> dict:
    rgb = jitter_colour(colour, rng)
    return {"type": "roughplastic", "distribution": "ggx",
            "alpha": float(rng.uniform(0.05, 0.16)), "int_ior": float(rng.uniform(1.46, 1.55)),
            "diffuse_reflectance": {"type": "rgb", "value": [float(c) for c in rgb]},
            "nonlinear": True}


WOOD_TILE_MM = (240.0, 60.0)     # the grain bitmap covers this many mm along u and v


def wood_bsdf(mi, rng) -> dict:
    """Lacquered beech with a grain bitmap of its own (uv in mm, see ``meshprep``)."""
    shade = rng.uniform(0.9, 1.05)
    light = np.clip(np.array([0.97, 0.86, 0.66]) * shade + rng.uniform(-0.03, 0.03, 3), 0, 1)
    dark = np.clip(np.array([0.74, 0.50, 0.26]) * shade + rng.uniform(-0.03, 0.03, 3), 0, 1)
    tex = wood_grain(rng, shape=(160, 640), mm_per_px=WOOD_TILE_MM[1] / 160, light=light, dark=dark,
                     wander=float(rng.uniform(0.2, 0.8)), ring_mm=float(rng.uniform(2.5, 5.0)))
    to_uv = mi.ScalarTransform4f().scale([1.0 / WOOD_TILE_MM[0], 1.0 / WOOD_TILE_MM[1], 1.0]) \
        .translate([float(rng.uniform(0, 500)), float(rng.uniform(0, 500)), 0.0])
    return {"type": "roughplastic", "distribution": "ggx",
            "alpha": float(rng.uniform(0.18, 0.35)), "int_ior": 1.5, "nonlinear": True,
            "diffuse_reflectance": _bitmap(mi, tex, to_uv)}


def part_bsdf(mi, part, rng) -> dict:
    if part.material == "wood" or part.color == "wood":
        return wood_bsdf(mi, rng)
    return plastic_bsdf(mi, part.color, rng)


def table_bsdf(mi, name: str, rng, extent_mm: float) -> dict:
    """The table's BSDF for a rectangle of side ``extent_mm`` (uv 0…1 across it)."""
    _maker, tile_mm, rough, bump, _textured = TABLES[name]
    albedo, height = table_texture(name, rng, 512)
    reps = extent_mm / tile_mm
    to_uv = mi.ScalarTransform4f().scale([reps, reps, 1.0]).rotate([0, 0, 1], float(rng.uniform(0, 360)))
    refl = _bitmap(mi, albedo, to_uv)
    if rough is None:
        base = {"type": "diffuse", "reflectance": refl}
    else:
        base = {"type": "roughplastic", "distribution": "ggx", "alpha": rough, "nonlinear": True,
                "diffuse_reflectance": refl}
    if not bump:
        return base
    return {"type": "bumpmap", "arbitrary": _bitmap(mi, height[..., None].repeat(3, axis=2), to_uv),
            "scale": float(bump), "bsdf": base}
