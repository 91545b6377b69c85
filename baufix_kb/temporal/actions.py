"""Action detection (thesis 3.3.2, Fig. 3.20): Pick, Place and Connect from objects that
appear and disappear, run from the declarative rules in ``actions.yaml``.

The scene model (:class:`SceneModel`) holds the table objects and two hands; each hand
holds at most one object or one (partial) assembly (:class:`Content`). The rules name
conditions and effects from the small vocabularies :data:`CONDITIONS` and :data:`EFFECTS`;
which rule fires, in which order, with which roles, is the rule file's business.

A hand's content keeps the chain of 3.3.2 -- what was attached to its bolt-part, in order,
a sub-assembly as a nested chain -- so the result of a sequence is the partially ordered
set ``BOLTo ⊑ RING ⊑ BAR ⊑ {BOLTb ⊑ CUBE}``.

>>> m = SceneModel(load_rules())
>>> for oid, label in [("b", "BOLT"), ("r", "RING"), ("c", "CUBE")]:
...     m.table[oid] = Observed(oid, [(label, None)])
>>> for oid in ("b", "r", "c"):
...     _ = m.disappears(oid, frame=1)
>>> [h["action"] for h in m.hypotheses]
['pick', 'pick', 'connect', 'pick']
>>> _ = m.appears(Observed("x", [("BOLT", None), ("RING", None), ("CUBE", None)]), frame=2)
>>> [h["action"] for h in m.hypotheses][-2:], m.table["x"].content.chain
(['connect', 'place'], ['b', 'r', 'c'])
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import permutations
from pathlib import Path

from ernest.errors import InputError
from ernest.textfiles import read_text

RULES_FILE = Path(__file__).with_name("actions.yaml")
NUT_KINDS = ("CUBE", "RNUT")


@dataclass
class Content:
    """What a hand holds, or what an object on the table is made of."""
    chain: list                      # ids (elementary parts) and nested chains
    items: list                      # [(label, colour)] of every elementary part
    open_bolt: bool                  # a bolt whose tip is still free (a BOLT-PART)
    elementary: bool = False

    def element(self):
        """This content as one element of another chain: an id, or a nested chain."""
        return self.chain[0] if self.elementary else list(self.chain)

    def labels(self) -> Counter:
        return Counter(label for label, _ in self.items)


@dataclass
class Observed:
    """A table object: its parts' (label, colour), and what it is made of when known."""
    id: str
    items: list
    content: Content | None = None
    meta: dict = field(default_factory=dict)

    def as_content(self) -> Content:
        if self.content is not None:
            return self.content
        if len(self.items) == 1:
            label = self.items[0][0]
            return Content([self.id], list(self.items), label == "BOLT", elementary=True)
        # an assembly of unknown history: the set of its parts, one id each
        return Content([f"{self.id}/{k}" for k in range(len(self.items))], list(self.items),
                       any(lab == "BOLT" for lab, _ in self.items))


def load_rules(path=None) -> dict:
    """The rule file (default ``actions.yaml``), checked: every rule's conditions and
    effects must be known ones."""
    import yaml
    path = Path(path or RULES_FILE)
    text = read_text(str(path), "action rules")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"not YAML: {exc}", str(path)) from None
    if not isinstance(data, dict) or data.get("format") != "ernest-action-rules":
        raise InputError("not an action rule file (format: ernest-action-rules)", str(path))
    for k, r in enumerate(data.get("rules") or []):
        for cond in r.get("when") or []:
            (name, _), = cond.items()
            if name not in CONDITIONS:
                raise InputError(f"rules[{k}]: unknown condition {name!r}", str(path))
        for eff in r.get("effects") or []:
            (name, _), = eff.items()
            if name not in EFFECTS:
                raise InputError(f"rules[{k}]: unknown effect {name!r}", str(path))
        if r.get("event") not in ("appears", "disappears"):
            raise InputError(f"rules[{k}]: 'event' must be appears or disappears", str(path))
    return data


@lru_cache(maxsize=1)
def default_rules() -> dict:
    return load_rules()


# ---------------------------------------------------------------- conditions and effects
def _roles(model, c: Content) -> set:
    out = set()
    for role, spec in model.rules.get("roles", {}).items():
        if spec.get("has_open_bolt") and c.open_bolt:
            out.add(role)
        kinds = set(spec.get("kinds") or ())
        with_ = set(spec.get("assembly_with") or ())
        if c.elementary and c.items[0][0] in kinds:
            out.add(role)
        if not c.elementary and with_ & set(c.labels()):
            out.add(role)
    return out


def matches(c: Content, items: list) -> bool:
    """Does an object seen as ``items`` look like content ``c``? Most of ``c``'s parts are
    seen (a small one may be hidden, 3.3.2) and few seen parts are not in ``c`` (one, or a
    quarter of ``c``: a long bar may be seen in pieces)."""
    have = c.labels()
    seen = Counter(label for label, _ in items if label not in ("UNKNOWN", "SHADOW"))
    common = sum((have & seen).values())
    size = sum(have.values())
    return common >= max(1, 0.6 * size) and sum((seen - have).values()) <= max(1, size // 4)


def joined(a: Content, b: Content) -> Content:
    """What a hand holds after a Connect of ``a`` (the bolt-part) with ``b``."""
    closes = b.elementary and b.items[0][0] in NUT_KINDS or \
        (not b.elementary and not b.open_bolt and bool(set(b.labels()) & set(NUT_KINDS)))
    return Content(a.chain + [b.element()], a.items + b.items, a.open_bolt and not closes)


def c_no_hand_empty(model, env):
    return all(h is not None for h in model.hands)


def c_hand_empty(model, env, h):
    return model.hands[env[h]] is None


def c_holds_role(model, env, h, roles):
    c = model.hands[env[h]]
    return c is not None and bool(_roles(model, c) & set(roles))


def c_holds_matching(model, env, h, x):
    c = model.hands[env[h]]
    return c is not None and matches(c, env[x].items)


def c_joined_matching(model, env, h1, h2, x):
    a, b = model.hands[env[h1]], model.hands[env[h2]]
    return a is not None and b is not None and matches(joined(a, b), env[x].items)


def e_join(model, env, h1, h2):
    model.hands[env[h1]] = joined(model.hands[env[h1]], model.hands[env[h2]])
    model.hands[env[h2]] = None
    model.since[env[h2]] = None


def e_take(model, env, h, x):
    obj = model.table.pop(env[x].id)
    model.hands[env[h]] = obj.as_content()
    model.since[env[h]] = model.clock


def e_put(model, env, h, x):
    c = model.hands[env[h]]
    obj = env[x]
    if not c.elementary:
        c = Content(c.chain, c.items, any(lab == "BOLT" for lab, _ in c.items))
    obj.content = c
    model.table[obj.id] = obj
    model.hands[env[h]] = None
    model.since[env[h]] = None


def e_add(model, env, x):
    model.table[env[x].id] = env[x]


def e_drop(model, env, x):
    model.table.pop(env[x].id, None)


CONDITIONS = {"no_hand_empty": c_no_hand_empty, "hand_empty": c_hand_empty,
              "holds_role": c_holds_role, "holds_matching": c_holds_matching,
              "joined_matching": c_joined_matching}
EFFECTS = {"join": e_join, "take": e_take, "put": e_put, "add": e_add, "drop": e_drop}
HAND_VARS = ("h", "h1", "h2")


def _args(spec):
    return spec if isinstance(spec, list) else [spec]


class SceneModel:
    """Table objects and hands, updated by the rules event by event."""

    def __init__(self, rules: dict | None = None):
        self.rules = rules or default_rules()
        n = int(self.rules.get("hands", 2))
        self.hands: list = [None] * n
        self.since: list = [None] * n
        self.table: dict = {}
        self.hypotheses: list = []
        self.clock = 0

    def _bindings(self, rule):
        used = []
        for cond in rule.get("when") or []:
            (_, args), = cond.items()
            for a in _args(args):
                if isinstance(a, str) and a in HAND_VARS and a not in used:
                    used.append(a)
        for eff in rule.get("effects") or []:
            (_, args), = eff.items()
            for a in _args(args):
                if isinstance(a, str) and a in HAND_VARS and a not in used:
                    used.append(a)
        # hands holding their content longer first, then empty hands in index order
        order = sorted(range(len(self.hands)),
                       key=lambda i: (self.since[i] is None, self.since[i] or 0, i))
        for combo in permutations(order, len(used)):
            yield dict(zip(used, combo))

    def _event(self, kind: str, obj: Observed, frame: int) -> list:
        fired = []
        for _round in range(len(self.hands) + 2):
            self.clock += 1
            for rule in self.rules["rules"]:
                if rule["event"] != kind:
                    continue
                hit = None
                for env in self._bindings(rule):
                    env["X"] = obj
                    if all(CONDITIONS[name](self, env, *_args(args))
                           for cond in rule.get("when") or [] for name, args in cond.items()):
                        hit = env
                        break
                if hit is None:
                    continue
                before = [None if c is None else list(c.chain) for c in self.hands]
                for eff in rule.get("effects") or []:
                    (name, args), = eff.items()
                    EFFECTS[name](self, hit, *_args(args))
                rec = {"frame": frame, "action": rule["action"], "object": obj.id,
                       "hands": {str(k): v for k, v in hit.items() if k in HAND_VARS},
                       "before": before,
                       "after": [None if c is None else list(c.chain) for c in self.hands]}
                self.hypotheses.append(rec)
                fired.append(rec)
                break
            else:
                return fired
            if rule.get("then") != "again":
                return fired
        return fired

    def disappears(self, oid: str, frame: int) -> list:
        return self._event("disappears", self.table[oid], frame)

    def appears(self, obj: Observed, frame: int) -> list:
        return self._event("appears", obj, frame)

    def hand_contents(self) -> list:
        return [None if c is None else {"chain": c.chain, "parts": [list(i) for i in c.items]}
                for c in self.hands]


def poset_text(chain, names: dict) -> str:
    """``BOLT[orange] ⊑ RING[purple] ⊑ {BOLT[blue] ⊑ CUBE[yellow]}`` from ids and a name map."""
    def one(x):
        return "{" + poset_text(x, names) + "}" if isinstance(x, list) else names.get(x, str(x))
    return " ⊑ ".join(one(x) for x in chain)
