"""Loading knowledge bases: YAML → JSON-Schema check → semantic checks → :class:`KnowledgeBase`.

Every problem is reported with file, line and column (:class:`KnowledgeBaseError`):
YAML syntax, schema violations (unknown key, wrong type), undefined concepts, cycles in
specializations, unknown functions, bad expressions.
"""
from __future__ import annotations

import json
import os
from functools import lru_cache
from importlib import resources
from typing import Iterable

import jsonschema

from .control import HOOK_KEYS, Control, control_from_mapping
from .domains import FunctionRegistry
from .errors import ErnestError, ExpressionError, InputError, KnowledgeBaseError
from .expressions import compile_expression
from .textfiles import read_text
from .references import check_references
from .model import Computation, Concept, KnowledgeBase, Modality, PartLink, Restriction
from .yamlmarks import Marks, load_yaml


@lru_cache(maxsize=1)
def kb_schema() -> dict:
    """The JSON Schema of knowledge base files (``ernest kb schema`` prints it)."""
    return json.loads(resources.files("ernest").joinpath("kb_schema.json").read_text())


def bundled_kbs() -> dict[str, str]:
    """Name → path of the knowledge bases shipped in the ``knowledge_bases`` package."""
    try:
        root = resources.files("knowledge_bases")
    except ModuleNotFoundError:
        return {}
    return {p.name[:-5]: str(p) for p in sorted(root.iterdir(), key=lambda p: p.name)
            if p.name.endswith(".yaml")}


def resolve_kb_path(name_or_path: str) -> str:
    """A KB file path for ``--kb``: an existing file, or the name of a bundled KB."""
    if os.path.isfile(name_or_path):
        return name_or_path
    kbs = bundled_kbs()
    if name_or_path in kbs:
        return kbs[name_or_path]
    raise InputError(f"no knowledge base file or bundled KB named {name_or_path!r} "
                     f"(bundled: {', '.join(kbs) or 'none'})")


class _Collector:
    def __init__(self, marks: Marks):
        self.marks = marks
        self.errors: list[KnowledgeBaseError] = []

    def add(self, message: str, path=(), key: bool = False, cls=KnowledgeBaseError):
        self.errors.append(self.marks.error(cls, message, path, key))


def _schema_errors(data, marks: Marks) -> list[KnowledgeBaseError]:
    validator = jsonschema.Draft202012Validator(kb_schema())
    out = []
    for err in sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path))):
        # for oneOf failures, the most specific sub-error says more
        best = jsonschema.exceptions.best_match([err])
        path = tuple(best.absolute_path)
        message = best.message
        if best.validator == "additionalProperties":
            extra = [k for k in best.instance if k not in best.schema.get("properties", {})]
            if extra:
                path = path + (extra[0],)
                message = f"unknown key {extra[0]!r}"
                out.append(marks.error(KnowledgeBaseError, message, path, key=True))
                continue
        where = "/".join(map(str, path)) or "top level"
        out.append(marks.error(KnowledgeBaseError, f"{where}: {message}", path))
    return out


def _computation(spec, path, col: _Collector, registry: FunctionRegistry) -> Computation | None:
    if isinstance(spec, dict) and "function" in spec:
        name = spec["function"]
        try:
            fn = registry.resolve(name)
        except KeyError as exc:
            col.add(str(exc.args[0]), path + ("function",))
            return None
        return Computation(function=fn, function_name=name, args=dict(spec.get("args") or {}))
    source = spec["expr"] if isinstance(spec, dict) else spec
    if isinstance(source, bool):
        source = "true" if source else "false"
    try:
        return Computation(expression=compile_expression(str(source)),
                           where=path + (("expr",) if isinstance(spec, dict) else ()))
    except ExpressionError as exc:
        line, column = col.marks.at(path + (("expr",) if isinstance(spec, dict) else ()))
        if line is not None and exc.line == 1 and exc.column is not None:
            column = (column or 1) + exc.column - 1
        col.errors.append(KnowledgeBaseError(f"bad expression {source!r}: {exc.message}",
                                             col.marks.file, line, column))
        return None


def _function_ref(spec, path, col, registry) -> Computation | None:
    if isinstance(spec, str):
        spec = {"function": spec}
    return _computation(spec, path, col, registry)


def _part(spec, path) -> PartLink:
    if isinstance(spec, str):
        return PartLink(role=spec, concept=spec)
    lo = spec.get("min", 0 if spec.get("optional") else 1)
    hi = spec.get("max", max(1, lo))
    return PartLink(role=spec.get("role", spec["concept"]), concept=spec["concept"],
                    kind=spec.get("kind", "part"), min=lo, max=hi,
                    context_dependent=bool(spec.get("context_dependent", False)),
                    expand=bool(spec.get("expand", True)))


def _modalities(cname: str, spec: dict, cpath: tuple, names, col: _Collector) -> list[Modality]:
    """A concept's modalities (its ``parts`` shorthand or ``modalities`` list), checked."""
    out: list[Modality] = []
    mod_specs = list(spec.get("modalities") or [])
    if "parts" in spec:
        if mod_specs:
            col.add(f"concept {cname!r} has both 'parts' and 'modalities'", cpath + ("parts",), key=True)
        mod_specs = [{"parts": spec["parts"], "ordered": spec.get("ordered", False)}]
        mod_paths = [cpath]
    else:
        mod_paths = [cpath + ("modalities", m) for m in range(len(mod_specs))]
    if spec.get("primitive") and mod_specs:
        col.add(f"primitive concept {cname!r} cannot have parts", cpath + ("primitive",), key=True)
    for mspec, mpath in zip(mod_specs, mod_paths):
        parts = []
        roles = set()
        for k, pspec in enumerate(mspec["parts"]):
            ppath = mpath + ("parts", k)
            part = _part(pspec, ppath)
            if part.concept not in names:
                col.add(f"undefined concept {part.concept!r} (part of {cname!r})",
                        ppath + (("concept",) if isinstance(pspec, dict) else ()))
            if part.max is not None and part.max < part.min:
                col.add(f"part {part.role!r}: max {part.max} < min {part.min}", ppath)
            if part.role in roles:
                col.add(f"role {part.role!r} appears twice in a modality of {cname!r}", ppath)
            roles.add(part.role)
            parts.append(part)
        out.append(Modality(parts, ordered=bool(mspec.get("ordered", False)), name=mspec.get("name")))
    return out


def _concept(cname: str, spec, names, col: _Collector, registry: FunctionRegistry) -> Concept:
    """One concept of the KB file: links, modalities, attributes, restrictions, judgment, hooks."""
    spec = spec or {}
    cpath = ("concepts", cname)
    concept = Concept(cname, description=spec.get("description", ""),
                      abstract=bool(spec.get("abstract", False)))
    gen = spec.get("specializes", [])
    concept.specializes = [gen] if isinstance(gen, str) else list(gen)
    for i, g in enumerate(concept.specializes):
        if g not in names:
            col.add(f"concept {cname!r} specializes undefined concept {g!r}",
                    cpath + ("specializes",) + ((i,) if not isinstance(spec["specializes"], str) else ()))
    concept.modalities = _modalities(cname, spec, cpath, names, col)
    for aname, aspec in (spec.get("attributes") or {}).items():
        comp = _computation(aspec, cpath + ("attributes", aname), col, registry)
        if comp is not None:
            concept.attributes[aname] = comp
    for k, rspec in enumerate(spec.get("restrictions") or []):
        rname = rspec.get("name", f"restriction {k + 1}") if isinstance(rspec, dict) else rspec
        comp = _computation(rspec, cpath + ("restrictions", k), col, registry)
        if comp is not None:
            concept.restrictions.append(Restriction(rname, comp))
    if "judgment" in spec:
        concept.judgment = _computation(spec["judgment"], cpath + ("judgment",), col, registry)
    for hname, hspec in (spec.get("hooks") or {}).items():
        comp = _function_ref(hspec, cpath + ("hooks", hname), col, registry)
        if comp is not None:
            concept.hooks[hname] = comp
    return concept


def _control_and_hooks(data: dict, marks: Marks, names, col: _Collector, registry: FunctionRegistry):
    """The frozen control of the ``control:`` block and the hooks of ``control:`` and ``hooks:``."""
    control_spec = dict(data.get("control") or {})
    try:
        control = control_from_mapping(control_spec, marks)
    except KnowledgeBaseError as exc:
        col.errors.append(exc)
        control = Control()
    if control.anchor is not None and control.anchor not in names:
        col.add(f"anchor concept {control.anchor!r} is not defined", ("control", "anchor"))
    hooks: dict[str, Computation] = {}
    for key in HOOK_KEYS:
        if key in control_spec:
            comp = _function_ref(control_spec[key], ("control", key), col, registry)
            if comp is not None:
                hooks[key] = comp
    for key, spec in (data.get("hooks") or {}).items():
        comp = _function_ref(spec, ("hooks", key), col, registry)
        if comp is not None:
            hooks[key] = comp
    for variant in control.variants:
        for hook_name, _ in variant.hook_args:
            if hook_name not in hooks:
                col.add(f"variant {variant.name!r} gives arguments to hook {hook_name!r}, which this KB "
                        "does not have", ("control", "variants", variant.name, "hook_args", hook_name))
    return control, hooks


def _build(data: dict, marks: Marks, registry: FunctionRegistry, col: _Collector) -> KnowledgeBase | None:
    concepts_spec: dict = data["concepts"]
    names = set(concepts_spec)
    concepts = {cname: _concept(cname, spec, names, col, registry) for cname, spec in concepts_spec.items()}
    _check_cycles(concepts, col)
    control, hooks = _control_and_hooks(data, marks, names, col, registry)
    goal = data["goal"]
    if goal not in names:
        col.add(f"goal concept {goal!r} is not defined", ("goal",))
    if col.errors:
        return None
    _inherit(concepts)
    declared = {c: list(spec.get("fields")) if isinstance((spec or {}).get("fields"), list) else None
                for c, spec in concepts_spec.items()}
    check_references(concepts, declared, lambda message, where: col.add(message, where))
    if col.errors:
        return None
    return KnowledgeBase(name=data["name"], concepts=concepts, goal=goal, control=control,
                         hooks=hooks, description=data.get("description", ""),
                         source=marks.file, data=dict(data.get("data") or {}))


def _check_cycles(concepts: dict[str, Concept], col: _Collector) -> None:
    state: dict[str, int] = {}

    def visit(name, trail):
        if state.get(name) == 2 or name not in concepts:
            return
        if state.get(name) == 1:
            cycle = trail[trail.index(name):] + [name]
            col.add("cycle in specializations: " + " -> ".join(cycle),
                    ("concepts", name, "specializes"))
            return
        state[name] = 1
        for g in concepts[name].specializes:
            visit(g, trail + [name])
        state[name] = 2
    for name in concepts:
        visit(name, [])


def _inherit(concepts: dict[str, Concept]) -> None:
    """Copy down what specializations inherit; their own definitions win."""
    done: set[str] = set()

    def resolve(name):
        if name in done:
            return
        c = concepts[name]
        for g in c.specializes:
            resolve(g)
        for g in c.specializes:
            general = concepts[g]
            if not c.modalities:
                c.modalities = list(general.modalities)
            c.attributes = {**general.attributes, **c.attributes}
            own = {r.name for r in c.restrictions}
            c.restrictions = [r for r in general.restrictions if r.name not in own] + c.restrictions
            if c.judgment is None:
                c.judgment = general.judgment
            c.hooks = {**general.hooks, **c.hooks}
        done.add(name)
    for name in concepts:
        resolve(name)


def check_data(data, marks: Marks, registry: FunctionRegistry):
    """All problems of a KB document, as a list of :class:`KnowledgeBaseError`."""
    if not isinstance(data, dict):
        return [marks.error(KnowledgeBaseError, "a knowledge base must be a mapping", ())]
    errors = _schema_errors(data, marks)
    if errors:
        return errors
    col = _Collector(marks)
    _build(data, marks, registry, col)
    return col.errors


def _read(path: str) -> str:
    return read_text(path, "knowledge base file")


def loads_kb(text: str, file: str | None = None, modules: Iterable[str] = ()) -> KnowledgeBase:
    """Load a KB from YAML text; raises the first :class:`KnowledgeBaseError`."""
    data, marks = load_yaml(text, file)
    registry = FunctionRegistry(modules)
    errors = check_data(data, marks, registry)
    if errors:
        raise errors[0]
    col = _Collector(marks)
    kb = _build(data, marks, registry, col)
    if col.errors:  # pragma: no cover - check_data found them already
        raise col.errors[0]
    return kb


def load_kb(name_or_path: str, modules: Iterable[str] = ()) -> KnowledgeBase:
    """Load a knowledge base by file path or by the name of a bundled KB.

    Examples
    --------
    >>> kb = loads_kb('''
    ... name: tiny
    ... goal: S
    ... concepts:
    ...   S: {parts: [a, b], ordered: true}
    ...   a: {primitive: true}
    ...   b: {primitive: true}
    ... ''')
    >>> kb.goal, [p.concept for p in kb.concepts["S"].modalities[0].parts]
    ('S', ['a', 'b'])
    """
    path = resolve_kb_path(name_or_path)
    return loads_kb(_read(path), path, modules)


def check_kb_file(path: str, modules: Iterable[str] = ()) -> list[ErnestError]:
    """Every problem of a KB file (empty list: the file is fine)."""
    try:
        data, marks = load_yaml(_read(path), path)
        registry = FunctionRegistry(modules)
    except ErnestError as exc:
        return [exc]
    return list(check_data(data, marks, registry))


def dump_kb_dict(kb: dict) -> str:
    """YAML text of a KB dict (as written by ``ernest kb from-grammar``)."""
    import yaml
    # libyaml's dumper where PyYAML has it: 2.7x faster on big generated KBs, the same YAML
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(kb, Dumper=dumper, sort_keys=False, default_flow_style=None, width=100)
