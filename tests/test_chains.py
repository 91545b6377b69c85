"""Chains of bolted assemblies and their disassembly (thesis 3.3.1, 4.1, C.2)."""
import doctest
from pathlib import Path

import pytest

import baufix_kb.chains as chains_mod
import baufix_kb.generate as generate_mod
from baufix_kb.chains import (Attachment, assembly_from_chains, assembly_from_plan,
                              decompositions, disassemble, format_subassembly)
from baufix_kb.generate import random_assembly
from baufix_kb.plans import parse_plan, read_plan
from ernest.errors import ErnestError, InputError

PLANS = Path(__file__).resolve().parents[1] / "examples" / "baufix" / "plans"


def test_doctests():
    for mod in (chains_mod, generate_mod):
        assert doctest.testmod(mod).failed == 0


def test_chains_of_fig_3_18_plan():
    a = assembly_from_plan(read_plan(PLANS / "fig3-18b.txt"))
    assert a.chains == {"BOLT2": ("BOLT2", "CUBE1"), "BOLT1": ("BOLT1", "BAR1", "CUBE1")}
    assert a.slots[("BOLT1", "BAR1")] == Attachment(1, "a")
    assert a.hole_usage("CUBE1") == [("BOLT1", None), None, ("BOLT2", None), None]


def test_chains_of_fig_3_19_plan():
    a = assembly_from_plan(read_plan(PLANS / "fig3-19b.txt"))
    assert a.chains["BOLT1"] == ("BOLT1", "RNUT1", "RING1", "BAR1", "CUBE1")
    assert a.chains["BOLT3"] == ("BOLT3", "BAR1", "CUBE2")
    assert a.chains["BOLT2"] == ("BOLT2", "CUBE1")


def test_detaching_cube2_from_bolt2_in_fig_4_1a():
    # 4.1: {BOLT2 ⊑ RNUT1}, {BOLT1 ⊑ BAR1 ⊑ CUBE1, BOLT3 ⊑ CUBE1}, {CUBE2}
    a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "RNUT1", "BAR1", "CUBE2"],
                              ["BOLT3", "CUBE1"]])
    d = disassemble(a.whole(), "BOLT2", a)
    assert [p.objects for p in d.parts] == [frozenset({"BOLT2", "RNUT1"}),
                                            frozenset({"BOLT1", "BAR1", "CUBE1", "BOLT3"}),
                                            frozenset({"CUBE2"})]
    assert d.parts[0].chains == frozenset({("BOLT2", "RNUT1")})
    assert d.parts[1].chains == frozenset({("BOLT1", "BAR1", "CUBE1"), ("BOLT3", "CUBE1")})
    assert d.parts[2].elementary
    assert d.functions == (frozenset({"BP"}), frozenset({"MP"}), frozenset({"NP"}))


def test_loosening_releases_only_objects_above_the_last_nut():
    a = assembly_from_plan(read_plan(PLANS / "fig3-19b.txt"))
    d = disassemble(a.whole(), "BOLT1", a)
    assert [format_subassembly(p) for p in d.parts] == [
        "BOLT1 < RNUT1", "RING1", "BOLT3 < BAR1 < CUBE2", "BOLT2 < CUBE1"]
    assert [sorted(f) for f in d.functions] == [["BP"], ["MP"], ["MP"], ["NP"]]


def test_misc_nut_part():
    # App. A.2: a bar released from BOLT1 stays fixed to the nut part by another bolt
    # (a frame of two bars and two cubes)
    a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "BAR1", "CUBE2"],
                              ["BOLT3", "BAR2", "CUBE1"], ["BOLT4", "BAR2", "CUBE2"]])
    d = disassemble(a.whole(), "BOLT1", a)
    assert len(d.parts) == 2
    assert d.functions == (frozenset({"BP"}), frozenset({"MP", "NP"}))
    # the order BAR1 before CUBE1 is kept as a constraint of the nut part
    assert ("BAR1", "CUBE1") in d.parts[1].orders


def test_non_sequential_split_is_no_decomposition():
    # BOLT1's bar and cube stay connected through BOLT2 with the ring between them:
    # the pieces cannot be put onto BOLT1 one after the other
    a = assembly_from_chains([["BOLT1", "BAR1", "RING1", "CUBE1"],
                              ["BOLT2", "BAR1", "CUBE2"], ["BOLT3", "BAR2", "CUBE2"],
                              ["BOLT4", "BAR2", "CUBE1"]])
    assert disassemble(a.whole(), "BOLT1", a) is None
    assert [d.bolt for d in decompositions(a.whole(), a)] == ["BOLT2", "BOLT3", "BOLT4"]


def test_lone_bolt_and_unknown_bolt():
    a = assembly_from_chains([["BOLT1", "CUBE1"]])
    assert disassemble(a.whole(), "BOLT9", a) is None
    d = disassemble(a.whole(), "BOLT1", a)
    assert [format_subassembly(p) for p in d.parts] == ["BOLT1", "CUBE1"]


@pytest.mark.parametrize("chains,message", [
    ([["BOLT1", "BAR1"]], "not in a nut"),
    ([["BOLT1", "BOLT2", "CUBE1"]], "attached to"),
    ([["BOLT1", "BAR1", "BAR1", "CUBE1"]], "repeated"),
    ([["CUBE1", "BOLT1"]], "does not start"),
])
def test_invalid_chains(chains, message):
    with pytest.raises(InputError, match=message):
        assembly_from_chains(chains)


def test_plan_with_duplicate_object_is_an_error():
    p = parse_plan("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () "
                   "ASSEMBLY(ComplexNut) BOLT2 BAR1 (BOLT2,a) () () CUBE1 (BOLT1) (BOLT2) () ()",
                   file="dup.txt")
    with pytest.raises(ErnestError, match="dup.txt.*twice"):
        assembly_from_plan(p)


@pytest.mark.parametrize("n", [1, 2, 5, 9])
def test_random_assemblies_are_feasible(n):
    for seed in range(5):
        a = random_assembly(n, seed)
        assert len(a.bolts) == n
        a.validate()
        # connected
        w = a.whole()
        seen, stack = {a.bolts[0]}, [a.bolts[0]]
        while stack:
            o = stack.pop()
            for c in w.chains:
                if o in c:
                    for x in c:
                        if x not in seen:
                            seen.add(x)
                            stack.append(x)
        assert seen == set(a.types)
        for bolt, chain in a.chains.items():
            assert len(chain) - 2 <= 3  # bolt lengths: at most three misc objects
            assert a.types[chain[-1]] in ("CUBE", "RNUT")
            sides = {a.slots[(bolt, o)].side for o in chain if a.types[o] == "BAR"}
            assert len(sides) <= 1
        for o, t in a.types.items():
            assert a.holes[o] == {"BOLT": 0, "CUBE": 4, "RNUT": 1, "RING": 1}.get(t, a.holes[o])
            if t == "BAR":
                assert a.holes[o] in (3, 5, 7)


def test_random_assembly_rejects_zero_bolts():
    with pytest.raises(ErnestError):
        random_assembly(0)
