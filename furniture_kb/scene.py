"""Scene files: sets of 3-D furniture models, read into an :class:`ernest.Dataset`.

A scene file (YAML or JSON, see ``docs/formats.md``, "Furniture scene files") lists items
with ``id``, ``type``, ``position``, ``yaw`` and optional ``size``. What a type *is* -- the
concept it instantiates, its nominal size, its virtual mating features in object
coordinates -- is data of the knowledge base (``data.types``), handed to the reader as the
hook's ``types`` argument. The reader places each item's features in world coordinates
(thesis 3.4.2, Fig. 3.27(b)), so the analysis' hooks only measure distances.

Examples
--------
>>> types = {"stool": {"concept": "STOOL", "size": [0.4, 0.4, 0.5],
...          "features": [{"name": "front", "kind": "front", "at": [0.2, 0, 0.5]}]}}
>>> ds = parse_scene("items:\\n  - {id: s1, type: stool, position: [1, 0], yaw: 90}\\n", types)
>>> p = ds.primitives[0]
>>> p.concept, p.data["features"]["front"]["at"]
('STOOL', [1.0, 0.2, 0.5])
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Mapping

from ernest import Dataset, Primitive
from ernest.errors import InputError, KnowledgeBaseError
from ernest.textfiles import read_text
from ernest.yamlmarks import load_yaml

from .geometry import to_world

ITEM_KEYS = ("id", "type", "position", "yaw", "size", "label")
TOP_KEYS = ("scene", "description", "units", "items")
#: Limits of a scene file (docs/formats.md): coordinates within +-MAX_COORDINATE metres,
#: sizes from MIN_SIZE to MAX_SIZE metres, yaw within +-MAX_YAW degrees, at most MAX_ITEMS items.
MAX_COORDINATE = 10_000.0
MIN_SIZE, MAX_SIZE = 1e-3, 1_000.0
MAX_YAW = 36_000.0
MAX_ITEMS = 10_000


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _vector(value, n_min: int, n_max: int) -> list[float] | None:
    if not isinstance(value, list) or not n_min <= len(value) <= n_max:
        return None
    if not all(_is_number(v) for v in value):
        return None
    return [float(v) for v in value]


def check_types(types: Mapping[str, Any]) -> dict[str, dict]:
    """Validate the KB's type table (``data.types``); returns it normalised.

    Each type: ``concept`` (the primitive concept its items instantiate), ``size`` ``[length, width, height]`` (metres, all > 0), ``shape`` (a drawing
    hint: ``table``, ``chair``, ``box``...; default ``box``) and ``features``: a list of
    ``{name, kind, at: [x, y, z]}`` in object coordinates for the nominal size.
    """
    if not isinstance(types, Mapping) or not types:
        raise KnowledgeBaseError("the scene reader needs a non-empty 'types' table (data.types)")
    out = {}
    for name, spec in types.items():
        where = f"type {name!r}"
        if not isinstance(spec, Mapping):
            raise KnowledgeBaseError(f"{where}: expected a mapping")
        size = _vector(spec.get("size"), 3, 3)
        if size is None or min(size) <= 0:
            raise KnowledgeBaseError(f"{where}: 'size' must be 3 positive numbers")
        feats = []
        names = set()
        for f in spec.get("features") or []:
            at = _vector(f.get("at") if isinstance(f, Mapping) else None, 3, 3)
            if at is None or not isinstance(f.get("name"), str) or not isinstance(f.get("kind"), str):
                raise KnowledgeBaseError(f"{where}: each feature needs 'name', 'kind' and 'at' [x, y, z]")
            if f["name"] in names:
                raise KnowledgeBaseError(f"{where}: duplicate feature {f['name']!r}")
            names.add(f["name"])
            feats.append({"name": f["name"], "kind": f["kind"], "at": at})
        concept = spec.get("concept")
        if not isinstance(concept, str) or not concept:
            raise KnowledgeBaseError(f"{where}: 'concept' must name a concept of the KB")
        out[str(name)] = {"concept": concept, "size": size,
                          "shape": str(spec.get("shape", "box")), "features": feats}
    return out


def item_features(type_spec: Mapping[str, Any], position, yaw: float, size) -> dict[str, dict]:
    """The virtual mating features of one item in world coordinates, by name. Feature
    positions scale with the item's size relative to the type's nominal size."""
    scale = [s / n for s, n in zip(size, type_spec["size"])]
    return {f["name"]: {"kind": f["kind"], "at": to_world(f["at"], position, yaw, scale)}
            for f in type_spec["features"]}


def parse_scene(text: str, types: Mapping[str, Any], file: str | None = None) -> Dataset:
    """Parse scene text (YAML or JSON) against a type table; see :func:`read_scene`."""
    table = check_types(types)
    data, marks = load_yaml(text, file)
    if data is None:
        raise InputError("empty scene file", file, 1, 1)
    if not isinstance(data, dict):
        raise marks.error(InputError, "a scene file must be a mapping with a list 'items'", ())
    for key in data:
        if key not in TOP_KEYS:
            raise marks.error(InputError, f"unknown key {key!r} (expected one of: {', '.join(TOP_KEYS)})",
                              (key,), key=True)
    items = data.get("items")
    if not isinstance(items, list):
        raise marks.error(InputError, "a scene file needs a list 'items'", ("items",))
    if len(items) > MAX_ITEMS:
        raise marks.error(InputError, f"too many items ({len(items)}; the limit is {MAX_ITEMS})", ("items",))
    prims: list[Primitive] = []
    seen: set[str] = set()
    for k, item in enumerate(items):
        path = ("items", k)

        def err(message, sub=(), key=False):
            return marks.error(InputError, f"item {k + 1}: {message}", path + tuple(sub), key)
        if not isinstance(item, dict):
            raise err("expected a mapping with id, type, position")
        for key in item:
            if key not in ITEM_KEYS:
                raise err(f"unknown key {key!r} (expected one of: {', '.join(ITEM_KEYS)})", (key,), True)
        for key in ("id", "type", "position"):
            if key not in item:
                raise err(f"missing {key!r}")
        if not isinstance(item["id"], (str, int)) or isinstance(item["id"], bool) or str(item["id"]) == "":
            raise err("'id' must be a non-empty string or an integer", ("id",))
        pid = str(item["id"])
        if pid in seen:
            raise err(f"duplicate id {pid!r}", ("id",))
        seen.add(pid)
        tname = item["type"]
        if not isinstance(tname, str) or tname not in table:
            raise err(f"unknown type {tname!r} (known: {', '.join(sorted(table))})", ("type",))
        spec = table[tname]
        pos = _vector(item["position"], 2, 3)
        if pos is None:
            raise err("'position' must be [x, y] or [x, y, z] (numbers, metres)", ("position",))
        if max(abs(v) for v in pos) > MAX_COORDINATE:
            raise err(f"'position' out of range (at most {MAX_COORDINATE:g} m from the origin)", ("position",))
        if len(pos) == 2:
            pos.append(0.0)
        yaw = item.get("yaw", 0.0)
        if not _is_number(yaw):
            raise err("'yaw' must be a number (degrees)", ("yaw",))
        if abs(yaw) > MAX_YAW:
            raise err(f"'yaw' out of range (at most {MAX_YAW:g} degrees)", ("yaw",))
        size = spec["size"]
        if "size" in item:
            size = _vector(item["size"], 3, 3)
            if size is None or min(size) <= 0:
                raise err("'size' must be 3 positive numbers [length, width, height]", ("size",))
            if min(size) < MIN_SIZE or max(size) > MAX_SIZE:
                raise err(f"'size' out of range ({MIN_SIZE:g} to {MAX_SIZE:g} m)", ("size",))
        line, _ = marks.at(path)
        prims.append(Primitive(pid, spec["concept"], {
            "type": tname, "position": pos, "yaw": float(yaw), "size": list(size),
            "shape": spec["shape"], "label": str(item.get("label", pid)), "line": line,
            "features": item_features(spec, pos, float(yaw), size)}))
    meta = {"scene": str(data.get("scene", "")), "description": str(data.get("description", "")),
            "file": file}
    return Dataset(prims, meta, source=file)


def read_scene(path: str, types: Mapping[str, Any] | None = None) -> Dataset:
    """Reader hook: a scene file -> :class:`ernest.Dataset` (one primitive per item, in
    file order; primitive data: ``type``, ``position``, ``yaw``, ``size``, ``shape``,
    ``label``, ``line`` and ``features`` name -> ``{kind, at}`` in world coordinates).

    Raises
    ------
    InputError
        unreadable, empty or malformed files, unknown types, duplicate ids -- with file,
        line and column.
    """
    text = read_text(path, "scene file")
    if not text.strip():
        raise InputError("empty scene file", path)
    return parse_scene(text, types or {}, path)
