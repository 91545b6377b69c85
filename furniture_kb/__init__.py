"""The furniture domain: table and room scenes from 3-D object sets (thesis 3.4).

The analysis is the engine's; this package supplies what the KBs
``knowledge_bases/furniture.yaml`` and ``room.yaml`` name as ``furniture.<function>``
(:mod:`furniture_kb.functions`), the scene reader (:mod:`furniture_kb.scene`), the report
(:mod:`furniture_kb.report`) and the pictures (:mod:`furniture_kb.drawing`).

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "two-tables.yaml")
>>> with open(path, "w") as fh:  # as examples/furniture/two-tables.yaml
...     _ = fh.write("items:\\n  - {id: t1, type: table1, position: [0.0, 0.0], yaw: 0}\\n"
...                  "  - {id: t2, type: table1, position: [0.0, 0.92], yaw: 0}\\n")
>>> result = analyze_scene(path)
>>> summarize(result)["scenes"][0]["structure"]
'TABLE-SCENE(TABLE1 TABLE1)'
"""
from __future__ import annotations


def analyze_scene(path: str, kb: str = "furniture", **options):
    """Read a scene file with the KB's reader and analyse it (``options`` as for
    :func:`ernest.analyze`: ``max_nodes``, ``max_seconds``, ``k_best``, ``record_tree``).
    Returns the :class:`ernest.AnalysisResult`; :func:`summarize` gives its scenes."""
    import ernest
    knowledge = ernest.load_kb(kb) if isinstance(kb, str) else kb
    reader = knowledge.hooks["reader"]
    dataset = reader.function(path, **reader.args)
    return ernest.analyze(knowledge, dataset, **options)


def summarize(result) -> dict:
    """The detected scenes of a result as plain data (see :func:`furniture_kb.report.summarize`)."""
    from .report import summarize as _summarize
    return _summarize(result)
