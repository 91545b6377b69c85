"""Batches: one analysis job (:mod:`ernest.job`) per input, a folder of results per input
and one table over all of them (``ernest analyze A B C|FOLDER|'GLOB' --out DIR``).

The pieces, each a plain function:

- :func:`find_inputs`: files, folders (their regular files, not recursive) and glob patterns
  → the inputs, in a stable order. A KB's ``inputs`` hook may leave out side files of a
  folder (``inputs(path) -> bool``); without it every visible regular file is an input.
- :func:`result_names`: one result folder name per input, unique within the batch.
- :class:`Task`, :func:`run_task`: what a worker does for one input, given by path or by value
  (its bytes). The job runs in a private temporary folder; the worker returns the files
  it wrote (name → bytes), so workers need not share the client's filesystem.
- :func:`store_result`: the client writes those files into ``DIR/NAME/`` through a
  temporary folder that is renamed when complete: a killed batch leaves only whole results.
- :func:`row_of`, :func:`write_table`: the table ``results.csv`` (and ``results.parquet``
  where pyarrow is installed).

Result files hold no time: every ``seconds`` of ``result.json`` moves to ``timings.json``
(:func:`split_timings`), so the same batch gives the same ``result.json`` byte for byte
whichever workers ran it.

>>> result_names(["a/x.png", "b/x.png", "b/y.json"])
['a_x.png', 'b_x.png', 'b_y.json']
>>> split_timings({"seconds": 1.5, "stats": {"seconds": 0.2, "nodes": 3}})
({'stats': {'nodes': 3}}, {'seconds': 1.5, 'stats/seconds': 0.2})
"""
from __future__ import annotations

import csv
import glob
import io
import os
import shutil
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Iterable

from .errors import ErnestError, InputError, UsageError

#: columns of results.csv, in order (docs/batch.md)
COLUMNS = ("input", "status", "clusters", "assemblies", "alpha", "D", "seconds", "error")
#: the time-dependent values of a result (everything else is the same on every run)
TIMINGS = "timings.json"
#: prefix of the folders a result is written to before it is renamed into place
TMP_PREFIX = ".ernest-tmp-"
_GLOB_CHARS = set("*?[")


# ---------------------------------------------------------------------------- inputs

def is_batch(inputs: list[str]) -> bool:
    """More than one input, a folder or a glob pattern makes a batch."""
    return len(inputs) != 1 or os.path.isdir(inputs[0]) or _is_pattern(inputs[0])


def _is_pattern(spec: str) -> bool:
    return not os.path.exists(spec) and bool(_GLOB_CHARS & set(spec))


def accepts_of(kb):
    """The KB's ``inputs`` hook as ``accepts(path) -> bool`` (None without one): which files
    of a folder are inputs, not side files such as an image's ground truth."""
    comp = kb.hooks.get("inputs")
    if comp is None:
        return None
    return lambda path: bool(comp.function(path, **dict(comp.args)))


def find_inputs(specs: Iterable[str], accepts=None) -> list[str]:
    """The inputs ``specs`` name: a file as it is, a folder's visible regular files (sorted
    by name; ``accepts(path)`` may leave side files out), a glob pattern's matches (sorted;
    ``**`` recurses). An input named twice counts once; a spec that names nothing is a
    :class:`~ernest.errors.UsageError`."""
    found: list[str] = []
    for spec in specs:
        if os.path.isdir(spec):
            names = sorted(n for n in os.listdir(spec) if not n.startswith("."))
            paths = [os.path.join(spec, n) for n in names]
            paths = [p for p in paths if os.path.isfile(p) and (accepts is None or accepts(p))]
        elif _is_pattern(spec):
            paths = sorted(p for p in glob.glob(spec, recursive=True) if os.path.isfile(p))
            if not paths:
                raise UsageError(f"{spec}: no file matches this pattern")
        elif os.path.exists(spec) or spec == "-":
            paths = [spec]
        else:
            raise InputError("no such file", spec)
        found.extend(paths)
    seen, out = set(), []
    for p in found:
        key = os.path.normpath(p)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def result_names(inputs: list[str]) -> list[str]:
    """One folder name per input: its path below the inputs' common folder with ``/`` as
    ``_``; a clash gets ``~2``, ``~3``, ... in input order."""
    if not inputs:
        return []
    absolute = [os.path.abspath(p) for p in inputs]
    base = os.path.dirname(absolute[0]) if len(absolute) == 1 else os.path.commonpath(
        [os.path.dirname(p) for p in absolute])
    names, used = [], set()
    for p in absolute:
        name = os.path.relpath(p, base).replace(os.sep, "_").lstrip(".") or "input"
        stem, k = name, 2
        while name in used:
            name, k = f"{stem}~{k}", k + 1
        used.add(name)
        names.append(name)
    return names


# ---------------------------------------------------------------------------- one input

@dataclass(frozen=True)
class Task:
    """One input of a batch, as it travels to a worker: the KB (bundled name or file, with
    its text when the file travels by value), the input by path or by value, the job's
    options, and whether to write report.html."""

    kb: str
    input: str
    name: str
    path: str | None = None
    data: bytes | None = None
    kb_text: str | None = None
    modules: tuple = ()
    options: tuple = ()
    html: bool = False
    threads: int = 0      # threads of the worker's native libraries; 0 leaves them alone


@dataclass
class Outcome:
    """What a worker sends back: the row of the table, and the files of the result folder
    (none for an input that failed)."""

    name: str
    row: dict
    files: dict = field(default_factory=dict)
    pid: int = 0
    peak_mb: float = 0.0


@lru_cache(maxsize=8)
def _kb(kb: str, kb_text: str | None, modules: tuple):
    from .kbload import load_kb, loads_kb
    if kb_text is not None:
        return loads_kb(kb_text, kb, modules=modules)
    return load_kb(kb, modules=modules)


def split_timings(data: Any, prefix: str = "") -> tuple[Any, dict]:
    """``data`` without its ``seconds`` keys, and those values by their path."""
    timings: dict = {}
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            here = f"{prefix}{k}"
            if k == "seconds" and isinstance(v, (int, float)):
                timings[here] = v
                continue
            out[k], sub = split_timings(v, here + "/")
            timings.update(sub)
        return out, timings
    if isinstance(data, list):
        out_list = []
        for i, v in enumerate(data):
            item, sub = split_timings(v, f"{prefix}{i}/")
            out_list.append(item)
            timings.update(sub)
        return out_list, timings
    return data, timings


def relocate(data: Any, places: dict) -> Any:
    """``data`` with every string that names a place of ``places`` (a private folder or
    file of the worker) renamed: a file below the output folder by its path relative to
    it, the input's temporary copy by the input's name.

    >>> relocate({"files": ["/tmp/w/out/a.png"], "input": "/tmp/w/in/x.png"},
    ...          {"/tmp/w/out": "", "/tmp/w/in/x.png": "x.png"})
    {'files': ['a.png'], 'input': 'x.png'}
    """
    if isinstance(data, dict):
        return {k: relocate(v, places) for k, v in data.items()}
    if isinstance(data, list):
        return [relocate(v, places) for v in data]
    if isinstance(data, str):
        for where, name in places.items():
            if data == where:
                return name
            if data.startswith(where + os.sep) and not name:
                return data[len(where) + 1:]
    return data


def _peak_mb() -> float:
    from .cliutil import _peak_mb
    return round(_peak_mb(), 1)


def _message(exc: BaseException, where: str, label: str) -> str:
    text = " ".join(str(exc).split()) if isinstance(exc, ErnestError) else \
        f"internal error: {type(exc).__name__}: {' '.join(str(exc).split())}"
    return text.replace(where, label) if where != label else text


def limit_threads(threads: int) -> None:
    """Give OpenCV's thread pool at most ``threads`` threads (0: leave it alone).

    N single-threaded workers on N cores beat N workers whose libraries each start a
    thread per core and compete for the same cores (docs/batch.md, "Threads").
    """
    if threads > 0:
        import cv2
        if cv2.getNumThreads() != threads:
            cv2.setNumThreads(threads)


def run_task(task: Task) -> Outcome:
    """Run the job of one input in a private temporary folder and return its row and files.
    Never raises for a bad input: its one-line error is the row's ``error``."""
    import tempfile
    from .api import job_report
    from .cliutil import json_text
    limit_threads(task.threads)
    start = time.perf_counter()
    row = {"input": task.input, "status": "error"}
    with tempfile.TemporaryDirectory(prefix="ernest-job-") as tmp:
        path = task.path or task.input
        if task.data is not None:  # by value: the reader gets a file of the same name
            os.mkdir(os.path.join(tmp, "in"))
            path = os.path.join(tmp, "in", os.path.basename(task.input) or "input")
            with open(path, "wb") as fh:
                fh.write(task.data)
        out = os.path.join(tmp, "out")
        files: dict = {}
        try:
            kb = _kb(task.kb, task.kb_text, task.modules)
            if not os.path.isfile(path):
                raise InputError("not a regular file" if os.path.exists(path) else "no such file "
                                 "(on this worker)", task.input)
            summary, _, _ = job_report(kb, path, out, dict(task.options), label=task.input,
                                       since=time.monotonic())
            summary = relocate(summary, {out: "", path: task.input})
            summary["files"] = sorted(set(summary.get("files", [])) | {TIMINGS})
            clean, timings = split_timings(summary)
            seconds = round(time.perf_counter() - start, 3)
            timings = {"wall_seconds": seconds, **timings}
            with open(os.path.join(out, "result.json"), "w", encoding="utf-8") as fh:
                fh.write(json_text(clean) + "\n")
            with open(os.path.join(out, TIMINGS), "w", encoding="utf-8") as fh:
                fh.write(json_text(timings) + "\n")
            if task.html:
                from .htmlreport import write_input_report
                write_input_report(kb, clean, out)
            row = row_of(clean, timings)
            files = _collect(out)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # one bad input must not end the batch
            row["error"] = _message(exc, path, task.input)
            row["seconds"] = round(time.perf_counter() - start, 3)
    return Outcome(task.name, row, files, os.getpid(), _peak_mb())


def _collect(folder: str) -> dict:
    files = {}
    for root, _, names in os.walk(folder):
        for n in sorted(names):
            full = os.path.join(root, n)
            with open(full, "rb") as fh:
                files[os.path.relpath(full, folder)] = fh.read()
    return files


def _mean(values: list) -> float | str:
    values = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return round(sum(values) / len(values), 6) if values else ""


def row_of(summary: dict, timings: dict | None = None) -> dict:
    """The table row of one result (``result.json`` as a dict). ``clusters``, ``assemblies``,
    ``alpha`` and ``D`` come from what a report hook adds where it adds it: a list
    ``clusters`` whose items may have ``alpha`` and ``difficulty: {D}`` (the row gives
    their means over the clusters that have them), and a count ``assemblies``. Without
    ``clusters`` the count is the job's datasets; a column without data stays empty."""
    clusters = summary.get("clusters")
    if isinstance(clusters, list):
        n = len(clusters)
        alpha = _mean([c.get("alpha") for c in clusters if isinstance(c, dict)])
        D = _mean([(c.get("difficulty") or {}).get("D") for c in clusters
                   if isinstance(c, dict) and isinstance(c.get("difficulty"), dict)])
    else:
        n = len(summary["datasets"]) if isinstance(summary.get("datasets"), list) else 1
        alpha = D = ""
    assemblies = summary.get("assemblies")
    return {"input": summary.get("input", ""),
            "status": "ok" if summary.get("interpreted") else "none",
            "clusters": n, "assemblies": assemblies if isinstance(assemblies, int) else "",
            "alpha": alpha, "D": D,
            "seconds": (timings or {}).get("wall_seconds", ""), "error": ""}


# ---------------------------------------------------------------------------- the client side

def _tmp_name(out: str, name: str) -> str:
    return os.path.join(out, f"{TMP_PREFIX}{name}.{os.getpid()}")


def complete(out: str, name: str) -> bool:
    """A result folder is complete when it is there (it is renamed into place only whole)
    and holds ``result.json``."""
    folder = os.path.join(out, name)
    return (os.path.isdir(folder) and not os.path.islink(folder)
            and os.path.isfile(os.path.join(folder, "result.json")))


def stored_row(out: str, name: str) -> dict:
    """The row of a complete result folder (for ``--resume``)."""
    import json
    folder = os.path.join(out, name)
    with open(os.path.join(folder, "result.json"), encoding="utf-8") as fh:
        summary = json.load(fh)
    try:
        with open(os.path.join(folder, TIMINGS), encoding="utf-8") as fh:
            timings = json.load(fh)
    except (OSError, ValueError):
        timings = {}
    return row_of(summary, timings)


def add_report(kb, out: str, name: str) -> None:
    """``report.html`` into a complete result folder that has none (``--resume --html``
    after a run without ``--html``)."""
    import json
    folder = os.path.join(out, name)
    if os.path.lexists(os.path.join(folder, "report.html")):
        return
    with open(os.path.join(folder, "result.json"), encoding="utf-8") as fh:
        result = json.load(fh)
    from .htmlreport import write_input_report
    write_input_report(kb, result, folder)


def store_result(out: str, outcome: Outcome) -> None:
    """Write a worker's files into ``out/NAME/``: into a temporary folder first, renamed
    into place when every file is written. An old result folder is replaced; anything
    else by that name (a file, a link, a device) is left alone and the input fails."""
    target = os.path.join(out, outcome.name)
    if os.path.lexists(target) and (os.path.islink(target) or not os.path.isdir(target)):
        raise InputError("cannot write results here: not a directory", target)
    tmp = _tmp_name(out, outcome.name)
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    for rel, data in sorted(outcome.files.items()):
        path = os.path.join(tmp, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as fh:
            fh.write(data)
    old = None
    if os.path.isdir(target):
        old = _tmp_name(out, outcome.name) + ".old"
        shutil.rmtree(old, ignore_errors=True)
        os.rename(target, old)
    os.rename(tmp, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def remove_stale(out: str) -> None:
    """Remove the temporary folders a killed batch left in ``out``."""
    for n in os.listdir(out):
        p = os.path.join(out, n)
        if n.startswith(TMP_PREFIX) and os.path.isdir(p) and not os.path.islink(p):
            shutil.rmtree(p, ignore_errors=True)


def table_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for r in rows:
        writer.writerow({c: r.get(c, "") for c in COLUMNS})
    return buf.getvalue()


def pyarrow_available() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def write_table(out: str, rows: list[dict], parquet: bool = True) -> list[str]:
    """``results.csv`` and, where pyarrow is importable, ``results.parquet`` (both written
    under a temporary name and renamed)."""
    from .cliutil import write_text
    path = os.path.join(out, "results.csv")
    write_text(path, table_csv(rows))
    files = [path]
    if parquet:
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return files
        def column(c):
            values = [r.get(c, "") for r in rows]
            if c in ("clusters", "assemblies"):
                return pa.array([v if isinstance(v, int) else None for v in values], pa.int64())
            if c in ("alpha", "D", "seconds"):
                return pa.array([float(v) if isinstance(v, (int, float)) else None for v in values],
                                pa.float64())
            return pa.array([str(v) for v in values], pa.string())
        table = pa.table({c: column(c) for c in COLUMNS})
        target = os.path.join(out, "results.parquet")
        if os.path.lexists(target) and not os.path.isfile(target):
            raise InputError("cannot write: not a regular file", target)
        tmp = f"{target}.tmp{os.getpid()}"
        pq.write_table(table, tmp)
        os.replace(tmp, target)
        files.append(target)
    return files
