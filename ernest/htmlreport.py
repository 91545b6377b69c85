"""``--html``: ``report.html`` per input and ``index.html`` per batch (docs/report.md).

The pages are Jinja2 templates (``ernest/templates/``); this module only gathers data.
Every picture is inlined as a ``data:`` URI, so a page is one file that opens from disk
without a server. The input report shows the generic parts of a result (the input's
picture, the search tree, result.json) and the sections the KB's ``report_data`` hook gives
as data: a list of ``{"title", "blocks": [...]}`` whose blocks are

- ``{"kind": "graph", "title", "svg": FILE, "dot": FILE}``: a drawing (zoomable); where the
  SVG is missing (graphviz's ``dot`` was not installed) the page says so and shows the DOT;
- ``{"kind": "table", "title", "columns": [...], "rows": [[...]], "empty": TEXT}``;
- ``{"kind": "facts", "title", "rows": [[key, value]]}``, ``{"kind": "pre"|"text", "text"}``,
  ``{"kind": "image", "title", "file": FILE}``;

and a ``picture`` (a file of the result folder). FILE names are relative to the result folder.

>>> data_uri(b"<svg/>", "x.svg")
'data:image/svg+xml;base64,PHN2Zy8+'
"""
from __future__ import annotations

import base64
import io
import json
import os
from functools import lru_cache

from .cliutil import write_text

_TYPES = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
          ".gif": "image/gif"}
#: longest side of a thumbnail in index.html (pixels)
THUMB_PX = 240
_NUMERIC = ("clusters", "assemblies", "alpha", "D", "seconds")


@lru_cache(maxsize=1)
def _env():
    import jinja2
    return jinja2.Environment(loader=jinja2.PackageLoader(__package__ or "ernest", "templates"),
                              autoescape=True, trim_blocks=True, lstrip_blocks=True)


def _render(template: str, **data) -> str:
    from importlib import metadata
    try:
        version = metadata.version("ernest")
    except metadata.PackageNotFoundError:  # pragma: no cover - run from a source tree
        version = "?"
    return _env().get_template(template).render(version=version, **data)


def data_uri(data: bytes, name: str) -> str:
    """``data`` as a ``data:`` URI of the type ``name``'s suffix says."""
    kind = _TYPES.get(os.path.splitext(name)[1].lower(), "application/octet-stream")
    return f"data:{kind};base64,{base64.b64encode(data).decode('ascii')}"


def _read(folder: str, name: str | None) -> bytes | None:
    if not name:
        return None
    rel = os.path.normpath(name)
    path = os.path.join(folder, rel)
    if os.path.isabs(rel) or rel.split(os.sep)[0] == ".." or not os.path.isfile(path):
        return None   # only files of the result folder go into a page
    with open(path, "rb") as fh:
        return fh.read()


def _drawing(folder: str, block: dict) -> dict:
    """A graph block with its SVG inlined, or its DOT text where the SVG is missing."""
    out = dict(block, kind="graph", svg=None, dot=None, missing=block.get("svg") or block.get("dot"))
    svg = _read(folder, block.get("svg"))
    if svg is not None:
        out["svg"] = data_uri(svg, "x.svg")
        return out
    dot = _read(folder, block.get("dot"))
    if dot is not None:
        out["dot"] = dot.decode("utf-8", "replace")
    return out


def _block(folder: str, block: dict) -> dict:
    kind = block.get("kind")
    if kind == "graph":
        return _drawing(folder, block)
    if kind == "image":
        data = _read(folder, block.get("file"))
        return dict(block, src=data_uri(data, block["file"]) if data else "")
    if kind == "table":
        return dict(block, rows=[[_cell(v) for v in row] for row in block.get("rows", [])])
    return dict(block)


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value, ensure_ascii=False)
    return "" if value is None else str(value)


def report_data(kb, result: dict) -> dict:
    """The KB's ``report_data`` hook on ``result`` (``{}`` without one)."""
    comp = kb.hooks.get("report_data") if kb is not None else None
    if comp is None:
        return {}
    return dict(comp.function(result, **dict(comp.args)) or {})


def _picture(result: dict, data: dict, folder: str) -> str | None:
    """The input's picture: the one the KB's report data names, else the first PNG that
    result.json lists, else the first PNG in the folder."""
    if data.get("picture"):
        return data["picture"]
    listed = next((f for f in result.get("files", []) if f.lower().endswith(".png")), None)
    if listed is None and os.path.isdir(folder):
        listed = next((f for f in sorted(os.listdir(folder)) if f.lower().endswith(".png")), None)
    return listed


def input_report(kb, result: dict, folder: str) -> str:
    """The text of ``report.html`` for the result in ``folder`` (result.json as ``result``)."""
    data = report_data(kb, result)
    name = _picture(result, data, folder)
    picture = _read(folder, name)
    files = result.get("files", [])
    tree = None
    if "search_tree.svg" in files or "search_tree.dot" in files:
        tree = _drawing(folder, {"title": "search tree", "svg": "search_tree.svg", "dot": "search_tree.dot"})
    sections = [dict(s, blocks=[_block(folder, b) for b in s.get("blocks", [])])
                for s in data.get("sections", [])]
    text = json.dumps(result, indent=2, ensure_ascii=False)
    return _render("report.html.j2", input=result.get("input", ""), kb=result.get("kb", ""),
                   interpreted=bool(result.get("interpreted")), partial=bool(result.get("partial")),
                   facts=[(k, _cell(v)) for k, v in data.get("facts", [])],
                   picture=data_uri(picture, name) if picture else None,
                   sections=sections, search_tree=tree if not data.get("search_tree_shown") else None,
                   result_text=text, result_bytes=len(text.encode("utf-8")))


def write_input_report(kb, result: dict, folder: str) -> str:
    """Write ``folder/report.html``; returns its path."""
    path = os.path.join(folder, "report.html")
    write_text(path, input_report(kb, result, folder))
    return path


# ---------------------------------------------------------------------------- the index

def _thumbnail(data: bytes) -> str | None:
    import cv2
    import numpy as np
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        return None
    h, w = image.shape[:2]
    scale = min(1.0, THUMB_PX / max(h, w))
    small = cv2.resize(image, (max(1, round(w * scale)), max(1, round(h * scale))),
                       interpolation=cv2.INTER_AREA)
    ok, jpeg = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, 85])
    return data_uri(jpeg.tobytes(), "t.jpg") if ok else None


def _figure_uri(fig) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    return data_uri(buf.getvalue(), "p.png")


def summary_plots(rows: list[dict]) -> list[dict]:
    """Three matplotlib plots: inputs by status, α of the analysed inputs, seconds per input."""
    from matplotlib.figure import Figure
    plots = []
    statuses = ("ok", "none", "error")
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.bar(statuses, [sum(r["status"] == s for r in rows) for s in statuses],
           color=["#4c9a2a", "#e0a030", "#c0392b"])
    ax.set_title("inputs by status")
    fig.tight_layout()
    plots.append({"title": "inputs by status", "src": _figure_uri(fig)})
    for column, title in (("alpha", "degree of assemblage α (mean over clusters)"),
                          ("seconds", "seconds per input")):
        values = [float(r[column]) for r in rows if isinstance(r.get(column), (int, float))]
        if not values:
            continue
        fig = Figure(figsize=(4, 3))
        ax = fig.add_subplot()
        ax.hist(values, bins=min(20, max(5, len(values))), color="#3b6ea5")
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("inputs")
        fig.tight_layout()
        plots.append({"title": title, "src": _figure_uri(fig)})
    return plots


def write_index(out: str, rows: list[dict], names: list[str], columns: tuple, kb=None) -> str:
    """Write ``out/index.html``: summary plots, the table of ``columns`` (sortable; each
    analysed input links to its report.html) and thumbnails of the inputs' pictures."""
    table, thumbs = [], []
    for row, name in zip(rows, names):
        folder = os.path.join(out, name)
        link = f"{name}/report.html" if os.path.isfile(os.path.join(folder, "report.html")) else None
        table.append({"status": row["status"], "link": link,
                      "cells": {c: _cell(row.get(c, "")) for c in columns}})
        if row["status"] == "error":
            continue
        try:
            with open(os.path.join(folder, "result.json"), encoding="utf-8") as fh:
                result = json.load(fh)
        except (OSError, ValueError):
            continue
        data = _read(folder, _picture(result, report_data(kb, result), folder))
        src = _thumbnail(data) if data else None
        if src:
            thumbs.append({"input": row["input"], "status": row["status"], "src": src,
                           "link": link or f"{name}/result.json"})
    counts = {"inputs": len(rows), **{s: sum(r["status"] == s for r in rows) for s in ("ok", "none", "error")}}
    text = _render("index.html.j2", title=os.path.basename(os.path.abspath(out)), counts=counts,
                   plots=summary_plots(rows), columns=columns, numeric=_NUMERIC, rows=table,
                   thumbs=thumbs)
    path = os.path.join(out, "index.html")
    write_text(path, text)
    return path
