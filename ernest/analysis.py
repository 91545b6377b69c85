"""The problem-independent control: a best-first search over analysis states.

A search node holds an analysis :class:`State`: the finished instance trees (``roots``),
a stack of modified concepts under construction (:class:`Frame`; the top one is the
focus), and which primitives are used and examined. Successors come from these rules
(``rule`` names in the search tree):

``expand``        top-down: a pending part whose concept has modalities becomes a modified
                  concept of its own, one successor per modality (and per non-primitive
                  specialization);
``link``          a candidate primitive (or a finished tree) fills a pending part, one
                  successor per candidate the *candidate* hook offers, in its order;
``skip``          an optional pending part (or a repeatable one that has its minimum) is left;
``instantiate``   bottom-up: when a modified concept has nothing pending, its restrictions
                  are checked, its attributes computed and it becomes an instance, which
                  fills the waiting part below it (or becomes a root);
``role``          bottom-up modification: a new root is hypothesised as a part of a larger
                  concept, one successor per role the *role* hook allows;
``conjoin``       a new root sharing primitives with an earlier root is conjoined with it
                  (X△Y of thesis 3.2.2, :func:`ernest.instances.conjoin`);
``start``         bottom-up: analysis (re)starts at a primitive the *start* hook proposes;
``fallback``      the proposed start points are given up (marked examined), so analysis can
                  end when nothing more is found;
``keep``/``drop`` a new root of the goal concept may stay a tree of its own; any other root
                  that takes no role is given up (its primitives stay examined, unexplained).

Judgment and order (A*-style). The cost of a solution is

    g = Σ over instances made (1 − J(instance)) + u · (primitives left unexplained) + r · (trees)

with J the concept's judgment in [0, 1] (default 1), ``u`` = ``control.unexplained_cost``
(default 1) and ``r`` = ``control.root_cost`` (default 0). A state that is not a solution
is ranked by f = Σ(1 − J) + max(u · (primitives examined and given up) + r · min(1, trees),
min(r, u)): what it has given up so far (a primitive given up may still be used later, so
this part guesses rather than bounds) plus at least one tree or one unexplained primitive,
which every solution has. When no primitive has been given up -- always so top-down, where
examined means used -- f is an admissible estimate. States that need more primitives than
remain (each pending part needs at least :meth:`KnowledgeBase.min_primitives`) are pruned.
Nodes are expanded by lowest f (rounded down to ``control.cost_resolution``, default 1e-9,
so that a KB can make small judgment differences count as ties); ties go to the state that
explains more primitives, then the deeper one, then the one generated first -- fully
deterministic.
"""
from __future__ import annotations

import heapq
import math
import itertools
import time
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Mapping, Sequence

import networkx as nx

from .errors import ErnestError, ExpressionError, InputError
from .instances import Instance, Primitive, conjoin
from .model import Computation, KnowledgeBase, PartLink, Role

DEFAULT_MAX_NODES = 20000
MAX_DEAD_ENDS = 20   # deepest states where a modified concept could not go on


# ---------------------------------------------------------------------------------------
# data of the search
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Frame:
    """A modified concept: a concept with one modality chosen, some parts bound, the rest
    pending (``agenda``: part indexes in the order they will be worked on)."""

    concept: str
    modality: int
    bound: tuple[tuple[int, Instance], ...] = ()
    agenda: tuple[int, ...] = ()
    waiting: int | None = None          # part index of the frame below this one fills
    notes: tuple[tuple[str, Any], ...] = ()   # constraints / annotations from hooks
    origin: str = "top-down"
    created_used: int = 0
    created_pending: int = 0

    def count(self, index: int) -> int:
        return sum(1 for i, _ in self.bound if i == index)

    def note(self, key: str, default=None):
        for k, v in reversed(self.notes):
            if k == key:
                return v
        return default

    @property
    def primitives(self) -> frozenset[str]:
        return frozenset().union(*(inst.primitives for _, inst in self.bound)) if self.bound else frozenset()


@dataclass(frozen=True, eq=False)
class State:
    """An analysis state: one node of the search tree."""

    roots: tuple[Instance, ...] = ()
    stack: tuple[Frame, ...] = ()
    used: frozenset[str] = frozenset()
    examined: frozenset[str] = frozenset()
    cost: float = 0.0
    depth: int = 0
    id: int = 0
    parent: int | None = None
    rule: str = "initial"
    concept: str = ""
    detail: str = ""
    fresh_root: bool = False   # the last root was just made and awaits role/conjoin

    @property
    def focus(self) -> Frame | None:
        return self.stack[-1] if self.stack else None

    def tree_primitives(self) -> frozenset[str]:
        """Primitives bound in the modified concepts under construction."""
        return frozenset().union(*(f.primitives for f in self.stack)) if self.stack else frozenset()

    def signature(self):
        return (tuple(sorted((r.signature() for r in self.roots), key=repr)),
                tuple((f.concept, f.modality, tuple((i, x.signature()) for i, x in f.bound),
                       f.agenda, f.waiting, repr(f.notes)) for f in self.stack),
                self.examined, self.fresh_root)


@dataclass
class Candidate:
    """What a candidate hook may return instead of a bare id: the item (a primitive id or
    a root :class:`Instance`), notes for the modified concept, and a judgment."""

    item: Any
    notes: Mapping[str, Any] = field(default_factory=dict)
    judgment: float = 1.0
    concept: str | None = None


@dataclass
class Context:
    """What hook and attribute functions receive."""

    kb: KnowledgeBase
    state: State | None
    primitives: Mapping[str, Primitive]
    order: Sequence[str]
    meta: Mapping[str, Any]
    frame: Frame | None = None
    part: PartLink | None = None
    concept: str | None = None
    parts: Mapping[str, list[Instance]] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)
    primitive: Primitive | None = None
    instance: Instance | None = None
    args: Mapping[str, Any] = field(default_factory=dict)

    def note(self, key, default=None):
        return self.frame.note(key, default) if self.frame is not None else default

    def frame_notes(self) -> dict:
        return dict(self.frame.notes) if self.frame else {}


@dataclass
class Dataset:
    """The input of an analysis: primitives (in a meaningful order) and free metadata."""

    primitives: list[Primitive]
    meta: dict[str, Any] = field(default_factory=dict)
    source: str | None = None

    @staticmethod
    def from_tokens(tokens: Iterable[str]) -> "Dataset":
        """A row of tokens: primitive ``t<i>`` instantiates concept ``token``."""
        return Dataset([Primitive(f"t{i}", str(t), {"position": i}) for i, t in enumerate(tokens)])


@dataclass
class Solution:
    state: State

    @property
    def roots(self) -> tuple[Instance, ...]:
        return self.state.roots

    @property
    def cost(self) -> float:
        return self.state.cost

    @property
    def root(self) -> Instance | None:
        return self.state.roots[0] if len(self.state.roots) == 1 else None


@dataclass
class AnalysisResult:
    """Outcome of :func:`analyze`: the k best solutions, the search tree, statistics."""

    solutions: list[Solution]
    tree: nx.DiGraph
    partial: bool
    reason: str
    stats: dict[str, Any]
    best_state: State | None
    kb: KnowledgeBase
    dataset: Dataset
    dead_ends: list[State] = field(default_factory=list)

    @property
    def accepted(self) -> bool:
        return bool(self.solutions)

    @property
    def best(self) -> Solution | None:
        if self.solutions:
            return self.solutions[0]
        return Solution(self.best_state) if self.best_state is not None else None

    def solution_path(self, k: int = 0) -> list[int]:
        """Search-tree node ids from the root to solution ``k`` (or the best partial state)."""
        target = self.solutions[k].state.id if k < len(self.solutions) else (
            self.best_state.id if self.best_state else None)
        path = []
        while target is not None:
            path.append(target)
            preds = list(self.tree.predecessors(target))
            target = preds[0] if preds else None
        return path[::-1]


# ---------------------------------------------------------------------------------------
# the search
# ---------------------------------------------------------------------------------------
class _Analyzer:
    def __init__(self, kb: KnowledgeBase, dataset: Dataset, max_nodes, max_seconds, k_best,
                 strategy, record_tree):
        self.kb = kb
        self.dataset = dataset
        self.control = kb.control
        self.primitives = {p.id: p for p in dataset.primitives}
        if len(self.primitives) != len(dataset.primitives):
            raise InputError("primitive ids must be unique", dataset.source)
        self.order = [p.id for p in dataset.primitives]
        self.max_nodes = max_nodes or self.control.get("max_nodes", DEFAULT_MAX_NODES)
        self.max_seconds = max_seconds if max_seconds is not None else self.control.get("max_seconds")
        self.k_best = k_best or self.control.get("k_best", 1)
        self.strategy = strategy or self.control.get("strategy", "top-down")
        self.conjoin = bool(self.control.get("conjoin", False))
        self.fallback = bool(self.control.get("fallback", self.strategy == "bottom-up"))
        self.merge = bool(self.control.get("merge_equivalent", True))
        self.prune_infeasible = bool(self.control.get("prune_infeasible", True))
        self.unexplained_cost = float(self.control.get("unexplained_cost", 1.0))
        self.root_cost = float(self.control.get("root_cost", 0.0))
        self.resolution = float(self.control.get("cost_resolution", 1e-9))
        # every solution either keeps a tree or leaves a primitive unexplained
        self.estimate = min(self.root_cost, self.unexplained_cost) if dataset.primitives else 0.0
        self.record = record_tree
        self.tree = nx.DiGraph()
        self._ids = itertools.count()
        self._seq = itertools.count()
        self.total = len(self.primitives)

    # -- helpers ------------------------------------------------------------------------
    def ctx(self, state, **kw) -> Context:
        return Context(self.kb, state, self.primitives, self.order, self.dataset.meta, **kw)

    def call(self, comp: Computation, ctx: Context):
        if comp.expression is not None:
            return comp.expression.evaluate(_Env(ctx))
        ctx.args = comp.args
        try:
            return comp.function(ctx)
        except ErnestError:
            raise
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            # a domain function that cannot read the data it was given: bad input for this KB
            raise InputError(f"{comp.function_name} cannot handle this input "
                             f"({type(exc).__name__}: {exc})", self.dataset.source) from exc

    def hook(self, name: str, concept: str | None = None) -> Computation | None:
        if concept in self.kb.concepts and name in self.kb.concepts[concept].hooks:
            return self.kb.concepts[concept].hooks[name]
        return self.kb.hooks.get(name)

    def new_state(self, parent: State | None, **changes) -> State:
        base = parent if parent is not None else State()
        changes.setdefault("depth", base.depth + 1 if parent is not None else 0)
        changes.setdefault("fresh_root", False)
        return replace(base, id=next(self._ids), parent=parent.id if parent else None, **changes)

    def pending_need(self, stack: Sequence[Frame]) -> int:
        """Least number of further primitives the pending parts of ``stack`` need."""
        need = 0
        for frame in stack:
            parts = self.kb.concepts[frame.concept].modalities[frame.modality].parts
            for idx in frame.agenda:
                if idx == frame.agenda[0] and frame is not stack[-1] and frame.count(idx) < parts[idx].min:
                    # the frame above fills this part; its own needs count instead
                    missing = max(parts[idx].min - frame.count(idx) - 1, 0)
                else:
                    missing = max(parts[idx].min - frame.count(idx), 0)
                need += missing * self.kb.min_primitives(parts[idx].concept)
        return need

    def feasible(self, state: State) -> bool:
        if not self.prune_infeasible:
            return True
        # with conjoin, primitives of other finished trees may be shared by the current one
        taken = len(state.tree_primitives()) if self.conjoin else len(state.used)
        return taken + self.pending_need(state.stack) <= self.total

    # -- rules --------------------------------------------------------------------------
    def initial(self) -> list[State]:
        root = self.new_state(None, rule="initial", concept=self.kb.goal, detail="analysis begins")
        return [root]

    def successors(self, state: State) -> list[State]:
        if state.stack:
            return self.work_on_focus(state)
        if state.fresh_root:
            return self.bottom_up(state)
        if self.strategy == "top-down":
            if state.roots:
                return []
            return self.expand(state, self.kb.goal, waiting=None)
        return self.start(state)

    def expand(self, state: State, concept: str, waiting: int | None) -> list[State]:
        out = []
        now_used = len(state.used)
        now_pending = self.pending_need(state.stack)
        for frame in state.stack:
            if frame.concept == concept and frame.created_used == now_used and \
                    frame.created_pending == now_pending and frame.origin == "top-down":
                self.prune(state, "expand", concept, "cycle: the same concept again with nothing gained")
                return []
        for cname in self.kb.specializations(concept):
            c = self.kb.concepts[cname]
            for m, mod in enumerate(c.modalities):
                frame = Frame(cname, m, agenda=tuple(range(len(mod.parts))), waiting=waiting,
                              origin="top-down", created_used=now_used, created_pending=now_pending)
                detail = mod.name or " ".join(p.concept for p in mod.parts)
                s = self.new_state(state, stack=state.stack + (frame,), rule="expand",
                                   concept=cname, detail=f"modality {m + 1}: {detail}")
                out.append(s)
        return out

    def work_on_focus(self, state: State) -> list[State]:
        frame = state.focus
        mod = self.kb.concepts[frame.concept].modalities[frame.modality]
        if not frame.agenda:
            return self.instantiate(state)
        idx = frame.agenda[0]
        link = mod.parts[idx]
        out: list[State] = []
        have = frame.count(idx)
        if link.max is None or have < link.max:
            out.extend(self.link(state, frame, idx, link))
            if link.expand and any(not self.kb.concepts[s].is_primitive
                                   for s in self.kb.specializations(link.concept)):
                out.extend(self.expand(state, link.concept, waiting=idx))
        if have >= link.min:
            done = replace(frame, agenda=frame.agenda[1:])
            out.append(self.new_state(state, stack=state.stack[:-1] + (done,), rule="skip",
                                      concept=frame.concept,
                                      detail=f"no (more) {link.role}"))
        return out

    def candidates(self, state: State, frame: Frame, link: PartLink) -> list[Candidate]:
        comp = self.hook("candidates", frame.concept)
        tree_prims = state.tree_primitives()
        if comp is None:
            items = [pid for pid in self.order if pid not in state.used]
        else:
            items = self.call(comp, self.ctx(state, frame=frame, part=link, concept=frame.concept))
        out = []
        for item in items or ():
            cand = item if isinstance(item, Candidate) else Candidate(item)
            if isinstance(cand.item, Instance):
                if cand.item.primitives & tree_prims or not self.kb.is_a(cand.item.concept, link.concept):
                    continue
            else:
                p = self.primitives.get(cand.item)
                if p is None:
                    raise ErnestError(f"candidate hook offered unknown primitive {cand.item!r}")
                if p.id in tree_prims or (p.id in state.used and not self.conjoin):
                    continue
                if not self.kb.is_a(cand.concept or p.concept, link.concept):
                    continue
            out.append(cand)
        return out

    def link(self, state: State, frame: Frame, idx: int, link: PartLink) -> list[State]:
        out = []
        for cand in self.candidates(state, frame, link):
            if isinstance(cand.item, Instance):
                inst = cand.item
                roots = tuple(r for r in state.roots if r is not inst)
                label = f"{inst.concept} tree"
            else:
                p = self.primitives[cand.item]
                inst = self.primitive_instance(state, p, cand.concept, cand.judgment)
                if inst is None:
                    continue
                roots = state.roots
                label = p.id
            notes = frame.notes + tuple(cand.notes.items())
            bound = frame.bound + ((idx, inst),)
            agenda = frame.agenda
            if link.max is not None and frame.count(idx) + 1 >= link.max:
                agenda = agenda[1:]
            new_frame = replace(frame, bound=bound, agenda=agenda, notes=notes)
            s = self.new_state(state, roots=roots, stack=state.stack[:-1] + (new_frame,),
                               used=state.used | inst.primitives,
                               examined=state.examined | inst.primitives,
                               cost=state.cost + (1.0 - inst.judgment),
                               rule="link", concept=inst.concept,
                               detail=f"{label} as {link.role} of {frame.concept}")
            out.append(s)
        return out

    def primitive_instance(self, state, p: Primitive, concept=None, judgment=1.0) -> Instance | None:
        cname = concept or p.concept
        c = self.kb.concepts.get(cname)
        if c is None:
            return Instance.of_primitive(p, cname, judgment=judgment)
        ctx = self.ctx(state, concept=cname, primitive=p)
        ok, reason = self.compute(c, ctx)
        if not ok:
            self.prune(state, "link", cname, reason)
            return None
        j = self.call(c.judgment, ctx) if c.judgment else judgment
        return Instance.of_primitive(p, cname, attributes=dict(ctx.values), judgment=float(j))

    def compute(self, concept, ctx: Context) -> tuple[bool, str]:
        """Compute attributes, then check restrictions; (ok, reason)."""
        try:
            for name, comp in concept.attributes.items():
                ctx.values[name] = self.call(comp, ctx)
            for r in concept.restrictions:
                res = self.call(r.computation, ctx)
                reason = None
                if isinstance(res, tuple):
                    res, reason = res
                if not res:
                    return False, f"restriction {r.name!r} of {concept.name} failed" + (
                        f": {reason}" if reason else "")
        except ExpressionError as exc:
            return False, f"{concept.name}: {exc}"
        return True, ""

    def make_instance(self, state, concept_name: str, modality: int, parts, notes=()) -> tuple[Instance | None, str]:
        concept = self.kb.concepts[concept_name]
        by_role: dict[str, list[Instance]] = {}
        for role, inst in parts:
            by_role.setdefault(role, []).append(inst)
        frame = Frame(concept_name, modality, notes=tuple(notes))
        ctx = self.ctx(state, frame=frame, concept=concept_name, parts=by_role)
        ok, reason = self.compute(concept, ctx)
        if not ok:
            return None, reason
        try:
            j = float(self.call(concept.judgment, ctx)) if concept.judgment else 1.0
        except ExpressionError as exc:
            return None, str(exc)
        return Instance(concept_name, parts=tuple(parts), modality=modality,
                        attributes=dict(ctx.values), judgment=j, notes=tuple(notes)), ""

    def instantiate(self, state: State) -> list[State]:
        frame = state.focus
        mod = self.kb.concepts[frame.concept].modalities[frame.modality]
        ordered = sorted(frame.bound, key=lambda b: (b[0], frame.bound.index(b)))
        parts = tuple((mod.parts[i].role, inst) for i, inst in ordered)
        inst, reason = self.make_instance(state, frame.concept, frame.modality, parts, frame.notes)
        if inst is None:
            self.prune(state, "instantiate", frame.concept, reason)
            return []
        rest = state.stack[:-1]
        cost = state.cost + (1.0 - inst.judgment)
        if rest and frame.waiting is not None:
            below = rest[-1]
            link = self.kb.concepts[below.concept].modalities[below.modality].parts[frame.waiting]
            agenda = below.agenda
            if link.max is not None and below.count(frame.waiting) + 1 >= link.max:
                agenda = agenda[1:]
            new_below = replace(below, bound=below.bound + ((frame.waiting, inst),), agenda=agenda)
            return [self.new_state(state, stack=rest[:-1] + (new_below,), cost=cost,
                                   rule="instantiate", concept=inst.concept,
                                   detail=f"{inst.concept} as {link.role} of {below.concept}")]
        return [self.new_state(state, stack=rest, roots=state.roots + (inst,), cost=cost,
                               rule="instantiate", concept=inst.concept, fresh_root=True,
                               detail=f"{inst.concept} instance ({len(inst.primitives)} primitives)")]

    def bottom_up(self, state: State) -> list[State]:
        """A root was just made: conjoin it with earlier roots it shares primitives with,
        or hypothesise its role in a larger concept; else analysis goes on elsewhere."""
        new = state.roots[-1]
        others = state.roots[:-1]
        shared = [r for r in others if r.primitives & new.primitives]
        if shared:
            return self.conjoin_roots(state, new, shared)
        out: list[State] = []
        if self.strategy == "bottom-up":
            for role in self.roles(state, new):
                out.append(self.hypothesise(state, new, role))
        if self.kb.is_a(new.concept, self.kb.goal):
            keep = self.new_state(state, rule="keep", concept=new.concept,
                                  detail=f"{new.concept} stays a tree of its own")
            # control.keep_first: try the tree as it is before hypothesising larger wholes
            out = [keep] + out if self.control.get("keep_first") else out + [keep]
        else:
            # a part that fits nowhere is given up: its primitives stay examined, unexplained
            kept = frozenset().union(*(r.primitives for r in others)) if others else frozenset()
            out.append(self.new_state(state, roots=others, used=kept, rule="drop",
                                      concept=new.concept,
                                      detail=f"{new.concept} fits no larger concept"))
        return out

    def roles(self, state: State, inst: Instance) -> list[Role]:
        comp = self.hook("roles", inst.concept)
        if comp is None:
            return self.kb.roles_of(inst.concept)
        ctx = self.ctx(state, concept=inst.concept, instance=inst)
        result = self.call(comp, ctx)
        out = []
        for r in result or ():
            if isinstance(r, Role):
                out.append(r)
            else:  # (whole, role) pairs
                whole, role_name = r
                out.extend(x for x in self.kb.roles_of(inst.concept)
                           if x.whole == whole and x.role == role_name)
        return out

    def hypothesise(self, state: State, inst: Instance, role: Role) -> State:
        mod = self.kb.concepts[role.whole].modalities[role.modality]
        n = len(mod.parts)
        i = role.index
        if mod.ordered:
            agenda = tuple(range(i - 1, -1, -1)) + tuple(range(i + 1, n))
        else:
            agenda = tuple(k for k in range(n) if k != i)
        link = mod.parts[i]
        if link.max is None or link.max > 1:
            agenda = (i,) + agenda
        frame = Frame(role.whole, role.modality, bound=((i, inst),), agenda=agenda,
                      origin="bottom-up", created_used=len(state.used))
        return self.new_state(state, roots=state.roots[:-1], stack=(frame,), rule="role",
                              concept=role.whole,
                              detail=f"{inst.concept} as {role.role} of {role.whole}")

    def conjoin_roots(self, state: State, new: Instance, shared: list[Instance]) -> list[State]:
        out = []
        for current in shared:
            def rebuild(parent: Instance, new_parts):
                return self.rebuild(state, parent, new_parts)
            joined = conjoin(new, current, rebuild) or conjoin(current, new, rebuild)
            if joined is None:
                self.prune(state, "conjoin", new.concept,
                           f"{new.concept} and {current.concept} share primitives but do not unify")
                continue
            roots = tuple(r for r in state.roots if r is not new and r is not current) + (joined,)
            out.append(self.new_state(state, roots=roots, rule="conjoin", concept=joined.concept,
                                      fresh_root=True,
                                      detail=f"{new.concept} \u25b3 {current.concept}"))
        return out

    def rebuild(self, state, parent: Instance, new_parts) -> Instance | None:
        """Re-instantiate ``parent`` with changed parts: the first modality that admits them
        (its own first), attributes recomputed, restrictions checked; None if none does."""
        concept = self.kb.concepts[parent.concept]
        order = [parent.modality] + [m for m in range(len(concept.modalities)) if m != parent.modality]
        for m in order:
            parts = self._fit(concept.modalities[m], new_parts)
            if parts is None:
                continue
            inst, _ = self.make_instance(state, parent.concept, m, parts, parent.notes)
            if inst is not None:
                return inst
        return self._rewrap(state, parent, new_parts, order)

    def _rewrap(self, state, parent: Instance, new_parts, order) -> Instance | None:
        """Second try: a part whose instance has a single part may be re-wrapped into the
        concept of a link no other part fills (e.g. a whole that now contributes two kinds of
        features becomes a part of a third kind, thesis App. A.2)."""
        concept = self.kb.concepts[parent.concept]
        for m in order:
            mod = concept.modalities[m]
            have = {r for r, _ in new_parts}
            for k, (role, inst) in enumerate(new_parts):
                if len(inst.parts) != 1:
                    continue
                content = inst.parts[0][1]
                for link in mod.parts:
                    if link.role in have or link.concept == inst.concept:
                        continue
                    wrapper = self.kb.concepts[link.concept]
                    for wm, wmod in enumerate(wrapper.modalities):
                        if len(wmod.parts) == 1 and self.kb.is_a(content.concept, wmod.parts[0].concept):
                            wrapped, _ = self.make_instance(state, link.concept, wm,
                                                           ((wmod.parts[0].role, content),))
                            if wrapped is None:
                                continue
                            trial = new_parts[:k] + ((link.role, wrapped),) + new_parts[k + 1:]
                            parts = self._fit(mod, trial)
                            if parts is None:
                                continue
                            made, _ = self.make_instance(state, parent.concept, m, parts, parent.notes)
                            if made is not None:
                                return made
        return None

    def _fit(self, mod, new_parts):
        """``new_parts`` assigned to the part links of ``mod``: by position when the lengths
        agree, else by role; counts must lie within each link's min..max."""
        if len(mod.parts) == len(new_parts) and all(
                self.kb.is_a(i.concept, p.concept) for p, (_, i) in zip(mod.parts, new_parts)):
            return tuple((p.role, i) for p, (_, i) in zip(mod.parts, new_parts))
        links = {p.role: p for p in mod.parts}
        counts: dict[str, int] = {}
        for role, inst in new_parts:
            link = links.get(role)
            if link is None or not self.kb.is_a(inst.concept, link.concept):
                return None
            counts[role] = counts.get(role, 0) + 1
        for p in mod.parts:
            n = counts.get(p.role, 0)
            if n < p.min or (p.max is not None and n > p.max):
                return None
        return tuple(new_parts)

    def start(self, state: State) -> list[State]:
        anchor = self.control.get("anchor")
        comp = self.hook("start", anchor) if anchor else self.hook("start")
        if comp is not None:
            items = list(self.call(comp, self.ctx(state)) or ())
        else:
            items = [pid for pid in self.order if pid not in state.examined]
        items = [c if isinstance(c, Candidate) else Candidate(c) for c in items]
        items = [c for c in items if c.item not in state.examined and c.item not in state.used]
        out = []
        for cand in items:
            p = self.primitives[cand.item]
            inst = self.primitive_instance(state, p, cand.concept, cand.judgment)
            if inst is None:
                continue
            out.append(self.new_state(state, roots=state.roots + (inst,), used=state.used | {p.id},
                                      examined=state.examined | {p.id}, fresh_root=True,
                                      cost=state.cost + (1.0 - inst.judgment),
                                      rule="start", concept=anchor or inst.concept,
                                      detail=f"start at {inst.concept} {p.id}"))
        if items and self.fallback:
            marked = frozenset(c.item for c in items)
            out.append(self.new_state(state, examined=state.examined | marked, rule="fallback",
                                      concept=anchor or self.kb.goal,
                                      detail="give up start points " + ", ".join(sorted(marked))))
        return out

    # -- goal ---------------------------------------------------------------------------
    def is_goal(self, state: State) -> bool:
        if state.stack or state.fresh_root:
            return False
        comp = self.hook("goal_condition")
        if comp is not None:
            return bool(self.call(comp, self.ctx(state)))
        if self.strategy == "top-down":
            return (len(state.roots) == 1 and self.kb.is_a(state.roots[0].concept, self.kb.goal)
                    and len(state.used) == self.total)
        return len(state.examined | state.used) == self.total

    def priority(self, state: State) -> float:
        """f of a state that is not a solution: its cost so far, the primitives it examined
        and left unexplained (they may still be used later, so this is a guess, not a bound),
        one tree -- at least the estimate min(r, u)."""
        given_up = len(state.examined - state.used)
        # trees may still be conjoined into one: count one
        so_far = self.unexplained_cost * given_up + self.root_cost * min(1, len(state.roots))
        return state.cost + max(so_far, self.estimate)

    def goal_cost(self, state: State) -> float:
        unexplained = self.total - len(state.used)
        return state.cost + self.unexplained_cost * unexplained + self.root_cost * len(state.roots)

    # -- bookkeeping --------------------------------------------------------------------
    def add_node(self, state: State, status="open", reason=""):
        if not self.record:
            return
        self.tree.add_node(state.id, rule=state.rule, concept=state.concept, detail=state.detail,
                           cost=round(state.cost, 6), status=status, reason=reason,
                           depth=state.depth, used=len(state.used))
        if state.parent is not None:
            self.tree.add_edge(state.parent, state.id)

    def prune(self, state: State, rule: str, concept: str, reason: str):
        if not self.record:
            return
        pid = ("pruned", next(self._ids))
        self.tree.add_node(pid, rule=rule, concept=concept, detail="", cost=round(state.cost, 6),
                           status="pruned", reason=reason, depth=state.depth + 1, used=len(state.used))
        self.tree.add_edge(state.id, pid)

    # -- main loop ----------------------------------------------------------------------
    def run(self) -> AnalysisResult:
        t0 = time.perf_counter()
        heap: list = []
        seen: set = set()
        solutions: list[Solution] = []
        expanded = generated = merged = 0
        reason = "exhausted"
        best_partial: State | None = None
        dead_ends: list[State] = []

        def push(s: State):
            nonlocal generated, merged
            generated += 1
            if not self.feasible(s):
                if self.record:
                    self.add_node(s, "pruned", "needs more primitives than remain")
                return
            if self.merge:
                sig = s.signature()
                if sig in seen:
                    merged += 1
                    if self.record:
                        self.add_node(s, "pruned", "equivalent to an earlier state")
                    return
                seen.add(sig)
            goal = self.is_goal(s)
            f = self.goal_cost(s) if goal else self.priority(s)
            self.add_node(s, "open")
            if self.record:
                self.tree.nodes[s.id]["f"] = round(f, 6)
            key = math.floor(f / self.resolution + 1e-9) * self.resolution
            heapq.heappush(heap, (key, -len(s.used), -s.depth, next(self._seq), goal, f, s))

        for s in self.initial():
            push(s)
        while heap:
            if expanded >= self.max_nodes:
                reason = "node budget"
                break
            if self.max_seconds is not None and time.perf_counter() - t0 > self.max_seconds:
                reason = "time budget"
                break
            _, _, _, _, goal, f, state = heapq.heappop(heap)
            if goal:
                solutions.append(Solution(replace(state, cost=f)))
                if self.record:
                    self.tree.nodes[state.id]["status"] = "goal"
                    self.tree.nodes[state.id]["cost"] = f
                if len(solutions) >= self.k_best:
                    reason = "goal"
                    break
                continue
            expanded += 1
            if self.record:
                self.tree.nodes[state.id]["status"] = "expanded"
            if best_partial is None or (len(state.used), -state.cost, -state.id) > \
                    (len(best_partial.used), -best_partial.cost, -best_partial.id):
                if not state.stack:
                    best_partial = state
            succ = self.successors(state)
            if not succ and state.stack:
                dead_ends.append(state)
                if len(dead_ends) > 4 * MAX_DEAD_ENDS:
                    dead_ends.sort(key=lambda s: (-len(s.used), s.id))
                    del dead_ends[MAX_DEAD_ENDS:]
            for s in succ:
                push(s)
        if solutions and reason == "exhausted":
            reason = "goal"
        partial = reason in ("node budget", "time budget")
        stats = {"expanded": expanded, "generated": generated, "merged": merged,
                 "seconds": round(time.perf_counter() - t0, 6), "primitives": self.total}
        dead_ends.sort(key=lambda s: (-len(s.used), s.id))
        return AnalysisResult(solutions, self.tree, partial, reason, stats, best_partial,
                              self.kb, self.dataset, dead_ends[:MAX_DEAD_ENDS])


class _Env(Mapping):
    """The names an expression sees: attributes computed so far, roles, primitive data,
    frame notes, and ``kb`` (the KB's ``data``)."""

    def __init__(self, ctx: Context):
        self.ctx = ctx

    def __getitem__(self, key):
        ctx = self.ctx
        if key in ctx.values:
            return ctx.values[key]
        if key in ctx.parts:
            filled = ctx.parts[key]
            return filled[0] if len(filled) == 1 else filled
        if key == "parts":
            return [i for v in ctx.parts.values() for i in v]
        if key == "kb":
            return ctx.kb.data
        if key == "data" and ctx.primitive is not None:
            return dict(ctx.primitive.data)
        if key == "notes":
            return ctx.frame_notes()
        if ctx.primitive is not None:
            try:
                return ctx.primitive.value(key)
            except ExpressionError:
                pass
        if ctx.concept is not None:
            concept = ctx.kb.concepts[ctx.concept]
            for mod in concept.modalities:
                for p in mod.parts:
                    if p.role == key:
                        return [] if p.max != 1 else None
        raise KeyError(key)

    def __iter__(self):
        return iter(())

    def __len__(self):
        return 0


def analyze(kb: KnowledgeBase, dataset: Dataset, *, max_nodes: int | None = None,
            max_seconds: float | None = None, k_best: int | None = None,
            strategy: str | None = None, record_tree: bool = True) -> AnalysisResult:
    """Analyse ``dataset`` with ``kb``: best-first search for interpretations of the goal.

    Parameters
    ----------
    kb : KnowledgeBase
    dataset : Dataset
        Primitives to interpret (e.g. :meth:`Dataset.from_tokens`).
    max_nodes, max_seconds : budgets; when one ends, the best state so far is returned and
        the result is flagged ``partial``. Defaults from the KB's ``control``.
    k_best : number of solutions to collect (best first).
    strategy : ``"top-down"`` (expand the goal) or ``"bottom-up"`` (start at primitives,
        hypothesise roles); default from the KB.
    record_tree : keep the search tree (for export); off for speed.

    Examples
    --------
    >>> from ernest.kbload import loads_kb
    >>> kb = loads_kb('''
    ... name: ab
    ... goal: S
    ... control: {candidates: ernest.sequential}
    ... concepts:
    ...   S: {modalities: [{parts: [a, S, b], ordered: true}, {parts: [a, b], ordered: true}]}
    ...   a: {primitive: true}
    ...   b: {primitive: true}
    ... ''')
    >>> r = analyze(kb, Dataset.from_tokens("aabb"))
    >>> r.accepted, repr(r.best.root)
    (True, 'S(a=a(t0), S=S(a=a(t1), b=b(t2)), b=b(t3))')
    >>> analyze(kb, Dataset.from_tokens("aab")).accepted
    False
    """
    return _Analyzer(kb, dataset, max_nodes, max_seconds, k_best, strategy, record_tree).run()
