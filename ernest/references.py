"""Static checks of the names an expression uses (``kb check``), before any analysis.

An expression of concept ``C`` may name: the attributes of ``C`` (an attribute only those
computed before it), the roles of ``C``'s modalities, ``parts``, ``kb`` and ``notes``; an
expression of a primitive concept also ``data``, ``id``, ``concept`` and the fields of its
primitives. ``role.field`` must be something an instance filling ``role`` has: an attribute
or role of the role's concept or one of its specializations, ``concept``, ``judgment`` or
``primitives`` -- or, where the role may be filled by a primitive, one of the fields the
primitive concept declares (``fields:``; without that list, any field is allowed, since the
input decides). So a typo such as ``WHEEL.raduis`` is an error at load time, with the
expression's line and column.

Examples
--------
>>> from ernest.kbload import loads_kb
>>> loads_kb('''
... name: t
... goal: S
... concepts:
...   S: {parts: [R], attributes: {r: "R.radius"}}
...   R: {parts: [x], attributes: {radius: "1"}}
...   x: {primitive: true}
... ''').name
't'
>>> loads_kb('''
... name: t
... goal: S
... concepts:
...   S: {parts: [R], attributes: {r: "R.raduis"}}
...   R: {parts: [x], attributes: {radius: "1"}}
...   x: {primitive: true}
... ''', "t.yaml")
Traceback (most recent call last):
...
ernest.errors.KnowledgeBaseError: t.yaml:5:35: S: 'R.raduis': no field 'raduis' on R (R has: concept, judgment, primitives, radius, x)
"""
from __future__ import annotations

import lark

from .model import Computation, Concept

BUILTIN_NAMES = ("parts", "kb", "notes")
PRIMITIVE_NAMES = ("data", "id", "concept")
INSTANCE_FIELDS = ("concept", "judgment", "primitives")


def _references(tree) -> list[tuple[str, tuple[str, ...]]]:
    """(name, field chain) of every name an expression tree looks up."""
    out = []

    def chain(node):
        fields = []
        while isinstance(node, lark.Tree) and node.data == "getattr":
            fields.append(str(node.children[1]))
            node = node.children[0]
        return node, tuple(reversed(fields))

    todo = [tree]
    while todo:
        node = todo.pop()
        if not isinstance(node, lark.Tree):
            continue
        if node.data == "getattr":
            base, fields = chain(node)
            if isinstance(base, lark.Tree) and base.data == "name":
                out.append((str(base.children[0]), fields))
            else:
                todo.append(base)
            continue
        if node.data == "name":
            out.append((str(node.children[0]), ()))
            continue
        children = node.children[1:] if node.data == "call" else node.children
        todo.extend(c for c in children if isinstance(c, lark.Tree))
    return out


class _Fields:
    def __init__(self, concepts: dict[str, Concept], declared: dict[str, list[str] | None]):
        self.concepts = concepts
        self.declared = declared

    def specializations(self, name: str) -> list[str]:
        out, todo = [], [name]
        while todo:
            c = todo.pop()
            if c in out or c not in self.concepts:
                continue
            out.append(c)
            todo.extend(k for k, v in self.concepts.items() if c in v.specializes)
        return out

    def of(self, concept: str) -> set[str] | None:
        """What an instance filling a part of ``concept`` has; None: anything."""
        names = set(INSTANCE_FIELDS)
        for c in self.specializations(concept):
            k = self.concepts[c]
            if k.is_primitive:
                fields = self.declared.get(c)
                if fields is None:
                    return None
                names |= set(fields) | {"id"}
            names |= set(k.attributes)
            names |= {p.role for m in k.modalities for p in m.parts}
        return names

    def roles(self, concept: Concept) -> dict[str, str]:
        return {p.role: p.concept for m in concept.modalities for p in m.parts}


def check_references(concepts: dict[str, Concept], declared_fields: dict, error) -> None:
    """Call ``error(message, where)`` for every unknown name in the concepts' expressions
    (``where`` is the computation's path in the KB file)."""
    fields = _Fields(concepts, declared_fields)
    for c in concepts.values():
        roles = fields.roles(c)
        earlier: list[str] = []
        items = [(f"attribute {n!r}", comp, n) for n, comp in c.attributes.items()]
        items += [(f"restriction {r.name!r}", r.computation, None) for r in c.restrictions]
        if c.judgment is not None:
            items.append(("judgment", c.judgment, None))
        for what, comp, attr_name in items:
            if comp.expression is not None:
                visible = set(earlier) if attr_name is not None else set(c.attributes)
                for message in _problems(comp, c, roles, visible, fields, declared_fields):
                    error(f"{c.name}: {comp.expression.source!r}: {message}", comp.where)
            if attr_name is not None:
                earlier.append(attr_name)


def _problems(comp: Computation, concept: Concept, roles, visible, fields: _Fields, declared):
    from .expressions import _parser
    tree = _parser().parse(comp.expression.source)
    for name, chain in _references(tree):
        if name in visible or name in BUILTIN_NAMES:
            continue
        if concept.is_primitive:
            known = declared.get(concept.name)
            if name in PRIMITIVE_NAMES or known is None or name in known:
                continue
        if name in roles:
            if chain:
                have = fields.of(roles[name])
                if have is not None and chain[0] not in have:
                    yield (f"no field {chain[0]!r} on {name} ({roles[name]} has: "
                           f"{', '.join(sorted(have))})")
            continue
        if name in concept.attributes:
            yield f"attribute {name!r} is computed after this one"
            continue
        known = sorted(set(visible) | set(roles) | set(BUILTIN_NAMES))
        yield f"unknown name {name!r} (known here: {', '.join(known)})"
