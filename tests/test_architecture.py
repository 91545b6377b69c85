"""Layering rules checked on the source: the engine knows no domain, module imports form no cycle."""
from __future__ import annotations

import ast
import pathlib
import re

import networkx as nx

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("ernest", "baufix_kb", "furniture_kb")
DOMAIN_WORDS = re.compile(r"\b(BOLT|CUBE|BAR|RNUT|RHOMBNUT|RING|FELLY|SOCKET|baufix|furniture|TABLE"
                          r"|TABLE-SCENE|CHAIR|SHELF|ROOM-SCENE)\b")


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


def _imports(name: str, path: pathlib.Path) -> set[str]:
    """Modules ``name`` imports, at the top or inside functions: a lazy import still ties the
    two modules together, so it may not close a cycle either."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                up = up[:len(up) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}
    return out


def test_engine_contains_no_domain_word():
    hits = []
    for name, path in _modules():
        if not name.startswith("ernest"):
            continue
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if DOMAIN_WORDS.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not hits, "\n".join(hits)


def test_engine_imports_no_domain_and_modules_form_no_cycle():
    modules = dict(_modules())
    graph = nx.DiGraph()
    for name, path in modules.items():
        graph.add_node(name)
        for target in _imports(name, path):
            if target in modules and target != name:
                graph.add_edge(name, target)
    for name in modules:
        if name.startswith("ernest"):
            assert not any(t.startswith(("baufix_kb", "furniture_kb")) for t in graph.successors(name)), name
    # a package importing its own submodules is no cycle; everything else is
    cycles = [c for c in nx.simple_cycles(graph)
              if not any(a == b.rpartition(".")[0] or b == a.rpartition(".")[0]
                         for a, b in zip(c, c[1:] + c[:1]))]
    assert cycles == []
