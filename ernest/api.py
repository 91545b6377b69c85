"""The Python front door: the same operations the CLI offers, for scripts and notebooks.

Examples
--------
>>> import ernest
>>> kb = ernest.loads_kb('''
... name: pair
... goal: P
... control: {candidates: ernest.sequential}
... concepts:
...   P: {parts: [x, y], ordered: true}
...   x: {primitive: true}
...   y: {primitive: true}
... ''')
>>> result = ernest.analyze(kb, ernest.Dataset.from_tokens(["x", "y"]))
>>> result.accepted, ernest.bracketed(result.best.root)
(True, 'P(x y)')
"""
from __future__ import annotations

import os
from typing import Any

from .analysis import AnalysisResult, Candidate, Context, Dataset, analyze
from .control import STRATEGIES
from .errors import UsageError
from .export import instance_tree_dot, result_to_dict, search_tree_dot, svgs_together, write_dot
from .instances import Instance, Primitive
from .job import read_primitives
from .kbload import load_kb, loads_kb
from .model import KnowledgeBase

__all__ = ["load_kb", "loads_kb", "analyze", "Dataset", "Primitive", "Instance", "Candidate",
           "Context", "AnalysisResult", "read_primitives", "run_analysis_job"]


def _outcome_dict(outcome) -> dict:
    best = outcome.best
    out = result_to_dict(best.result) if best is not None else {
        "accepted": False, "partial": True, "reason": "time budget", "solutions": []}
    out["partial"] = bool(outcome.partial or out.get("partial"))
    out["interpreted"] = bool(best is not None and best.interpreted)
    if best is not None and best.variant is not None:
        out["variant"] = best.variant
    if outcome.skipped:
        out["alternatives_skipped"] = outcome.skipped
    return out


def job_summary(job) -> dict:
    """The generic JSON summary of a job: with one dataset, that dataset's result at the
    top level (as ``result_to_dict`` gives it); with several, a list ``datasets``."""
    if len(job.outcomes) == 1:
        summary = _outcome_dict(job.outcomes[0])
    else:
        summary = {"datasets": [dict(_outcome_dict(o), index=o.index) for o in job.outcomes]}
    summary.update({"kb": job.kb.name, "input": job.input, "partial": job.partial,
                    "interpreted": job.interpreted, "seconds": job.seconds})
    return summary


def write_job_outputs(job, out_dir: str) -> list[str]:
    """The generic outputs: the search tree (and instance trees) of the largest dataset's best
    trial as ``search_tree.dot``/``.svg``, ``instances.dot``; with several datasets also
    ``search_tree_c<i>.dot`` per dataset."""
    files: list[str] = []
    left = job.remaining()
    # graphviz layouts (SVG) get what is left of the budget; without time no SVG is drawn
    svg = {"svg": left is None or left > 0.05, "max_seconds": 60.0 if left is None else max(left, 0.05)}
    tried = [o for o in job.outcomes if o.best is not None]
    if len(job.outcomes) > 1:
        for o in tried:
            files += write_dot(search_tree_dot(o.best.result),
                               os.path.join(out_dir, f"search_tree_c{o.index}.dot"), **svg)
    if tried:
        big = max(tried, key=lambda o: (len(o.dataset.primitives), -o.index))
        files += write_dot(search_tree_dot(big.best.result), os.path.join(out_dir, "search_tree.dot"), **svg)
        best = big.best.result.best
        files += write_dot(instance_tree_dot(best.roots if best else ()),
                           os.path.join(out_dir, "instances.dot"), **svg)
    return files


def _write_json_atomic(path: str, data) -> None:
    from .cliutil import json_text, write_text
    write_text(path, json_text(data) + "\n")


def job_options(kb: KnowledgeBase, options: dict[str, Any] | None) -> dict[str, Any]:
    """The options of :func:`ernest.job.run_job` from the command line's: ``None`` values
    dropped, and the ``--strategy`` spelling of releases before 0.2 (it named a KB's
    variant, ``best`` all of them) mapped onto ``variant``."""
    options = {k: v for k, v in (options or {}).items() if v is not None}
    strategy = options.get("strategy")
    if strategy is not None and strategy not in STRATEGIES:
        if strategy == "best" and kb.control.variants:
            options.pop("strategy")
        elif any(v.name == strategy for v in kb.control.variants):
            options["variant"] = options.pop("strategy")
        else:
            known = list(STRATEGIES) + [v.name for v in kb.control.variants]
            raise UsageError(f"--strategy: unknown strategy {strategy!r} (one of {', '.join(known)})")
    return options


def job_report(kb: KnowledgeBase, input_path: str, out_dir: str | None,
               options: dict[str, Any] | None = None, *, label: str | None = None,
               since: float | None = None):
    """Run the job of ``input_path`` and write its outputs into ``out_dir``: returns
    ``(summary, text, job)``, the content of ``result.json`` (``files`` as written), the
    report hook's printed text (or None) and the :class:`~ernest.job.JobResult`. ``label``
    is the name the input goes by in the summary (default: ``input_path``)."""
    from .job import read_input, run_job
    options = job_options(kb, options)
    if label is not None:
        options["payload"] = read_input(kb, input_path, options.pop("reader_options", None))
    job = run_job(kb, label if label is not None else input_path, since=since, **options)
    summary = job_summary(job)
    report = kb.hooks.get("report")
    # every SVG of the job (search trees, the report hook's) in one Graphviz process
    with svgs_together() as svgs:
        if out_dir:
            os.makedirs(out_dir, exist_ok=True)
            files = write_job_outputs(job, out_dir)
        else:
            files = []
        extra = dict(report.function(job, out_dir, **dict(report.args)) or {}) if report is not None else {}
    text = extra.pop("_text", None)
    files = svgs.kept(files + extra.pop("files", []))
    summary.update(extra)
    if out_dir:
        summary["files"] = files + [os.path.join(out_dir, "result.json")]
        _write_json_atomic(os.path.join(out_dir, "result.json"), summary)
    return summary, text, job


def run_analysis_job(kb: KnowledgeBase, input_path: str, out_dir: str | None,
                     as_json: bool = False, options: dict[str, Any] | None = None) -> int:
    """What ``ernest analyze`` does for every KB (:mod:`ernest.job`): read, split into
    datasets, analyse their alternatives under the KB's control variants within one time
    budget, then write ``result.json``, the search tree and what the KB's ``report`` hook
    adds, and print a summary. Returns the exit status: 0 when some dataset was
    interpreted (``interpreted`` of the summary, which the report hook may set), 1 when
    none was."""
    from .job import check_input
    job_options(kb, options)  # a bad --strategy is refused before the input is looked at
    check_input(input_path)
    import ernest
    summary, text, job = job_report(kb, input_path, out_dir, options, since=ernest.STARTED)
    if as_json:
        from .cliutil import print_json
        print_json(summary)
    elif text is not None:
        print(text)
    else:
        from .instances import to_text
        for o in job.outcomes:
            best = o.best
            status = "interpretation found" if best is not None and best.interpreted else "no interpretation"
            how = "time budget" if o.partial and best is None else (best.result.reason if best else "")
            nodes = best.result.stats["expanded"] if best else 0
            where = f" (dataset {o.index})" if len(job.outcomes) > 1 else ""
            print(f"{kb.name}{where}: {status} ({how}, {nodes} nodes expanded"
                  f"{', partial' if o.partial else ''})")
            solution = best.result.best if best else None
            for root in (solution.roots if solution else ()):
                print(to_text(root))
    # (the report hook may know interpretations the searches did not make, e.g. recalled ones)
    return 0 if summary.get("interpreted") else 1
