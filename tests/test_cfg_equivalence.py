"""App. C.1: a KB made from a grammar accepts exactly the grammar's words (lark as oracle)."""
import yaml
from hypothesis import HealthCheck, given, settings

from cfg_strategies import grammar_and_word, grammars, lark_accepts
from ernest.analysis import Dataset, analyze
from ernest.grammar import format_grammar, grammar_to_kb, kb_dict_to_grammar, knowledge_base_to_grammar, parse_grammar
from ernest.instances import leaves, walk
from ernest.kbload import dump_kb_dict, loads_kb


def kb_of(grammar):
    return loads_kb(dump_kb_dict(grammar_to_kb(grammar)), "generated.yaml")


def is_derivation(grammar, inst):
    for node in walk(inst):
        if node.primitive is not None:
            assert node.concept in grammar.terminals
            continue
        rhs = tuple(child.concept for _, child in node.parts)
        assert rhs in grammar.productions[node.concept], (node.concept, rhs)
    return True


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grammar_and_word())
def test_engine_accepts_exactly_what_lark_accepts(case):
    grammar, tokens = case
    kb = kb_of(grammar)
    result = analyze(kb, Dataset.from_tokens(tokens), max_nodes=200000, record_tree=False)
    assert not result.partial
    assert result.accepted == lark_accepts(grammar, tokens)
    if result.accepted:
        root = result.best.root
        assert root.concept == grammar.start
        assert is_derivation(grammar, root)
        assert [leaf.concept for leaf in leaves(root)] == list(tokens)


@settings(max_examples=60, deadline=None)
@given(grammars())
def test_grammar_kb_grammar_is_identity(grammar):
    assert kb_dict_to_grammar(grammar_to_kb(grammar)) == grammar
    assert knowledge_base_to_grammar(kb_of(grammar)) == grammar
    assert parse_grammar(format_grammar(grammar)) == grammar


def test_kb_yaml_round_trip_is_plain_yaml():
    g = parse_grammar("S -> S a | a")
    data = yaml.safe_load(dump_kb_dict(grammar_to_kb(g)))
    assert data["goal"] == "S"
    assert data["concepts"]["S"]["modalities"][0]["parts"][0]["concept"] == "S"


def test_left_recursion_and_unit_cycles():
    g = parse_grammar("S -> S a | B | a\nB -> S | b")
    kb = kb_of(g)
    for word, ok in [("a", True), ("b", True), ("baaa", True), ("ab", False), ("bb", False)]:
        assert analyze(kb, Dataset.from_tokens(word)).accepted == ok, word


def test_k_best_returns_distinct_trees_of_an_ambiguous_word():
    g = parse_grammar("S -> S S | a")
    kb = kb_of(g)
    r = analyze(kb, Dataset.from_tokens("aaa"), k_best=5)
    shapes = {repr(s.root) for s in r.solutions}
    assert len(shapes) == 2  # Catalan(2): (aa)a and a(aa)
