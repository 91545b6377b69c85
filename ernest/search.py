"""The best-first loop, and the search tree it records.

:func:`best_first` knows nothing of concepts: it pops the state of lowest rank, asks the
rules for its successors, merges equivalent states, and stops at ``k_best`` solutions or
when a budget ends -- the node budget, or a deadline on the monotonic clock that the whole
analysis job shares (:class:`Budget`), so ``--max-seconds`` holds for a whole command.
"""
from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass, field, replace

import networkx as nx

from .state import Solution, State

MAX_DEAD_ENDS = 20   # deepest states where a modified concept could not go on


@dataclass
class Budget:
    """Node budget of one search and a deadline (``time.monotonic()`` seconds) that may be
    shared by every search of a job; ``deadline=None`` means no time limit.

    >>> Budget(10).expired()
    False
    >>> Budget(10, deadline=time.monotonic() - 1).expired()
    True
    """

    max_nodes: int
    deadline: float | None = None

    @classmethod
    def from_seconds(cls, max_nodes: int, seconds: float | None) -> "Budget":
        return cls(max_nodes, None if seconds is None else time.monotonic() + seconds)

    def expired(self) -> bool:
        return self.deadline is not None and time.monotonic() > self.deadline

    def remaining(self) -> float | None:
        return None if self.deadline is None else max(0.0, self.deadline - time.monotonic())


class SearchTree:
    """The search tree as a networkx DiGraph (nodes: state ids and ``("pruned", n)``),
    or nothing when recording is off."""

    def __init__(self, record: bool = True):
        self.record = record
        self.graph = nx.DiGraph()
        self._ids = itertools.count()

    def next_id(self) -> int:
        return next(self._ids)

    def add(self, state: State, status: str = "open", reason: str = "", **attrs) -> None:
        if not self.record:
            return
        self.graph.add_node(state.id, rule=state.rule, concept=state.concept, detail=state.detail,
                            cost=round(state.cost, 6), status=status, reason=reason,
                            depth=state.depth, used=len(state.used), **attrs)
        if state.parent is not None:
            self.graph.add_edge(state.parent, state.id)

    def mark(self, state: State, **attrs) -> None:
        if self.record:
            self.graph.nodes[state.id].update(attrs)

    def prune(self, state: State, rule: str, concept: str, reason: str) -> None:
        """An alternative of ``state`` that a rule refused, with the reason."""
        if not self.record:
            return
        pid = ("pruned", self.next_id())
        self.graph.add_node(pid, rule=rule, concept=concept, detail="", cost=round(state.cost, 6),
                            status="pruned", reason=reason, depth=state.depth + 1, used=len(state.used))
        self.graph.add_edge(state.id, pid)


@dataclass
class Outcome:
    """What the loop found: solutions best first, why it stopped, statistics."""

    solutions: list
    reason: str
    stats: dict
    best_partial: State | None
    dead_ends: list = field(default_factory=list)

    @property
    def partial(self) -> bool:
        return self.reason in ("node budget", "time budget")


def best_first(initial, rules, costs, tree: SearchTree, budget: Budget, k_best: int = 1,
               merge: bool = True) -> Outcome:
    """Best-first search from ``initial`` states with ``rules.successors``/``rules.is_goal``
    and ``costs.priority``/``costs.goal_cost``/``costs.feasible``.

    Ties of the rounded rank go to the state that explains more primitives, then the
    deeper one, then the one generated first -- fully deterministic."""
    t0 = time.perf_counter()
    heap: list = []
    seen: set = set()
    seq = itertools.count()
    solutions: list[Solution] = []
    expanded = generated = merged = 0
    reason = "exhausted"
    best_partial: State | None = None
    dead_ends: list[State] = []

    record = tree.record  # (the tree calls are skipped, not made, when it is off: a hot loop)

    def push(s: State):
        nonlocal generated, merged
        generated += 1
        if not costs.feasible(s):
            if record:
                tree.add(s, "pruned", "needs more primitives than remain")
            return
        if merge:
            sig = s.signature()
            if sig in seen:
                merged += 1
                if record:
                    tree.add(s, "pruned", "equivalent to an earlier state")
                return
            seen.add(sig)
        goal = rules.is_goal(s)
        f = costs.goal_cost(s) if goal else costs.priority(s)
        if record:
            tree.add(s, "open", f=round(f, 6))
        heapq.heappush(heap, (costs.key(f), -len(s.used), -s.depth, next(seq), goal, f, s))

    for s in initial:
        push(s)
    while heap:
        if expanded >= budget.max_nodes:
            reason = "node budget"
            break
        if budget.expired():
            reason = "time budget"
            break
        _, _, _, _, goal, f, state = heapq.heappop(heap)
        if goal:
            solutions.append(Solution(replace(state, cost=f)))
            tree.mark(state, status="goal", cost=f)
            if len(solutions) >= k_best:
                reason = "goal"
                break
            continue
        expanded += 1
        if record:
            tree.mark(state, status="expanded")
        if not state.stack and (best_partial is None or (len(state.used), -state.cost, -state.id) >
                                (len(best_partial.used), -best_partial.cost, -best_partial.id)):
            best_partial = state
        succ = rules.successors(state)
        if not succ and state.stack:
            dead_ends.append(state)
            if len(dead_ends) > 4 * MAX_DEAD_ENDS:
                dead_ends.sort(key=lambda s: (-len(s.used), s.id))
                del dead_ends[MAX_DEAD_ENDS:]
        for s in succ:
            push(s)
    if solutions and reason == "exhausted":
        reason = "goal"
    stats = {"expanded": expanded, "generated": generated, "merged": merged,
             "seconds": round(time.perf_counter() - t0, 6)}
    dead_ends.sort(key=lambda s: (-len(s.used), s.id))
    return Outcome(solutions, reason, stats, best_partial, dead_ends[:MAX_DEAD_ENDS])
