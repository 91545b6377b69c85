"""Learning assembly grammars from examples (thesis 3.1.2, A.2), checked with lark's Earley parser."""
import doctest
import re
from pathlib import Path

import pytest
import yaml
from lark import Lark
from lark.exceptions import LarkError

import baufix_kb.learning as learning_mod
from baufix_kb.andor import andor_graph
from baufix_kb.chains import assembly_from_chains, assembly_from_plan
from baufix_kb.generate import random_assemblies
from baufix_kb.learning import (and_or_grammar, feature_states, functional_layers,
                                functional_significance, introduce_recursion, learn_grammar,
                                mating_features, significance, structure_words)
from baufix_kb.plans import read_plan
from ernest.cli import main
from ernest.grammar import Grammar, format_grammar, kb_dict_to_grammar, parse_grammar

PLANS = Path(__file__).resolve().parents[1] / "examples" / "baufix" / "plans"
FIG_3_8 = """ASSEMBLY -> BOLT-PART NUT-PART | BOLT-PART MISC-PART NUT-PART
BOLT-PART -> BOLT
MISC-PART -> BAR
NUT-PART -> ASSEMBLY | CUBE"""


def plan_assembly(name):
    return assembly_from_plan(read_plan(PLANS / name))


def lark_parser(grammar: Grammar) -> Lark:
    """The grammar as a lark Earley grammar over space-separated terminals (the oracle)."""
    def rule(sym):
        return "r_" + re.sub(r"[^a-z0-9]", "_", sym.lower())
    lines = []
    for lhs, alts in grammar.productions.items():
        rhs = " | ".join(" ".join(rule(s) if s in grammar.productions else f'"{s}"' for s in alt)
                         for alt in alts)
        lines.append(f"{rule(lhs)}: {rhs}")
    lines.append("%ignore \" \"")
    return Lark("\n".join(lines), start=rule(grammar.start), parser="earley")


def accepts(parser: Lark, word) -> bool:
    try:
        parser.parse(" ".join(word))
        return True
    except LarkError:
        return False


def test_doctests():
    assert doctest.testmod(learning_mod).failed == 0


def test_fig_3_8_is_learned_from_fig_3_18():
    g = learn_grammar([plan_assembly("fig3-18b.txt")])
    assert format_grammar(g) == FIG_3_8
    assert g == parse_grammar(FIG_3_8)


def test_the_grammar_of_the_and_or_graph_of_fig_3_4():
    # A1 -> BOLT2 A2 | BOLT1 BAR1 A3, A2 -> BOLT1 BAR1 CUBE1, A3 -> BOLT2 CUBE1 (3.1.2)
    g, symbols = and_or_grammar(plan_assembly("fig3-18b.txt"))
    by_objects = {lhs: symbols[lhs].objects for lhs in g.productions}
    a2 = next(v for v, objs in by_objects.items() if objs == {"BOLT1", "BAR1", "CUBE1"})
    a3 = next(v for v, objs in by_objects.items() if objs == {"BOLT2", "CUBE1"})
    assert set(g.productions["A1"]) == {("BOLT2", a2), ("BOLT1", "BAR1", a3)}
    assert g.productions[a2] == (("BOLT1", "BAR1", "CUBE1"),)
    assert g.productions[a3] == (("BOLT2", "CUBE1"),)
    # step 1: six new variables f(A2), ..., f(CUBE1)
    layered = functional_layers(g)
    assert len(layered.productions) - len(g.productions) == 6


def test_fig_3_6_cube_is_the_nut_part_of_a2():
    a = plan_assembly("fig3-18b.txt")
    g, symbols = and_or_grammar(a)
    a2 = next(symbols[v] for v in g.productions if symbols[v].objects == {"BOLT1", "BAR1", "CUBE1"})
    cube = symbols["CUBE1"]
    s_a2, s_cube = feature_states(a2, a), feature_states(cube, a)
    changed = [f for f, s in s_cube.items() if s == 0 and s_a2[f] == 1]
    assert len(changed) == 1 and changed[0][0] == "CUBE1"   # {f1}: one hole of the cube
    assert significance(a2, cube, a) == {"NP"}
    assert significance(a2, symbols["BOLT1"], a) == {"BP"}
    assert significance(a2, symbols["BAR1"], a) == {"MP"}
    # cube: 4 NP features; bar: 3 MP; each bolt one BP feature per object it carries
    feats = mating_features(a)
    assert sorted(f for (o, _k), (_o, f) in feats.items() if o == "CUBE1") == ["NP"] * 4
    assert sum(1 for (o, _k) in feats if o == "BOLT1") == 2


def test_step_2_names_the_functional_variables():
    a = plan_assembly("fig3-18b.txt")
    g, symbols = and_or_grammar(a)
    g2 = functional_significance(functional_layers(g), symbols, a)
    assert set(g2.productions) == {"A1", "A2", "A3", "BOLT-PART", "MISC-PART", "NUT-PART"}
    assert set(g2.productions["NUT-PART"]) == {("A2",), ("A3",), ("CUBE1",)}


def test_recursion_for_repeated_symbols():
    g = parse_grammar("ASSEMBLY -> B M M M N\nB -> BOLT\nM -> BAR | RING\nN -> CUBE")
    r = introduce_recursion(g)
    assert r.productions["ASSEMBLY"] == (("B", "M", "N"),)
    assert set(r.productions["M"]) == {("BAR",), ("RING",), ("BAR", "M"), ("RING", "M")}


def test_fig_3_19_learns_complex_bolts_misc_recursion_and_rhomb_nuts():
    g = learn_grammar([plan_assembly("fig3-19b.txt")])
    p = g.productions
    assert ("ASSEMBLY",) in p["BOLT-PART"] and ("RNUT",) in p["NUT-PART"]
    assert ("RING", "MISC-PART") in p["MISC-PART"] and ("ASSEMBLY", "MISC-PART") in p["MISC-PART"]


def test_misc_nut_part_from_a_frame():
    # App. A.2: two bars and two cubes; loosening one bolt leaves its bar fixed to its nut
    a = assembly_from_chains([["BOLT1", "BAR1", "CUBE1"], ["BOLT2", "BAR1", "CUBE2"],
                              ["BOLT3", "BAR2", "CUBE1"], ["BOLT4", "BAR2", "CUBE2"]])
    g = learn_grammar([a])
    assert ("BOLT-PART", "MISC-NUT-PART") in g.productions["ASSEMBLY"]
    assert g.productions["MISC-NUT-PART"] == (("ASSEMBLY",),)
    parser = lark_parser(g)
    assert all(accepts(parser, w) for w in structure_words(a))


def test_united_grammar_of_all_thesis_examples_accepts_all_their_structures():
    examples = [plan_assembly(f.name) for f in sorted(PLANS.glob("*.txt"))]
    g = learn_grammar(examples)
    parser = lark_parser(g)
    words = {tuple(w) for a in examples for w in structure_words(a)}
    assert len(words) > 10
    assert all(accepts(parser, w) for w in words)
    for bad in (["CUBE", "BOLT"], ["BOLT"], ["BOLT", "BAR"], ["BAR", "BOLT", "CUBE"]):
        assert not accepts(parser, bad)
    # the union contains each example's own grammar
    for a in examples:
        own = learn_grammar([a])
        for lhs, alts in own.productions.items():
            assert set(alts) <= set(g.productions[lhs])


def test_each_example_grammar_accepts_its_structures_and_fig_3_8_language():
    g = learn_grammar([plan_assembly("fig3-18b.txt")])
    parser = lark_parser(g)
    # L = {BOLT, BOLT BAR}+ · {CUBE}  (3.1.2)
    for w in (["BOLT", "CUBE"], ["BOLT", "BAR", "CUBE"], ["BOLT", "BOLT", "BAR", "BOLT", "CUBE"]):
        assert accepts(parser, w)
    for w in (["BOLT", "BAR", "BAR", "CUBE"], ["BAR", "CUBE"], ["BOLT", "CUBE", "CUBE"]):
        assert not accepts(parser, w)


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_learned_from_random_assemblies_accepts_their_structures(n):
    examples = list(random_assemblies(n, 3, seed=11))
    parser = lark_parser(learn_grammar(examples))
    for a in examples:
        assert all(accepts(parser, w) for w in structure_words(a, limit=200))


def test_cli_learn_grammar(tmp_path, capsys):
    out = tmp_path / "kb.yaml"
    assert main(["learn-grammar", str(PLANS / "fig3-18b.txt"), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert parse_grammar(text) == parse_grammar(FIG_3_8)
    assert text.splitlines()[0].startswith("#")
    kb = yaml.safe_load(out.read_text())
    assert kb_dict_to_grammar(kb) == parse_grammar(FIG_3_8)
    assert main(["kb", "check", str(out)]) == 0
    capsys.readouterr()
    assert main(["parse-tokens", "--kb", str(out), "BOLT", "BOLT", "BAR", "CUBE"]) == 0
    assert main(["parse-tokens", "--kb", str(out), "BOLT", "BAR", "BAR", "CUBE"]) == 1
    capsys.readouterr()
    assert main(["learn-grammar", "--json", str(PLANS / "fig3-18b.txt")]) == 0
    assert '"start": "ASSEMBLY"' in capsys.readouterr().out


def test_cli_learn_grammar_round_trips_through_kb_from_grammar(tmp_path, capsys):
    assert main(["learn-grammar", *map(str, sorted(PLANS.glob("fig3-1b*.txt")))]) == 0
    g = tmp_path / "g.txt"
    g.write_text(capsys.readouterr().out)
    assert main(["kb", "from-grammar", str(g), "-o", str(tmp_path / "k.yaml")]) == 0


def test_cli_learn_grammar_bad_input(tmp_path, capsys):
    assert main(["learn-grammar", str(tmp_path / "missing.txt")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.txt" in err[0]
    bad = tmp_path / "bad.txt"
    bad.write_text("ASSEMBLY(HighestLevel) BOLT1")
    assert main(["learn-grammar", str(PLANS / "fig3-18b.txt"), str(bad)]) == 2
    assert "bad.txt:1:" in capsys.readouterr().err
    out = tmp_path / "no" / "such" / "dir" / "kb.yaml"
    assert main(["learn-grammar", str(PLANS / "fig3-18b.txt"), "-o", str(out)]) == 2
