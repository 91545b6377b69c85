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

from .control import Control
from .model import KnowledgeBase
from .priority import Costs
from .rules import HookContractError, Rules
from .search import MAX_DEAD_ENDS, Budget, SearchTree, best_first
from .state import (AnalysisResult, Candidate, Context, Dataset, Frame, PartContext, RoleContext,
                    SearchContext, Solution, State, ValueContext, Verdict)

__all__ = ["analyze", "make_rules", "AnalysisResult", "Budget", "Candidate", "Context", "Dataset", "Frame",
           "HookContractError", "PartContext", "RoleContext", "SearchContext", "Solution", "State",
           "ValueContext", "Verdict", "MAX_DEAD_ENDS"]


def make_rules(kb: KnowledgeBase, dataset: Dataset, control: Control | None = None,
               record_tree: bool = True) -> Rules:
    """The successor rules (with their costs and search tree) of one analysis."""
    control = control or kb.control
    costs = Costs(kb, control, total=len(dataset.primitives))
    return Rules(kb, control, dataset, costs, SearchTree(record_tree))


def analyze(kb: KnowledgeBase, dataset: Dataset, *, max_nodes: int | None = None,
            max_seconds: float | None = None, k_best: int | None = None,
            strategy: str | None = None, record_tree: bool = True,
            control: Control | None = None, deadline: float | None = None) -> AnalysisResult:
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
    control : the control to use instead of ``kb.control`` (e.g. a variant of it); the
        keyword options above override it.
    deadline : a ``time.monotonic()`` instant shared by every search of a job; the search
        stops there (``partial``, reason ``time budget``) whatever ``max_seconds`` says.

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
    control = (control or kb.control).with_options(max_nodes=max_nodes, max_seconds=max_seconds,
                                                   k_best=k_best, strategy=strategy)
    budget = Budget.from_seconds(control.max_nodes, control.max_seconds)
    if deadline is not None:
        budget.deadline = deadline if budget.deadline is None else min(deadline, budget.deadline)
    rules = make_rules(kb, dataset, control, record_tree)
    costs, tree = rules.costs, rules.tree
    outcome = best_first(rules.initial(), rules, costs, tree, budget, control.k_best,
                         merge=control.merge_equivalent)
    stats = dict(outcome.stats, primitives=len(dataset.primitives))
    return AnalysisResult(outcome.solutions, tree.graph, outcome.partial, outcome.reason, stats,
                          outcome.best_partial, kb, dataset, outcome.dead_ends)
