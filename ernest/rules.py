"""The successor rules of the search: what can follow an analysis state.

:class:`Rules` knows the KB, the control, the primitives and the search tree it records
pruned alternatives in; :meth:`Rules.successors` applies the rules named in
:mod:`ernest.analysis` (expand, link, skip, instantiate, role, conjoin, start, fallback,
keep, drop). Hooks are called here, each with its typed context, and what they return is
checked against the hook's contract (:mod:`ernest.state`).
"""
from __future__ import annotations

from typing import Mapping

from .control import Control
from .errors import ErnestError, ExpressionError, InputError, KnowledgeBaseError
from .expressions import as_judgment
from .instances import Instance, Primitive, conjoin
from .model import Computation, KnowledgeBase, PartLink, Role
from .priority import Costs
from .state import (Candidate, Dataset, Frame, PartContext, RoleContext, SearchContext, State,
                    ValueContext, Verdict)


class HookContractError(KnowledgeBaseError):
    """A hook function returned something its contract does not allow."""


_EMPTY = State()


class Chart:
    """Finished derivations shared between search states (an Earley-like chart).

    A top-down expansion of concept ``C`` is keyed by ``(C, primitives used, least number of
    primitives the pending parts below still need)``. The first state that expands a key
    derives it; every later state that reaches the same key waits instead, and is handed
    each finished instance of the key (``done``), those found before and those found after.
    So a sub-goal is derived once, a dead one explored once, and left recursion ends.

    That is sound only where nothing but the key decides what a derivation can find: the
    candidate hooks and functions of every concept below ``C`` must look at no more of the
    state than what it has used. The engine knows this from the functions themselves: a
    function marked ``context_free = True`` (as :func:`ernest.sequential` is), the default
    candidate rule and expressions qualify; any other function makes its concept, and every
    concept above it, fall back to the plain search. ``control.memoize: false`` turns the
    chart off, and so does ``conjoin`` (candidates may then come from other trees).
    """

    def __init__(self, kb: KnowledgeBase, control: Control):
        self.kb = kb
        self.predicted: set = set()
        self.waiters: dict = {}
        self.done: dict = {}
        self.seen: dict = {}
        # soundness depends on the KB alone: kept with it, not rechecked per analysis
        self._sound: dict[str, bool] = kb.memo("chart_sound")

    def pure(self, concept: str) -> bool:
        """A concept of syntax only (no attributes, restrictions, judgment): its modified
        concepts may be packed -- two whose parts cover the same primitives have the same
        future and cost, as Earley items ignore where the parts before the dot split."""
        k = self.kb.concepts[concept]
        return not k.attributes and not k.restrictions and k.judgment is None

    def sound(self, concept: str) -> bool:
        """Whether derivations of ``concept`` depend on nothing but their chart key."""
        if concept not in self._sound:
            self._sound[concept] = self._check(concept)
        return self._sound[concept]

    def _check(self, concept: str) -> bool:
        seen, todo = set(), [concept]
        kb_hook = self.kb.hooks.get("candidates")
        while todo:
            name = todo.pop()
            for c in self.kb.specializations(name):
                if c in seen:
                    continue
                seen.add(c)
                k = self.kb.concepts[c]
                hook = k.hooks.get("candidates", kb_hook)
                comps = [hook] + list(k.attributes.values()) + [r.computation for r in k.restrictions]
                comps.append(k.judgment)
                for comp in comps:
                    if comp is not None and comp.function is not None and \
                            not getattr(comp.function, "context_free", False):
                        return False
                for mod in k.modalities:
                    for p in mod.parts:
                        if p.context_dependent:
                            return False
                        todo.append(p.concept)
        return True


class Rules:
    """The successor rules for one analysis (one KB, one control, one dataset)."""

    def __init__(self, kb: KnowledgeBase, control: Control, dataset: Dataset, costs: Costs, tree):
        self.kb = kb
        self.control = control
        self.dataset = dataset
        self.costs = costs
        self.tree = tree
        self.primitives = {p.id: p for p in dataset.primitives}
        if len(self.primitives) != len(dataset.primitives):
            raise InputError("primitive ids must be unique", dataset.source)
        self.order = [p.id for p in dataset.primitives]
        self.strategy = control.strategy
        self.conjoin = control.conjoin
        self.fallback = control.falls_back
        self.total = len(self.primitives)
        self.chart = Chart(kb, control) if control.memoize and not control.conjoin else None

    def ctx(self, state, kind=SearchContext, **kw):
        return kind(self.kb, state, self.primitives, self.order, self.dataset.meta, **kw)

    def call(self, comp: Computation, ctx: SearchContext):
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
        # fields written out: dataclasses.replace is the search's most expensive call
        base = parent if parent is not None else _EMPTY
        fields = {"roots": base.roots, "stack": base.stack, "used": base.used,
                  "examined": base.examined, "cost": base.cost,
                  "depth": base.depth + 1 if parent is not None else 0, "rule": base.rule,
                  "concept": base.concept, "detail": base.detail, "fresh_root": False}
        fields.update(changes)
        return State(id=self.tree.next_id(), parent=parent.id if parent is not None else None, **fields)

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
        now_pending = self.costs.pending_need(state.stack)
        key = None
        if self.chart is not None and self.chart.sound(concept):
            key = (concept, state.used)
            if key in self.chart.predicted:
                if waiting is None:   # the goal again at the root: nothing new to find
                    return []
                # the derivations of this concept from here are being made elsewhere: wait
                # for them (and take those already finished), never derive them again
                self.chart.waiters.setdefault(key, []).append(state)
                self.prune(state, "expand", concept, f"shares the derivation of {concept} after "
                                                     f"{now_used} primitives (chart)")
                return [self.deliver(state, inst, cost) for inst, cost in self.chart.done.get(key, ())]
            self.chart.predicted.add(key)
        for frame in state.stack:
            if frame.concept == concept and frame.created_used == now_used and \
                    frame.created_pending == now_pending and frame.origin == "top-down":
                self.prune(state, "expand", concept, "cycle: the same concept again with nothing gained")
                return []
        for cname, m, agenda, detail in self._modalities(concept):
            frame = Frame(cname, m, agenda=agenda, waiting=waiting,
                          origin="top-down", created_used=now_used, created_pending=now_pending,
                          created_cost=state.cost, memo=key,
                          packed=key is not None and self.chart.pure(cname) and self.control.k_best == 1)
            s = self.new_state(state, stack=state.stack + (frame,), rule="expand",
                               concept=cname, detail=detail)
            out.append(s)
        return out

    def _modalities(self, concept: str) -> list[tuple]:
        """(concept, modality, agenda, detail) of every modality of ``concept`` and its
        specializations, in KB order (kept with the KB: every expansion asks for them)."""
        cache = self.kb.memo("expansions")
        out = cache.get(concept)
        if out is None:
            out = []
            for cname in self.kb.specializations(concept):
                for m, mod in enumerate(self.kb.concepts[cname].modalities):
                    detail = mod.name or " ".join(p.concept for p in mod.parts)
                    out.append((cname, m, tuple(range(len(mod.parts))), f"modality {m + 1}: {detail}"))
            cache[concept] = out
        return out

    def _expandable(self, concept: str) -> bool:
        """Whether ``concept`` or a specialization has modalities to expand."""
        cache = self.kb.memo("expandable")
        ok = cache.get(concept)
        if ok is None:
            ok = cache[concept] = any(not self.kb.concepts[s].is_primitive
                                      for s in self.kb.specializations(concept))
        return ok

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
            if link.expand and self._expandable(link.concept):
                out.extend(self.expand(state, link.concept, waiting=idx))
        if have >= link.min:
            done = frame.evolve(agenda=frame.agenda[1:])
            out.append(self.new_state(state, stack=state.stack[:-1] + (done,), rule="skip",
                                      concept=frame.concept,
                                      detail=f"no (more) {link.role}"))
        return out

    def candidates(self, state: State, frame: Frame, link: PartLink) -> list[Candidate]:
        comp = self.hook("candidates", frame.concept)
        if comp is None:
            items = [pid for pid in self.order if pid not in state.used]
        else:
            items = self.call(comp, self.ctx(state, PartContext, frame=frame, part=link))
            items = _contract(comp, items, Candidate)
        out = []
        for item in items:
            cand = item if isinstance(item, Candidate) else Candidate(item)
            if isinstance(cand.item, Instance):
                if cand.item.primitives & state.tree_primitives() or \
                        not self.kb.is_a(cand.item.concept, link.concept):
                    continue
            else:
                p = self.primitives.get(cand.item)
                if p is None:
                    raise HookContractError(f"{comp.function_name}: candidate hook offered unknown "
                                            f"primitive {cand.item!r}")
                # without conjoin, what the trees under construction hold is used
                if p.id in state.used if not self.conjoin else p.id in state.tree_primitives():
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
            new_frame = frame.evolve(bound=bound, agenda=agenda, notes=notes)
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
        ctx = self.ctx(state, ValueContext, concept=cname, primitive=p)
        ok, reason = self.compute(c, ctx)
        if not ok:
            self.prune(state, "link", cname, reason)
            return None
        j = self.judge(c, ctx) if c.judgment else judgment
        return Instance.of_primitive(p, cname, attributes=dict(ctx.values), judgment=j)

    def compute(self, concept, ctx: ValueContext) -> tuple[bool, str]:
        """Compute attributes, then check restrictions; (ok, reason)."""
        try:
            for name, comp in concept.attributes.items():
                ctx.values[name] = self.call(comp, ctx)
            for r in concept.restrictions:
                res = self.call(r.computation, ctx)
                reason = None
                if isinstance(res, Verdict):
                    res, reason = res.ok, res.reason
                elif not isinstance(res, bool):
                    raise HookContractError(f"restriction {r.name!r} of {concept.name} gave "
                                            f"{type(res).__name__}, expected a bool or a Verdict")
                if not res:
                    return False, f"restriction {r.name!r} of {concept.name} failed" + (
                        f": {reason}" if reason else "")
        except ExpressionError as exc:
            return False, f"{concept.name}: {exc}"
        return True, ""

    def judge(self, concept, ctx: ValueContext) -> float:
        """The concept's judgment of a new instance: a finite number in [0, 1]."""
        j = self.call(concept.judgment, ctx)
        try:
            return as_judgment(j, concept.judgment.source)
        except ExpressionError as exc:   # the one check of judgments, raised as a broken contract
            raise HookContractError(f"{concept.name}: {exc.message}", self.kb.source) from None

    def make_instance(self, state, concept_name: str, modality: int, parts, notes=()) -> tuple[Instance | None, str]:
        concept = self.kb.concepts[concept_name]
        by_role: dict[str, list[Instance]] = {}
        for role, inst in parts:
            by_role.setdefault(role, []).append(inst)
        frame = Frame(concept_name, modality, notes=tuple(notes))
        ctx = self.ctx(state, ValueContext, frame=frame, concept=concept_name, parts=by_role)
        ok, reason = self.compute(concept, ctx)
        if not ok:
            return None, reason
        try:
            j = self.judge(concept, ctx) if concept.judgment else 1.0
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
        delivered = []
        if frame.memo is not None:
            delivered = self.complete(frame.memo, inst, cost - frame.created_cost)
        if rest and frame.waiting is not None:
            below = rest[-1]
            link = self.kb.concepts[below.concept].modalities[below.modality].parts[frame.waiting]
            agenda = below.agenda
            if link.max is not None and below.count(frame.waiting) + 1 >= link.max:
                agenda = agenda[1:]
            new_below = below.evolve(bound=below.bound + ((frame.waiting, inst),), agenda=agenda)
            return [self.new_state(state, stack=rest[:-1] + (new_below,), cost=cost,
                                   rule="instantiate", concept=inst.concept,
                                   detail=f"{inst.concept} as {link.role} of {below.concept}")] + delivered
        return [self.new_state(state, stack=rest, roots=state.roots + (inst,), cost=cost,
                               rule="instantiate", concept=inst.concept, fresh_root=True,
                               detail=f"{inst.concept} instance ({len(inst.primitives)} primitives)")] + delivered

    # -- the chart -----------------------------------------------------------------------
    def complete(self, key, inst: Instance, cost: float) -> list[State]:
        """A derivation of chart entry ``key`` finished: keep it, hand it to every waiter."""
        # packed: instances of one concept over the same primitives with the same attributes
        # are interchangeable for every waiter; the first k (best first) are kept
        sig = (inst.concept, inst.primitives, inst._attribute_key())
        have = self.chart.seen.setdefault(key, {})
        if have.get(sig, 0) >= self.control.k_best:
            return []
        have[sig] = have.get(sig, 0) + 1
        self.chart.done.setdefault(key, []).append((inst, cost))
        return [self.deliver(w, inst, cost) for w in self.chart.waiters.get(key, ())]

    def deliver(self, waiter: State, inst: Instance, cost: float) -> State:
        """``waiter`` with a finished instance of the chart in its pending part."""
        frame = waiter.focus
        idx = frame.agenda[0]
        link = self.kb.concepts[frame.concept].modalities[frame.modality].parts[idx]
        agenda = frame.agenda
        if link.max is not None and frame.count(idx) + 1 >= link.max:
            agenda = agenda[1:]
        new_frame = frame.evolve(bound=frame.bound + ((idx, inst),), agenda=agenda)
        return self.new_state(waiter, stack=waiter.stack[:-1] + (new_frame,),
                              used=waiter.used | inst.primitives, examined=waiter.examined | inst.primitives,
                              cost=waiter.cost + cost, rule="chart", concept=inst.concept,
                              detail=f"{inst.concept} as {link.role} of {frame.concept} (from the chart)")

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
            out = [keep] + out if self.control.keep_first else out + [keep]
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
        ctx = self.ctx(state, RoleContext, instance=inst)
        return list(_contract(comp, self.call(comp, ctx), Role))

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
        anchor = self.control.anchor
        comp = self.hook("start", anchor) if anchor else self.hook("start")
        if comp is not None:
            items = _contract(comp, self.call(comp, self.ctx(state)), Candidate)
        else:
            items = [pid for pid in self.order if pid not in state.examined]
        items = [c if isinstance(c, Candidate) else Candidate(c) for c in items]
        for c in items:
            if c.item not in self.primitives:
                raise HookContractError(f"{comp.function_name}: start hook offered unknown primitive {c.item!r}")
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
            done = self.call(comp, self.ctx(state))
            if not isinstance(done, bool):
                raise HookContractError(f"{comp.function_name}: goal condition gave "
                                        f"{type(done).__name__}, expected a bool")
            return done
        if self.strategy == "top-down":
            return (len(state.roots) == 1 and self.kb.is_a(state.roots[0].concept, self.kb.goal)
                    and len(state.used) == self.total)
        return len(state.examined | state.used) == self.total
    def prune(self, state: State, rule: str, concept: str, reason: str):
        self.tree.prune(state, rule, concept, reason)


def _contract(comp: Computation, result, kind) -> list:
    """The list a hook returned, checked to hold only items of ``kind``."""
    name = kind.__name__
    if result is None:
        return []
    if isinstance(result, (str, bytes)) or not hasattr(result, "__iter__"):
        raise HookContractError(f"{comp.function_name} returned {type(result).__name__}, "
                                f"expected a list of {name}")
    items = list(result)
    for item in items:
        if not isinstance(item, kind):
            raise HookContractError(f"{comp.function_name} returned a {type(item).__name__} "
                                    f"({item!r:.60}), expected {name}")
    return items



class _Env(Mapping):
    """The names an expression sees: attributes computed so far, roles, primitive data,
    frame notes, and ``kb`` (the KB's ``data``)."""

    def __init__(self, ctx: SearchContext):
        self.ctx = ctx

    def __getitem__(self, key):
        ctx = self.ctx
        values = getattr(ctx, "values", {})
        parts = getattr(ctx, "parts", {})
        primitive = getattr(ctx, "primitive", None)
        concept_name = getattr(ctx, "concept", None)
        if key in values:
            return values[key]
        if key in parts:
            filled = parts[key]
            return filled[0] if len(filled) == 1 else filled
        if key == "parts":
            return [i for v in parts.values() for i in v]
        if key == "kb":
            return ctx.kb.data
        if key == "data" and primitive is not None:
            return dict(primitive.data)
        if key == "notes":
            return ctx.frame_notes()
        if primitive is not None:
            try:
                return primitive.value(key)
            except ExpressionError:
                pass
        if concept_name is not None:
            concept = ctx.kb.concepts[concept_name]
            for mod in concept.modalities:
                for p in mod.parts:
                    if p.role == key:
                        return [] if p.max != 1 else None
        raise KeyError(key)

    def __iter__(self):
        return iter(())

    def __len__(self):
        return 0
