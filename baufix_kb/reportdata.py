"""The baufix sections of ``report.html`` (``--html``; the ``report_data`` hook of
``baufix.yaml``): per cluster its degree of assemblage, the plans and mating feature graphs
of its assemblies, the competing labelings, hypotheses for unknown regions, expectations,
and its search tree. Data only; the engine's templates draw it (:mod:`ernest.htmlreport`).

>>> data = report_data({"files": ["annotated.png"], "clusters": [], "assemblies": 0})
>>> data["picture"], data["sections"]
('annotated.png', [])
"""
from __future__ import annotations


def _labelings(cluster: dict) -> dict:
    rows = [[", ".join(f"{rid}→{lab}" for rid, lab in sorted(lab["changed"].items())) or "(as segmented)",
             lab["alpha"], lab["assemblies"], lab["assembled"]] for lab in cluster.get("labelings", [])]
    return {"kind": "table", "title": "alternative labelings (best first)",
            "columns": ["changed labels", "α", "assemblies", "objects assembled"], "rows": rows}


def _hypotheses(cluster: dict) -> dict:
    rows = [[h["region"], ", ".join(h["hypotheses"]), h["reason"]] for h in cluster.get("hypotheses", [])]
    return {"kind": "table", "title": "hypotheses for unknown regions", "empty": "no unknown regions",
            "columns": ["region", "could be", "because"], "rows": rows}


def _expectations(cluster: dict) -> dict:
    rows = [[e["expects"], ", ".join(str(o) for o in e["objects"]), e["from"], e["direction_deg"],
             e["angular_range_deg"]] for e in cluster.get("expectations", [])]
    return {"kind": "table", "title": "expectations", "empty": "nothing expected",
            "columns": ["expects", "between objects", "from (px)", "direction (°)", "range (°)"],
            "rows": rows}


def _search_tree(cluster: dict, files: list) -> dict | None:
    for stem in (f"search_tree_c{cluster['index']}", "search_tree"):
        if f"{stem}.dot" in files or f"{stem}.svg" in files:
            return {"kind": "graph", "title": "search tree", "svg": f"{stem}.svg", "dot": f"{stem}.dot"}
    return None


def report_data(result: dict) -> dict:
    """Report-data hook: the sections of one result (result.json as a dict)."""
    files = result.get("files", [])
    sections = []
    per_cluster = len(result.get("clusters", [])) > 1
    for c in result.get("clusters", []):
        facts = [["degree of assemblage α", f"{c['alpha']:.4g} ({c['assembled']} of {c['size']} objects assembled)"],
                 ["regions", ", ".join(str(r) for r in c["regions"])],
                 ["strategy", c.get("strategy") or "-"]]
        if isinstance(c.get("difficulty"), dict) and "D" in c["difficulty"]:
            facts.append(["difficulty D", c["difficulty"]["D"]])
        if c.get("partial"):
            facts.append(["partial", "a budget ended before the search did"])
        for e in c.get("errors", []):
            facts.append(["not a plan", e])
        blocks = [{"kind": "facts", "rows": facts}]
        for a in c.get("assemblies", []):
            blocks.append({"kind": "pre", "title": f"plan of {a['name']} ({a['bolts']} bolts)", "text": a["plan"]})
            blocks.append({"kind": "graph", "title": f"mating feature graph of {a['name']}",
                           "svg": f"mfg_{a['name']}.svg", "dot": f"mfg_{a['name']}.dot"})
        blocks += [_labelings(c), _hypotheses(c), _expectations(c)]
        tree = _search_tree(c, files) if per_cluster or c is result["clusters"][0] else None
        if tree is not None:
            blocks.append(tree)
        sections.append({"title": f"cluster {c['index']}: {len(c.get('assemblies', []))} assemblies, "
                                  f"α {c['alpha']:.4g}", "blocks": blocks})
    return {"picture": "annotated.png" if "annotated.png" in files else None,
            "facts": [["clusters", len(result.get("clusters", []))],
                      ["assemblies", result.get("assemblies", 0)]],
            "sections": sections, "search_tree_shown": True}
