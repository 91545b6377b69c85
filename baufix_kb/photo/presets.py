"""Difficulty presets of photo renders (the groups of ``../shared/photos``).

- ``a``: one assembly, camera at about 70°, soft light, a plain table, no loose parts;
- ``b``: one or two assemblies and loose parts, 50–70°, medium light;
- ``c``: about 45°, parts touching, a hard (small) key light, a textured table, JPEG.

Ranges are (low, high) and drawn uniformly; tables are picked at random from the list.

>>> sorted(PRESETS)
['a', 'b', 'c']
>>> PRESETS["c"].elevation
(43.0, 47.0)
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Preset:
    elevation: tuple            # camera elevation, degrees
    assemblies: tuple           # number of assemblies (random_scene)
    bolts: tuple                # bolts per assembly (random_scene)
    loose: tuple                # number of loose parts (random_scene)
    extent_mm: tuple            # table area the scene builder spreads things over
    gap_mm: float               # least gap between items (0: they may touch)
    light_elevation: tuple      # key light elevation, degrees
    light_size_m: tuple         # side of the square key light, metres
    env: tuple                  # constant environment radiance
    tables: tuple               # table materials to pick from
    jpeg: tuple | None          # JPEG quality range, None: PNG only
    read_noise: tuple           # sensor read noise (linear units)
    full_well: tuple            # electrons at white (shot noise = sqrt(signal))
    clutter: tuple = (0, 0)     # objects that are not parts (coins, paper, pencils, erasers)
    samples: int = 16           # default samples per pixel


PRESETS = {
    "a": Preset(elevation=(65.0, 75.0), assemblies=(1, 1), bolts=(1, 3), loose=(0, 0), extent_mm=(300.0, 220.0), gap_mm=15.0,
                light_elevation=(50.0, 70.0), light_size_m=(0.35, 0.6), env=(0.4, 0.65),
                tables=("grey cloth", "grey cloth", "light wood", "dark felt", "white laminate"), jpeg=None,
                read_noise=(0.001, 0.003), full_well=(3000.0, 8000.0)),
    "b": Preset(elevation=(50.0, 70.0), assemblies=(1, 2), bolts=(1, 4), loose=(2, 4), extent_mm=(420.0, 320.0), gap_mm=10.0,
                light_elevation=(40.0, 65.0), light_size_m=(0.2, 0.6), env=(0.3, 0.65),
                tables=("grey cloth", "grey cloth", "light wood", "dark felt", "beige linen",
                        "white laminate", "green felt"),
                jpeg=(88, 97), read_noise=(0.002, 0.004), full_well=(2000.0, 6000.0)),
    "c": Preset(elevation=(43.0, 47.0), assemblies=(1, 2), bolts=(2, 5), loose=(3, 5), extent_mm=(240.0, 180.0), gap_mm=0.0,
                light_elevation=(30.0, 45.0), light_size_m=(0.04, 0.08), env=(0.15, 0.25),
                tables=("woven cloth", "wood", "dark wood", "beige linen"), jpeg=(75, 90),
                read_noise=(0.003, 0.006), full_well=(1000.0, 3000.0), clutter=(1, 3)),
}


def preset(name: str) -> Preset:
    from ernest.errors import UsageError
    try:
        return PRESETS[name]
    except KeyError:
        raise UsageError(f"unknown difficulty {name!r}; one of {', '.join(sorted(PRESETS))}") from None
