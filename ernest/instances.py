"""Primitives (the input data), instances (the analysis' results) and what walks them.

An :class:`Instance` ties a concept to data: a primitive instance wraps one
:class:`Primitive`; a compound instance has part instances by role. Instances are immutable
and shared between the states of a search. :func:`conjoin` is the X△Y of thesis 3.2.2.

Examples
--------
>>> a = Instance.of_primitive(Primitive("t0", "a"))
>>> s = Instance("S", parts=(("a", a),), modality=0)
>>> sorted(s.primitives), [i.concept for i in walk(s)]
(['t0'], ['S', 'a'])
>>> to_dict(s)["parts"][0]["role"]
'a'
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping

from .errors import ExpressionError

_ids = itertools.count(1)


@dataclass(frozen=True)
class Primitive:
    """One element of the input data: an id, the concept it instantiates, its data."""

    id: str
    concept: str
    data: Mapping[str, Any] = field(default_factory=dict, hash=False, compare=False)

    def value(self, name: str):
        if name == "id":
            return self.id
        if name == "concept":
            return self.concept
        if name in self.data:
            return self.data[name]
        raise ExpressionError(f"primitive {self.id} has no field {name!r}")


@dataclass(frozen=True, eq=False)
class Instance:
    """An instance of ``concept``.

    ``parts`` lists ``(role, instance)`` pairs in the order of the modality's part links
    (repeated roles keep their fill order); ``primitives`` is the set of primitive ids the
    instance explains; ``attributes`` its computed values; ``judgment`` in [0, 1].
    """

    concept: str
    parts: tuple[tuple[str, "Instance"], ...] = ()
    modality: int | None = None
    primitive: Primitive | None = None
    attributes: Mapping[str, Any] = field(default_factory=dict)
    judgment: float = 1.0
    uid: int = field(default_factory=lambda: next(_ids))
    notes: tuple[tuple[str, Any], ...] = ()   # annotations of the modified concept it came from

    @staticmethod
    def of_primitive(p: Primitive, concept: str | None = None, attributes=None,
                     judgment: float = 1.0) -> "Instance":
        return Instance(concept or p.concept, primitive=p, attributes=attributes or {},
                        judgment=judgment)

    @property
    def primitives(self) -> frozenset[str]:
        cached = self.__dict__.get("_primitives")
        if cached is None:
            if self.primitive is not None:
                cached = frozenset([self.primitive.id])
            else:
                cached = frozenset().union(*(i.primitives for _, i in self.parts))
            object.__setattr__(self, "_primitives", cached)
        return cached

    def role(self, role: str) -> list["Instance"]:
        """The part instances that fill ``role``."""
        return [i for r, i in self.parts if r == role]

    def value(self, name: str):
        """Attribute lookup used by expressions: attributes, then roles, then primitive data."""
        if name in self.attributes:
            return self.attributes[name]
        filled = self.role(name)
        if filled:
            return filled[0] if len(filled) == 1 else filled
        if name == "concept":
            return self.concept
        if name == "judgment":
            return self.judgment
        if name == "primitives":
            return sorted(self.primitives)
        if self.primitive is not None:
            return self.primitive.value(name)
        raise ExpressionError(f"instance of {self.concept} has no attribute {name!r}")

    def signature(self):
        """What makes two instances interchangeable for the search: concept, modality,
        parts by role with the primitives they explain, and the attribute values (the
        internal tree may differ where it changes no attribute)."""
        cached = self.__dict__.get("_signature")
        if cached is None:
            cached = (self.concept, self.modality, self.primitive.id if self.primitive else None,
                      tuple((r, i.concept, i.primitives, i._attribute_key()) for r, i in self.parts),
                      self._attribute_key())
            object.__setattr__(self, "_signature", cached)
        return cached

    def _attribute_key(self) -> str:
        return repr(sorted(self.attributes.items(), key=lambda kv: kv[0])) if self.attributes else ""

    def __repr__(self) -> str:
        if self.primitive is not None:
            return f"{self.concept}({self.primitive.id})"
        return f"{self.concept}(" + ", ".join(f"{r}={i!r}" for r, i in self.parts) + ")"


def walk(instance: Instance) -> Iterator[Instance]:
    """Pre-order walk of an instance tree."""
    stack = [instance]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(i for _, i in reversed(node.parts))


def leaves(instance: Instance) -> list[Instance]:
    """The primitive instances of a tree, left to right."""
    return [i for i in walk(instance) if i.primitive is not None]


def _jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        items = [_jsonable(v) for v in value]
        return sorted(items, key=repr) if isinstance(value, (set, frozenset)) else items
    if isinstance(value, Instance):
        return f"{value.concept}#{value.uid}"
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return value.item()
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def to_dict(instance: Instance, with_attributes: bool = True) -> dict:
    """A JSON-ready nested dict of an instance tree (schema in docs/kb-format.md)."""
    out: dict[str, Any] = {"concept": instance.concept}
    if instance.primitive is not None:
        out["primitive"] = instance.primitive.id
    else:
        out["modality"] = instance.modality
    if with_attributes and instance.attributes:
        out["attributes"] = _jsonable(dict(instance.attributes))
    out["judgment"] = round(float(instance.judgment), 6)
    if instance.parts:
        out["parts"] = [dict(role=r, **to_dict(i, with_attributes)) for r, i in instance.parts]
    return out


def to_text(instance: Instance, indent: str = "  ") -> str:
    """An indented text tree, one instance a line."""
    lines = []

    def rec(node: Instance, depth: int, role: str | None):
        label = node.concept if node.primitive is None else f"{node.concept} [{node.primitive.id}]"
        prefix = f"{role}: " if role and role != node.concept else ""
        lines.append(f"{indent * depth}{prefix}{label}")
        for r, child in node.parts:
            rec(child, depth + 1, r)
    rec(instance, 0, None)
    return "\n".join(lines)


def bracketed(instance: Instance) -> str:
    """A one-line bracketed form: ``S(NP(a), VP(b))``."""
    if instance.primitive is not None:
        return instance.concept
    return f"{instance.concept}(" + " ".join(bracketed(i) for _, i in instance.parts) + ")"


class InstanceVisitor:
    """Walk an instance tree calling ``visit_<CONCEPT>`` (non-identifier characters of the
    concept name become ``_``), else :meth:`generic_visit` -- like lark's visitors, named
    after the concepts instead of grammar rules."""

    def visit(self, instance: Instance):
        name = "visit_" + "".join(c if c.isalnum() else "_" for c in instance.concept)
        return getattr(self, name, self.generic_visit)(instance)

    def generic_visit(self, instance: Instance):
        for _, child in instance.parts:
            self.visit(child)


def conjoin(incoming: Instance, current: Instance, rebuild) -> Instance | None:
    """X△Y of thesis 3.2.2: in ``incoming`` the node that stands for a primitive shared with
    ``current`` is replaced by ``current``.

    ``rebuild(parent, new_parts) -> Instance | None`` re-instantiates a parent whose parts
    changed (choosing the modality that admits them, recomputing attributes and checking
    restrictions); ``None`` means the unification failed. Returns the conjoined tree, or
    ``None`` when the trees share nothing or no substitution is admissible.
    """
    shared = incoming.primitives & current.primitives
    if not shared:
        return None
    for target in sorted(shared):
        result = _substitute(incoming, target, current, rebuild)
        if result is not None and len(shared) > 1:
            # several shared objects: all their nodes are unified with the one inserted
            # current tree (thesis 3.2.2 case 3, App. A.2/B.1)
            result = _absorb(result, current, rebuild)
        if result is not None:
            return result
    return None


def _contains(node: Instance, target: Instance) -> bool:
    return any(n is target for n in walk(node))


def _absorb(node: Instance, current: Instance, rebuild):
    """Drop parts of ``node`` that only repeat objects of the inserted ``current`` tree."""
    if node is current or node.primitive is not None:
        return node
    new_parts, changed = [], False
    for role, child in node.parts:
        if child is not current and not _contains(child, current) and child.primitives <= current.primitives:
            changed = True
            continue
        sub = _absorb(child, current, rebuild)
        if sub is None:
            return None
        changed |= sub is not child
        new_parts.append((role, sub))
    if not changed:
        return node
    if not new_parts:
        return None
    return rebuild(node, tuple(new_parts))


def _substitute(node: Instance, target: str, replacement: Instance, rebuild):
    """Replace the leaf for primitive ``target`` below ``node`` by ``replacement``."""
    for k, (role, child) in enumerate(node.parts):
        if target not in child.primitives:
            continue
        if child.primitive is not None:
            new_child = replacement
        else:
            new_child = _substitute(child, target, replacement, rebuild)
            if new_child is None:
                return None
        new_parts = node.parts[:k] + ((role, new_child),) + node.parts[k + 1:]
        return rebuild(node, new_parts)
    return None
