"""The data of the search: analysis states, modified concepts, hook contexts, results.

Plain frozen dataclasses (:class:`Frame`, :class:`State`) so that states can be shared
between search nodes and compared by :meth:`State.signature`. What a hook function gets is
one typed context per kind of hook (``docs/kb-format.md``, *hooks*):

=====================  ====================  ==========================================
hook                   context               returns
=====================  ====================  ==========================================
``start``              :class:`SearchContext` list of :class:`Candidate` (primitive ids)
``goal_condition``     :class:`SearchContext` bool
``candidates``         :class:`PartContext`   list of :class:`Candidate` (ids or trees)
``roles``              :class:`RoleContext`   list of :class:`~ernest.model.Role`
attribute              :class:`ValueContext`  any value
restriction            :class:`ValueContext`  :class:`Verdict` (expressions: bool)
judgment               :class:`ValueContext`  a finite number in [0, 1]
=====================  ====================  ==========================================
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import networkx as nx

from .instances import Instance, Primitive
from .model import KnowledgeBase, PartLink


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
    created_cost: float = 0.0
    memo: tuple | None = None         # the chart key of the expansion this frame belongs to
    packed: bool = False              # equal to frames whose parts cover the same primitives

    def count(self, index: int) -> int:
        return sum(1 for i, _ in self.bound if i == index)

    def note(self, key: str, default=None):
        for k, v in reversed(self.notes):
            if k == key:
                return v
        return default

    def evolve(self, **changes) -> "Frame":
        """This frame with ``changes``: :func:`dataclasses.replace` without its generic
        field handling (the search makes a frame per link; replace was a tenth of a parse)."""
        new = object.__new__(Frame)
        fields = {k: v for k, v in self.__dict__.items() if k[0] != "_"}  # not the caches
        fields.update(changes)
        new.__dict__.update(fields)
        return new

    def signature(self):
        """What makes two frames interchangeable for the search (cached)."""
        cached = self.__dict__.get("_signature")
        if cached is None:
            bound = tuple((i, (x.concept, x.primitives) if self.packed else x.signature())
                          for i, x in self.bound)
            cached = (self.concept, self.modality, bound, self.agenda, self.waiting,
                      repr(self.notes) if self.notes else "")
            object.__setattr__(self, "_signature", cached)
        return cached

    @property
    def primitives(self) -> frozenset[str]:
        cached = self.__dict__.get("_primitives")
        if cached is None:
            cached = frozenset().union(*(inst.primitives for _, inst in self.bound)) if self.bound else frozenset()
            object.__setattr__(self, "_primitives", cached)
        return cached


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
        """Primitives bound in the modified concepts under construction (cached)."""
        cached = self.__dict__.get("_tree_primitives")
        if cached is None:
            cached = frozenset().union(*(f.primitives for f in self.stack)) if self.stack else frozenset()
            object.__setattr__(self, "_tree_primitives", cached)
        return cached

    def signature(self):
        roots = self.roots
        if len(roots) > 1:  # the roots as a multiset
            roots = tuple(sorted((r.signature() for r in roots), key=repr))
        else:
            roots = tuple([r.signature() for r in roots])
        return (roots, tuple([f.signature() for f in self.stack]), self.examined, self.fresh_root)


@dataclass
class Candidate:
    """What a candidate hook may return instead of a bare id: the item (a primitive id or
    a root :class:`Instance`), notes for the modified concept, and a judgment."""

    item: Any
    notes: Mapping[str, Any] = field(default_factory=dict)
    judgment: float = 1.0
    concept: str | None = None


@dataclass
class SearchContext:
    """What every hook sees: the KB, the state, the primitives (by id and in input order),
    the dataset's metadata and the hook's ``args`` from the KB."""

    kb: KnowledgeBase
    state: "State | None"
    primitives: Mapping[str, Primitive]
    order: Sequence[str]
    meta: Mapping[str, Any]
    args: Mapping[str, Any] = field(default_factory=dict)

    def note(self, key, default=None):
        frame = getattr(self, "frame", None)
        return frame.note(key, default) if frame is not None else default

    def frame_notes(self) -> dict:
        frame = getattr(self, "frame", None)
        return dict(frame.notes) if frame is not None else {}


#: the name domain modules import; every typed context is one
Context = SearchContext


@dataclass
class PartContext(SearchContext):
    """A ``candidates`` hook: the modified concept in focus and its pending part link."""

    frame: "Frame | None" = None
    part: PartLink | None = None

    @property
    def concept(self) -> str | None:
        return self.frame.concept if self.frame is not None else None


@dataclass
class RoleContext(SearchContext):
    """A ``roles`` hook: the new root instance whose place in a larger whole is sought."""

    instance: Instance | None = None

    @property
    def concept(self) -> str | None:
        return self.instance.concept if self.instance is not None else None


@dataclass
class ValueContext(SearchContext):
    """An attribute, restriction or judgment: the concept being instantiated, its frame,
    its parts by role (or the primitive it is made of), and the attribute values so far."""

    concept: str | None = None
    frame: "Frame | None" = None
    parts: Mapping[str, list[Instance]] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)
    primitive: Primitive | None = None


@dataclass(frozen=True)
class Verdict:
    """What a restriction function returns: whether it holds, and why not."""

    ok: bool
    reason: str = ""

    def __bool__(self) -> bool:
        return self.ok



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

