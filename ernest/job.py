"""The analysis job: one flow for every knowledge base.

``ernest analyze INPUT --kb KB`` runs, for every KB::

    reader(path) ──▶ payload ──datasets(payload)──▶ [Dataset, ...]
        each dataset ──alternatives(dataset)──▶ competing alternatives, best first (lazy)
            each alternative × each control variant ──▶ search (:func:`ernest.analysis.analyze`)
            ──rank(result)──▶ trials, best first
    ──report(job, out_dir)──▶ summary, pictures; result.json, search trees

Every hook is optional (``docs/kb-format.md``, *hooks*): without ``reader`` the input is the
generic primitives file (:func:`ernest.api.read_primitives`), without ``datasets`` the
payload is the one dataset, without ``alternatives`` a dataset is its only alternative,
without ``rank`` trials rank by cost, and without ``report`` only the generic outputs are
written.

Options mean the same for every KB: ``max_nodes`` and ``k_best`` hold for each search,
``strategy`` is the engine's (top-down or bottom-up), ``variant`` picks one of the KB's
control variants (default: all, in KB order), and ``max_seconds`` is one deadline for the
whole job. The time left is shared out among the datasets still to analyse; when it ends,
what is not done is reported, the job is flagged ``partial`` and every output is written.
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field, replace
from typing import Any, Iterable

from .analysis import AnalysisResult, Dataset, analyze
from .control import Control, Variant
from .errors import InputError, KnowledgeBaseError
from .instances import Primitive
from .model import KnowledgeBase
from .yamlmarks import load_yaml


@dataclass
class Trial:
    """One search: an alternative of a dataset under one control variant."""

    alternative: Dataset
    variant: str | None
    result: AnalysisResult
    score: Any = None
    index: int = 0          # the alternative's place in the order the hook gave

    @property
    def interpreted(self) -> bool:
        return interpreted(self.result)


@dataclass
class DatasetOutcome:
    """The trials of one dataset, best first; ``skipped`` counts alternatives not tried
    because the time ran out."""

    index: int
    dataset: Dataset
    trials: list = field(default_factory=list)
    partial: bool = False
    skipped: int = 0

    @property
    def best(self) -> Trial | None:
        return self.trials[0] if self.trials else None


@dataclass
class JobResult:
    """Everything a report needs: the KB, the input, the payload the reader made, one
    outcome per dataset, and the job's deadline (a report may run analyses of its own)."""

    kb: KnowledgeBase
    input: str
    payload: Any
    outcomes: list
    control: Control
    deadline: float | None
    seconds: float = 0.0

    @property
    def partial(self) -> bool:
        return any(o.partial for o in self.outcomes)

    @property
    def interpreted(self) -> bool:
        return any(o.best is not None and o.best.interpreted for o in self.outcomes)

    def remaining(self) -> float | None:
        """Seconds left of the whole budget (the searches' deadline plus the report's share)."""
        if self.deadline is None:
            return None
        end = self.deadline + REPORT_SHARE * (self.control.max_seconds or 0.0)
        return max(0.0, end - time.monotonic())


def interpreted(result: AnalysisResult) -> bool:
    """A result interprets its data when its best solution holds a tree of the goal concept
    (a bottom-up solution that gave every primitive up has none)."""
    best = result.solutions[0] if result.solutions else None
    return best is not None and any(result.kb.is_a(r.concept, result.kb.goal) for r in best.roots)


def _hook(kb: KnowledgeBase, name: str):
    return kb.hooks.get(name)


def _call(comp, *args, kb: KnowledgeBase | None = None, **options):
    """Call a job hook with its ``args`` (and ``options`` over them); a function with a ``kb``
    parameter gets the KB."""
    import inspect
    extra = {**comp.args, **options}
    if kb is not None:
        try:
            if "kb" in inspect.signature(comp.function).parameters:
                extra["kb"] = kb
        except (TypeError, ValueError):  # builtins without a signature
            pass
    return comp.function(*args, **extra)


def kb_for_variant(kb: KnowledgeBase, control: Control, variant: Variant | None):
    """The KB and control a variant asks for (its settings, and its hook arguments)."""
    if variant is None:
        return kb, control
    hooks = dict(kb.hooks)
    for name, args in variant.hook_args:
        hooks[name] = replace(hooks[name], args={**hooks[name].args, **dict(args)})
    return replace(kb, hooks=hooks, control=control.apply(variant)), control.apply(variant)


def default_score(result: AnalysisResult):
    """Without a ``rank`` hook: interpreted first, then lower cost."""
    best = result.solutions[0] if result.solutions else None
    return (interpreted(result), -(best.cost if best else float("inf")))


def _complete(result: AnalysisResult) -> bool:
    """One tree of the goal explains every primitive: no variant can do better."""
    best = result.solutions[0] if result.solutions else None
    return (best is not None and len(best.roots) == 1 and result.kb.is_a(best.roots[0].concept, result.kb.goal)
            and len(best.roots[0].primitives) == len(result.dataset.primitives))


def read_input(kb: KnowledgeBase, path: str, options: dict | None = None):
    """The payload of ``path``: the KB's ``reader`` hook, else the generic primitives file.
    ``options`` (``--reader-option KEY=VALUE``, ``--camera FILE``) go to the reader as keyword
    arguments; one it does not take is a :class:`~ernest.errors.UsageError`."""
    import inspect
    from .errors import UsageError
    comp = _hook(kb, "reader")
    options = dict(options or {})
    if comp is None:
        if options:
            raise UsageError(f"{kb.name} has no reader hook, so no reader option "
                             f"({', '.join(sorted(options))}) applies")
        return read_primitives(path)
    try:
        params = inspect.signature(comp.function).parameters
    except (TypeError, ValueError):
        params = {}
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    for key in options:
        if key not in params and not takes_any:
            raise UsageError(f"the reader of {kb.name} ({comp.function_name}) takes no option {key!r}")
    return _call(comp, path, kb=kb, **options)


def read_primitives(path: str) -> Dataset:
    """The generic input format: a JSON or YAML file ``{"primitives": [{"id", "concept",
    ...data}], "meta": {...}}`` (documented in docs/kb-format.md)."""
    from .textfiles import read_text
    text = read_text(path, "primitives file")   # regular files only, size-capped
    data, marks = load_yaml(text, path)  # YAML is a superset of JSON
    if not isinstance(data, dict) or not isinstance(data.get("primitives"), list):
        raise InputError("expected a mapping with a list 'primitives'", path, 1, 1)
    prims = []
    for k, item in enumerate(data["primitives"]):
        if not isinstance(item, dict) or "id" not in item or "concept" not in item:
            raise marks.error(InputError, "each primitive needs 'id' and 'concept'", ("primitives", k))
        rest = {key: v for key, v in item.items() if key not in ("id", "concept")}
        prims.append(Primitive(str(item["id"]), str(item["concept"]), rest))
    ids = [p.id for p in prims]
    if len(set(ids)) != len(ids):
        raise InputError("primitive ids must be unique", path)
    meta = data.get("meta") or {}
    if not isinstance(meta, dict):
        raise marks.error(InputError, "'meta' must be a mapping", ("meta",))
    return Dataset(prims, dict(meta), source=path)




def datasets_of(kb: KnowledgeBase, payload) -> list[Dataset]:
    comp = _hook(kb, "datasets")
    if comp is None:
        if not isinstance(payload, Dataset):
            raise KnowledgeBaseError(f"{kb.name}: the reader gave no Dataset and the KB has no "
                                     "'datasets' hook", kb.source)
        return [payload]
    out = list(_call(comp, payload))
    for d in out:
        if not isinstance(d, Dataset):
            raise KnowledgeBaseError(f"{comp.function_name} returned a {type(d).__name__}, "
                                     "expected Datasets", kb.source)
    return out


def alternatives_of(kb: KnowledgeBase, dataset: Dataset, limit: int) -> Iterable[Dataset]:
    """At most ``limit`` alternatives of ``dataset``, best first, made lazily."""
    comp = _hook(kb, "alternatives")
    if comp is None:
        return iter([dataset])
    return itertools.islice(iter(_call(comp, dataset)), limit)


def run_job(kb: KnowledgeBase, input_path: str, *, max_nodes=None, max_seconds=None, k_best=None,
            strategy=None, variant: str | None = None, record_tree: bool = True,
            payload=None, since: float | None = None, reader_options: dict | None = None) -> JobResult:
    """Read, split, analyse every alternative under every variant, rank (module docstring).

    >>> from ernest.kbload import loads_kb
    >>> kb = loads_kb('''
    ... name: pair
    ... goal: P
    ... control: {candidates: ernest.sequential}
    ... concepts:
    ...   P: {parts: [x, y], ordered: true}
    ...   x: {primitive: true}
    ...   y: {primitive: true}
    ... ''')
    >>> job = run_job(kb, "-", payload=Dataset.from_tokens("xy"))
    >>> job.interpreted, job.partial, len(job.outcomes[0].trials)
    (True, False, 1)
    """
    t0 = time.monotonic()
    control = kb.control.with_options(max_nodes=max_nodes, max_seconds=max_seconds, k_best=k_best,
                                      strategy=strategy)
    deadline = job_deadline(control.max_seconds, since)
    if variant is not None:
        variants = [control.variant(variant)]
    else:
        variants = list(control.variants) or [None]
    if payload is None:
        payload = read_input(kb, input_path, reader_options)
    datasets = datasets_of(kb, payload)
    outcomes = []
    for i, ds in enumerate(datasets):
        outcome = DatasetOutcome(i, ds)
        outcomes.append(outcome)
        share = None
        if deadline is not None:
            left = deadline - time.monotonic()
            share = time.monotonic() + max(0.0, left) / (len(datasets) - i)
        alts = alternatives_of(kb, ds, control.alternatives)
        for k, alt in enumerate(alts):
            if share is not None and time.monotonic() >= share and outcome.trials:
                outcome.partial = True
                outcome.skipped = 1 + sum(1 for _ in alts)
                break
            for v in variants:
                vkb, vcontrol = kb_for_variant(kb, control, v)
                result = analyze(vkb, alt, control=vcontrol, deadline=share, record_tree=record_tree)
                outcome.partial |= result.partial
                comp = _hook(kb, "rank")
                score = _call(comp, result) if comp is not None else default_score(result)
                outcome.trials.append(Trial(alt, v.name if v else None, result, score, k))
                if _complete(result) or (deadline is not None and time.monotonic() >= deadline):
                    break
            if deadline is not None and time.monotonic() >= deadline:
                rest = sum(1 for _ in alts)
                outcome.skipped += rest
                outcome.partial |= rest > 0
                break
        # best first; the sort is stable, so ties keep the order of alternatives, then variants
        outcome.trials.sort(key=lambda t: t.score, reverse=True)
        if deadline is not None and time.monotonic() >= deadline and i + 1 < len(datasets):
            for j in range(i + 1, len(datasets)):
                outcomes.append(DatasetOutcome(j, datasets[j], partial=True))
            break
    return JobResult(kb, input_path, payload, outcomes, control, deadline,
                     round(time.monotonic() - t0, 6))


#: share of a time budget kept for the report after the last search
REPORT_SHARE = 0.05


def job_deadline(max_seconds: float | None, since: float | None = None) -> float | None:
    """When the searches of a job must stop: ``max_seconds`` after ``since`` (a
    ``time.monotonic()`` instant, e.g. the command's start), less a share for the report."""
    if max_seconds is None:
        return None
    start = time.monotonic() if since is None else since
    return start + max_seconds * (1.0 - REPORT_SHARE)


def check_input(path: str) -> None:
    import os
    if path != "-" and not os.path.exists(path):
        raise InputError("no such file", path)
