"""A module as it was at an earlier git revision, loaded into this process for side-by-side
timing (the benchmarks compare against the implementation they replaced)."""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tempfile


def module_at(rev: str, path: str, name: str):
    """The file ``path`` of revision ``rev`` imported as module ``name`` (a dotted name inside
    a package, e.g. ``baufix_kb.andor_previous``, lets its relative imports resolve)."""
    here = os.path.dirname(os.path.abspath(__file__))
    text = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=here, check=True,
                          capture_output=True, text=True).stdout
    folder = tempfile.mkdtemp(prefix="ernest-previous-")
    file = os.path.join(folder, os.path.basename(path))
    with open(file, "w", encoding="utf-8") as fh:
        fh.write(text)
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
