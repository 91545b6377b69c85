"""The knowledge model: concepts, their links, modalities, attributes, restrictions.

Plain dataclasses, built by :mod:`ernest.kbload` from a YAML file (or by hand). A concept
without modalities is *primitive*: primitives of the input data instantiate it directly.
Specializations inherit their general concept's modalities, attributes, restrictions,
judgment and hooks; whatever they define themselves overrides what they inherit under the
same name (:meth:`KnowledgeBase.resolve` does the merge once, at load time).

Examples
--------
>>> s = Concept("S", modalities=[Modality([PartLink("a", "A"), PartLink("b", "B")], ordered=True)])
>>> kb = KnowledgeBase("demo", {"S": s, "A": Concept("A"), "B": Concept("B")}, goal="S")
>>> kb.concepts["A"].is_primitive, kb.min_primitives("S")
(True, 2)
>>> [(r.whole, r.role) for r in kb.roles_of("A")]
[('S', 'a')]
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal

from .control import Control, control_from_mapping
from .expressions import Expression


@dataclass
class Computation:
    """How a value is computed: an expression, or a named domain function (with arguments)."""

    expression: Expression | None = None
    function: Callable | None = None
    function_name: str | None = None
    args: dict[str, Any] = field(default_factory=dict)
    where: tuple = ()          # the path of its definition in the KB file (for messages)

    @property
    def source(self) -> str:
        if self.expression is not None:
            return self.expression.source
        return f"{self.function_name}()"


@dataclass
class PartLink:
    """A part (or concrete) link of a modality.

    ``min``/``max`` bound how many instances fill the role (``max=None``: unbounded); an
    optional part has ``min == 0``. A context-dependent part can only be found within its
    whole: it is never a start point of bottom-up analysis, and no role hook hypothesises a
    whole for it.
    """

    role: str
    concept: str
    kind: Literal["part", "concrete"] = "part"
    min: int = 1
    max: int | None = 1
    context_dependent: bool = False
    expand: bool = True

    @property
    def obligatory(self) -> bool:
        return self.min > 0


@dataclass
class Modality:
    """One alternative definition of a concept: its part links, optionally in a fixed order
    (the adjacency string of App. C.1)."""

    parts: list[PartLink]
    ordered: bool = False
    name: str | None = None

    def part(self, role: str) -> PartLink:
        for p in self.parts:
            if p.role == role:
                return p
        raise KeyError(role)


@dataclass
class Restriction:
    """A predicate over a new instance; it must hold before the instance is made."""

    name: str
    computation: Computation


@dataclass
class Concept:
    """A concept of the network (see ``docs/kb-format.md`` for every key)."""

    name: str
    modalities: list[Modality] = field(default_factory=list)
    specializes: list[str] = field(default_factory=list)
    attributes: dict[str, Computation] = field(default_factory=dict)
    restrictions: list[Restriction] = field(default_factory=list)
    judgment: Computation | None = None
    hooks: dict[str, Computation] = field(default_factory=dict)
    description: str = ""
    abstract: bool = False

    @property
    def is_primitive(self) -> bool:
        return not self.modalities


@dataclass(frozen=True)
class Role:
    """A place a concept can fill: part ``role`` of modality ``modality`` of ``whole``."""

    whole: str
    modality: int
    role: str
    index: int


@dataclass
class KnowledgeBase:
    """A set of concepts with a goal concept and the control settings of its analysis."""

    name: str
    concepts: dict[str, Concept]
    goal: str
    control: Control = field(default_factory=Control)
    hooks: dict[str, Computation] = field(default_factory=dict)
    description: str = ""
    source: str | None = None
    data: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.control, Control):  # a mapping written by hand
            self.control = control_from_mapping(self.control)
        self._roles: dict[str, list[Role]] | None = None
        self._min: dict[str, int] | None = None
        self._generals: dict[str, set[str]] = {}

    # -- specialization ---------------------------------------------------------------
    def generalizations(self, name: str) -> set[str]:
        """``name`` and every concept it specializes, transitively."""
        if name not in self._generals:
            seen, todo = set(), [name]
            while todo:
                c = todo.pop()
                if c in seen or c not in self.concepts:
                    continue
                seen.add(c)
                todo.extend(self.concepts[c].specializes)
            self._generals[name] = seen
        return self._generals[name]

    def is_a(self, name: str, general: str) -> bool:
        """True when ``name`` is ``general`` or one of its specializations."""
        return general in self.generalizations(name)

    def memo(self, name: str) -> dict:
        """A dict kept with this KB for what the search derives from it alone (its
        concepts, hooks and control), so that each analysis does not derive it again.
        A KB made from this one with :func:`dataclasses.replace` starts with none."""
        return self.__dict__.setdefault("_memo_" + name, {})

    def specializations(self, general: str) -> list[str]:
        """``general`` and every concept that specializes it, in KB order."""
        cache = self.memo("specializations")
        if general not in cache:
            cache[general] = [c for c in self.concepts if self.is_a(c, general)]
        return cache[general]

    # -- indexes ------------------------------------------------------------------------
    def roles_of(self, name: str) -> list[Role]:
        """Every place (whole, modality, role) an instance of ``name`` can fill, in KB order."""
        if self._roles is None:
            index: dict[str, list[Role]] = {}
            for whole in self.concepts.values():
                for m, mod in enumerate(whole.modalities):
                    for i, part in enumerate(mod.parts):
                        index.setdefault(part.concept, []).append(Role(whole.name, m, part.role, i))
            self._roles = index
        out: list[Role] = []
        for general in sorted(self.generalizations(name), key=list(self.concepts).index):
            out.extend(r for r in self._roles.get(general, [])
                       if not self.concepts[r.whole].modalities[r.modality].parts[r.index].context_dependent)
        return out

    def min_primitives(self, name: str) -> int:
        """The least number of primitives an instance of ``name`` explains (fixed point over
        modalities; a primitive concept explains one). The search uses it as an admissible
        estimate of what a pending part still needs."""
        if self._min is None:
            big = 10 ** 9
            best = {c: (1 if k.is_primitive else big) for c, k in self.concepts.items()}
            changed = True
            while changed:
                changed = False
                for c, k in self.concepts.items():
                    for mod in k.modalities:
                        total = sum(p.min * self._min_of(best, p.concept) for p in mod.parts)
                        if total < best[c]:
                            best[c] = total
                            changed = True
            self._min = best
        return self._min.get(name, 1)

    def _min_of(self, best: dict[str, int], concept: str) -> int:
        # a part may be filled by any specialization of its concept
        return min(best[s] for s in self.specializations(concept)) if concept in best else 1
