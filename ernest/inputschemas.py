"""Checking data files against JSON Schemas, with one-line errors that name the JSON path.

Domains keep their file schemas as package data (``baufix_kb/schemas/*.json``, published
in ``docs/schemas/``) and check what they read with :func:`validate`; the first problem
becomes an :class:`~ernest.errors.InputError` such as
``regions.json: $.regions[3].center: expected an array of 2 numbers, got a string``.
Messages never quote a whole (possibly huge) value.

Examples
--------
>>> schema = {"type": "object", "required": ["items"],
...           "properties": {"items": {"type": "array", "items": {"type": "number"}}}}
>>> validate({"items": [1, 2]}, schema, "x.json")
{'items': [1, 2]}
>>> validate({"items": [1, "two"]}, schema, "x.json")
Traceback (most recent call last):
...
ernest.errors.InputError: x.json: $.items[1]: expected a number, got a string
>>> validate([], schema, "x.json")
Traceback (most recent call last):
...
ernest.errors.InputError: x.json: $: expected an object, got an array
"""
from __future__ import annotations

import json
import re
from functools import lru_cache
from importlib import resources

import jsonschema

from .errors import InputError

__all__ = ["load_schema", "validate", "json_path", "json_type"]

_TYPE_NAMES = {"object": "an object", "array": "an array", "string": "a string",
               "number": "a number", "integer": "an integer", "boolean": "a boolean",
               "null": "null"}


def json_type(value) -> str:
    """The JSON type of a Python value, with its article ("an object", "a string"...)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return f"a {type(value).__name__}"


def json_path(path) -> str:
    """``$.a[3].b`` for the path ``("a", 3, "b")``.

    >>> json_path(["regions", 0, "axis", 1]), json_path(["odd key"])
    ('$.regions[0].axis[1]', '$["odd key"]')
    """
    out = "$"
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", str(p)):
            out += f".{p}"
        else:
            out += "[" + json.dumps(str(p)[:40]) + "]"
    return out


@lru_cache(maxsize=None)
def load_schema(package: str, name: str) -> dict:
    """The JSON Schema ``name`` shipped as package data of ``package`` (in ``schemas/``)."""
    text = resources.files(package).joinpath("schemas", name).read_text(encoding="utf-8")
    schema = json.loads(text)
    jsonschema.validators.validator_for(schema).check_schema(schema)
    return schema


@lru_cache(maxsize=None)
def _validator(schema_text: str):
    schema = json.loads(schema_text)
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


def _short(value, n: int = 40) -> str:
    text = json.dumps(value, default=str) if not isinstance(value, str) else repr(value)
    return text if len(text) <= n else text[:n - 3] + "..."


def _expected(schema: dict) -> str:
    """Words for what a (sub)schema wants, from its type, items and enum."""
    if "const" in schema:
        return _short(schema["const"])
    if "enum" in schema:
        return "one of " + ", ".join(_short(v) for v in schema["enum"])
    if "anyOf" in schema or "oneOf" in schema:
        alts = schema.get("anyOf") or schema.get("oneOf")
        return " or ".join(_expected(a) for a in alts)
    t = schema.get("type")
    if isinstance(t, list):
        return " or ".join(_TYPE_NAMES.get(x, x) for x in t)
    if t == "array":
        n_min, n_max = schema.get("minItems"), schema.get("maxItems")
        items = schema.get("items")
        what = "numbers" if isinstance(items, dict) and items.get("type") == "number" else None
        if n_min is not None and n_min == n_max:
            return f"an array of {n_min} {what or 'items'}"
        return f"an array of {what}" if what else "an array"
    if t:
        return _TYPE_NAMES.get(t, t)
    return "something else"


def _message(error: jsonschema.ValidationError) -> str:
    v, inst, schema = error.validator, error.instance, error.schema
    if v in ("type", "anyOf", "oneOf") or (v in ("minItems", "maxItems") and "items" in schema):
        if v in ("minItems", "maxItems"):
            return f"expected {_expected(schema)}, got {len(inst)} items"
        return f"expected {_expected(schema)}, got {json_type(inst)}"
    if v == "required":
        missing = [k for k in error.validator_value if not isinstance(inst, dict) or k not in inst]
        return f"missing {', '.join(repr(k) for k in missing)}"
    if v in ("enum", "const"):
        return f"expected {_expected(schema)}, got {_short(inst)}"
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        word = {"minimum": "at least", "maximum": "at most", "exclusiveMinimum": "more than",
                "exclusiveMaximum": "less than"}[v]
        return f"must be {word} {error.validator_value}, got {_short(inst)}"
    if v in ("minItems", "maxItems"):
        word = "at least" if v == "minItems" else "at most"
        return f"expected {word} {error.validator_value} items, got {len(inst)}"
    if v in ("minLength", "maxLength"):
        word = "at least" if v == "minLength" else "at most"
        return f"expected a string of {word} {error.validator_value} characters"
    if v == "additionalProperties":
        extra = sorted(set(inst) - set(schema.get("properties", {})))
        return f"unknown key {extra[0]!r}" if extra else "unknown key"
    text = " ".join(str(error.message).split())
    return text if len(text) <= 160 else text[:157] + "..."


def _deepest(error: jsonschema.ValidationError) -> jsonschema.ValidationError:
    """For ``anyOf``/``oneOf``, the alternative's error that got furthest, when all
    alternatives agree on the type (a point with a string inside: say so)."""
    while error.context:
        same_type = [e for e in error.context if e.relative_path or e.validator != "type"]
        if not same_type:
            return error
        error = max(same_type, key=lambda e: len(e.absolute_path))
    return error


def validate(data, schema: dict, file: str | None = None):
    """``data`` if it satisfies ``schema``; else :class:`InputError` naming ``file`` and the
    JSON path of the first problem (the first in document order)."""
    validator = _validator(json.dumps(schema, sort_keys=True))
    errors = list(validator.iter_errors(data))
    if not errors:
        return data
    def order(e):  # document order: region 3 before region 10, keys by name
        return tuple((0, p, "") if isinstance(p, int) else (1, 0, str(p)) for p in e.absolute_path)
    first = _deepest(min(errors, key=order))
    raise InputError(f"{json_path(first.absolute_path)}: {_message(first)}", file)
