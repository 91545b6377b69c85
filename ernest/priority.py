"""The order of the search: what a state costs, what it still needs, how it is ranked.

The cost of a solution is ``g = Σ(1 − J) + u · unexplained + r · trees`` (see
:mod:`ernest.analysis`); a state that is not a solution is ranked by ``f`` = what it has
given up so far plus at least one tree or one unexplained primitive. Ties are broken by
the search loop (:mod:`ernest.search`).

Examples
--------
>>> from ernest.kbload import loads_kb
>>> kb = loads_kb('''
... name: ab
... goal: S
... concepts:
...   S: {parts: [a, b], ordered: true}
...   a: {primitive: true}
...   b: {primitive: true}
... ''')
>>> costs = Costs(kb, kb.control, total=2)
>>> from ernest.state import Frame, State
>>> costs.pending_need((Frame("S", 0, agenda=(0, 1)),))
2
>>> costs.priority(State()), costs.goal_cost(State())
(0.0, 2.0)
"""
from __future__ import annotations

import math
from typing import Sequence

from .control import Control
from .model import KnowledgeBase
from .state import Frame, State


class Costs:
    """Costs, estimates and feasibility of states for one analysis."""

    def __init__(self, kb: KnowledgeBase, control: Control, total: int):
        self.kb = kb
        self.control = control
        self.total = total
        self.unexplained_cost = control.unexplained_cost
        self.root_cost = control.root_cost
        self.resolution = control.cost_resolution
        # every solution either keeps a tree or leaves a primitive unexplained
        self.estimate = min(self.root_cost, self.unexplained_cost) if total else 0.0
        # depends on the KB alone: kept with it, not rebuilt per analysis
        self._need_cache: dict = kb.memo("part_needs")

    def pending_need(self, stack: Sequence[Frame]) -> int:
        """Least number of further primitives the pending parts of ``stack`` need."""
        if not stack:
            return 0
        need = 0
        for f in stack[:-1]:  # (a loop, not sum over a generator: this runs for every state)
            need += (f.__dict__.get("_need") or self._frame_need(f))[0]
        return need + self._frame_need(stack[-1])[1]

    def _frame_need(self, frame: Frame) -> tuple[int, int]:
        """What ``frame`` still needs below the top of a stack and at its top (cached on the
        frame: the search asks again for every state that shares it)."""
        cached = frame.__dict__.get("_need")
        if cached is None:
            needs = self._needs(frame.concept, frame.modality)
            counts: dict = {}
            for i, _ in frame.bound:
                counts[i] = counts.get(i, 0) + 1
            below = at_top = 0
            for idx in frame.agenda:
                lo, each = needs[idx]
                if lo == 0:
                    continue
                have = counts.get(idx, 0)
                if have < lo:
                    at_top += (lo - have) * each
                if idx == frame.agenda[0] and have < lo:
                    have += 1   # below the top, the frame above fills this part
                if have < lo:
                    below += (lo - have) * each
            cached = (below, at_top)
            object.__setattr__(frame, "_need", cached)
        return cached

    def _needs(self, concept: str, modality: int) -> list[tuple[int, int]]:
        """Per part link of a modality: its minimum count and the least primitives each needs."""
        key = (concept, modality)
        cached = self._need_cache.get(key)
        if cached is None:
            parts = self.kb.concepts[concept].modalities[modality].parts
            cached = [(p.min, self.kb.min_primitives(p.concept)) for p in parts]
            self._need_cache[key] = cached
        return cached

    def feasible(self, state: State) -> bool:
        """False when the state's pending parts need more primitives than remain."""
        if not self.control.prune_infeasible:
            return True
        # with conjoin, primitives of other finished trees may be shared by the current one
        taken = len(state.tree_primitives()) if self.control.conjoin else len(state.used)
        stack = state.stack
        # a shared (chart) derivation must not depend on what the frames below it still need
        for k in range(len(stack) - 1, -1, -1):
            if stack[k].memo is not None:
                stack = stack[k:]
                break
        return taken + self.pending_need(stack) <= self.total

    def priority(self, state: State) -> float:
        """f of a state that is not a solution: its cost so far, the primitives it examined
        and left unexplained (they may still be used later, so this is a guess, not a bound),
        one tree -- at least the estimate min(r, u)."""
        given_up = len(state.examined - state.used)
        # trees may still be conjoined into one: count one
        so_far = self.unexplained_cost * given_up + self.root_cost * min(1, len(state.roots))
        return state.cost + max(so_far, self.estimate)

    def goal_cost(self, state: State) -> float:
        """g of a solution."""
        unexplained = self.total - len(state.used)
        return state.cost + self.unexplained_cost * unexplained + self.root_cost * len(state.roots)

    def key(self, f: float) -> float:
        """``f`` rounded down to the control's cost resolution (ties count as equal)."""
        return math.floor(f / self.resolution + 1e-9) * self.resolution
