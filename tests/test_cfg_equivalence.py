"""App. C.1: a KB made from a grammar accepts exactly the grammar's words (lark as oracle)."""
import yaml
from hypothesis import HealthCheck, given, settings

from cfg_strategies import grammar_and_word, grammars, lark_accepts, long_case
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


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(long_case())
def test_long_words_and_ambiguous_grammars_agree_with_lark(case):
    # the chart keeps the engine polynomial: no budget ends, and lark's verdict is matched
    grammar, tokens = case
    result = analyze(kb_of(grammar), Dataset.from_tokens(tokens), max_nodes=400000, record_tree=False)
    assert not result.partial
    assert result.accepted == lark_accepts(grammar, tokens)
    if result.accepted:
        assert is_derivation(grammar, result.best.root)
        assert [leaf.concept for leaf in leaves(result.best.root)] == list(tokens)


def test_chart_shares_work_and_plain_search_agrees():
    from dataclasses import replace
    kb = kb_of(parse_grammar("S -> S S | a"))
    word = Dataset.from_tokens(["a"] * 8 + ["b"])
    with_chart = analyze(kb, word, record_tree=False)
    plain = analyze(replace(kb, control=replace(kb.control, memoize=False)), word,
                    record_tree=False, max_nodes=10 ** 6)
    assert not with_chart.accepted and not plain.accepted
    assert with_chart.stats["expanded"] * 4 < plain.stats["expanded"]
    for n in (1, 5, 9):
        assert analyze(kb, Dataset.from_tokens(["a"] * n)).accepted


def test_a_highly_ambiguous_grammar_with_unit_cycles_stays_cubic():
    # found by the test above: without packing modified concepts this took 121,000 nodes at
    # 30 tokens and ran out of 400,000 at 40
    from ernest.grammar import Grammar
    g = Grammar("N0", {"N0": (("N2", "N3", "N1"), ("N3",)), "N1": (("N3", "N0"), ("N2",), ("a",)),
                       "N2": (("N1",), ("N0", "N3", "N3"), ("a",)), "N3": (("N2", "N2"), ("a",))})
    kb = kb_of(g)
    sizes = {}
    for n in (10, 20):
        r = analyze(kb, Dataset.from_tokens(["a"] * n), max_nodes=400000, record_tree=False)
        assert r.accepted and not r.partial and lark_accepts(g, ["a"] * n)
        sizes[n] = r.stats["expanded"]
    assert sizes[20] < 10 * sizes[10]          # about n^3 (n^4.x before)
