"""Plans: grammar, round trip, error positions, feasibility (thesis 3.3.1, 4.2.3, 4.3.2)."""
from __future__ import annotations

import doctest
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from baufix_kb import plans
from baufix_kb.plans import (Assembly, Part, Plan, Slot, check_feasibility, format_plan,
                             parse_plan, read_plan)
from ernest.errors import InputError

PLANS = Path(__file__).resolve().parent.parent / "examples" / "baufix" / "plans"
FIG_4_4 = ("ASSEMBLY(HighestLevel) BOLT3 ASSEMBLY(ComplexNut) BOLT2 ASSEMBLY(ComplexMisc) BOLT1 "
           "BAR1 () (BOLT1,a) () (BOLT2,a) () CUBE2 (BOLT1) () () () CUBE1 (BOLT2) () (BOLT3) ()")


def body(path: Path) -> str:
    return " ".join(l.strip() for l in path.read_text().splitlines()
                    if l.strip() and not l.lstrip().startswith("#"))


def test_doctests():
    assert doctest.testmod(plans).failed == 0


def test_fig_4_4_parses_and_prints_back_identically():
    p = parse_plan(FIG_4_4)
    assert format_plan(p) == FIG_4_4
    root = p.root
    assert root.function == "HighestLevel"
    assert root.bolt == Part("BOLT", 3)
    assert root.misc == ()
    assert isinstance(root.nut, Assembly) and root.nut.function == "ComplexNut"
    assert [o.name for o in p.objects()] == ["BOLT3", "BOLT2", "BOLT1", "BAR1", "CUBE2", "CUBE1"]
    assert [b.name for b in p.bolts()] == ["BOLT3", "BOLT2", "BOLT1"]
    bar = p.object("BAR1")
    assert bar.holes == 5 and bar.slots[1] == Slot("BOLT1", "a") and bar.slots[0] == Slot()
    assert {b: [(o.name, j) for o, j in c] for b, c in p.chains().items()} == {
        "BOLT3": [("CUBE1", 3)],
        "BOLT2": [("BAR1", 4), ("CUBE1", 1)],
        "BOLT1": [("BAR1", 2), ("CUBE2", 1)],
    }
    assert check_feasibility(p) == []


@pytest.mark.parametrize("path", sorted(PLANS.glob("*.txt")), ids=lambda p: p.name)
def test_example_plans_round_trip_and_are_feasible(path):
    p = read_plan(path)
    assert p.file == str(path)
    text = format_plan(p)
    assert parse_plan(text) == p
    assert format_plan(parse_plan(text)) == text
    if "Highest Level" not in body(path):
        assert text == body(path)          # canonical files print back character for character
    assert check_feasibility(p) == []


def test_spaced_function_names_of_the_figures():
    p = read_plan(PLANS / "fig3-18b.txt")
    assert format_plan(p) == ("ASSEMBLY(HighestLevel) BOLT2 ASSEMBLY(ComplexNut) BOLT1 "
                              "BAR1 (BOLT1,a) () () CUBE1 (BOLT1) () (BOLT2) ()")
    assert [a.function for a in p.root.assemblies()] == ["HighestLevel", "ComplexNut"]
    p19 = read_plan(PLANS / "fig3-19b.txt")
    assert [a.function for a in p19.root.assemblies()] == [
        "HighestLevel", "ComplexBolt", "ComplexMisc", "ComplexNut"]
    assert p19 == Plan(_strip_colors(read_plan(PLANS / "fig3-1b-structure-1.txt").root))


def _strip_colors(node):
    if isinstance(node, Assembly):
        return Assembly(node.function, _strip_colors(node.bolt),
                        tuple(_strip_colors(m) for m in node.misc), _strip_colors(node.nut))
    return Part(node.kind, node.number, node.slots)


def test_fig_4_4_is_structure_5_without_colours():
    p = read_plan(PLANS / "fig2-1-structure-5.txt")
    assert Plan(_strip_colors(p.root)) == parse_plan(FIG_4_4)
    assert p.object("BOLT1").color == "yellow" and p.object("CUBE2").color == "red"


def test_whitespace_newlines_and_comments_anywhere():
    text = ("# a plan\nASSEMBLY ( Highest  Level )  # top\n  BOLT3\n ASSEMBLY(Complex Nut)\n"
            "BOLT2 ASSEMBLY(ComplexMisc) BOLT 1 BAR1 ( ) (BOLT1 , a) () (BOLT2,a)\n() CUBE2\n"
            "# between slots\n(BOLT1) () () () CUBE1 (BOLT2) () (BOLT3) ()\n# end\n")
    assert format_plan(parse_plan(text)) == FIG_4_4


def test_colours_and_coordinates_round_trip():
    text = ("ASSEMBLY(HighestLevel) BOLT1[red](10,20) BAR1 ()(1.5,2) (BOLT1,b)(3,-4.25) ()(5,6) "
            "CUBE1[yellow](100,200) (BOLT1)(7,8) () () ()")
    p = parse_plan(text)
    assert format_plan(p) == text
    assert p.object("BOLT1").color == "red" and p.object("BOLT1").xy == (10.0, 20.0)
    assert p.object("BAR1").slots[1] == Slot("BOLT1", "b", (3.0, -4.25))
    assert p.object("CUBE1").xy == (100.0, 200.0)
    assert p.object("BAR1").known_color == "wood" and p.object("CUBE1").known_color == "yellow"
    # spaces inside coordinates are allowed and vanish in canonical text
    assert format_plan(parse_plan(text.replace("(10,20)", "( 10 , 20 )"))) == text


@pytest.mark.parametrize("text, line, column, words", [
    ("ASSEMBLY(ComplexNut) BOLT1 CUBE1 (BOLT1) () () ()", 1, 10, "expected HighestLevel"),
    ("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) (X) () ()", 1, 45, "unexpected character 'X'"),
    ("ASSEMBLY(HighestLevel)\n  BOLT1 CUBE1 (BOLT1,c) () () ()", 2, 22, "expected 'a' or 'b'"),
    ("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () () () BAR1", 1, 53, "expected end of plan"),
    ("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a)\n# trailing comment\n", 1, 44,
     "unexpected end of plan"),
    ("ASSEMBLY(HighestLevel) CUBE1 BOLT1", 1, 24, "expected ASSEMBLY(...) or a bolt (BOLTn)"),
    ("ASSEMBLY(HighestLevel) BOLT1[Red] CUBE1 (BOLT1) () () ()", 1, 30, "colour"),
    ("ASSEMBLY(HighestLevel) BOLT1 RNUT1 (BOLT1) (1,2,3)", 1, 45, "unexpected character"),
    ("ASSEMBLY(HighestLevel) BOLT1 WHEEL1", 1, 30, "unexpected character 'W'"),
])
def test_syntax_errors_name_line_and_column(text, line, column, words):
    with pytest.raises(InputError) as info:
        parse_plan(text, file="p.txt")
    err = info.value
    assert (err.file, err.line, err.column) == ("p.txt", line, column), str(err)
    assert words in err.message
    assert str(err).startswith(f"p.txt:{line}:{column}: ")


@pytest.mark.parametrize("text", ["", "   \n", "# only a comment\n\n# another\n"])
def test_empty_plan(text):
    with pytest.raises(InputError, match="empty plan"):
        parse_plan(text, file="e.txt")


def test_read_plan_errors_name_the_file(tmp_path):
    with pytest.raises(InputError) as info:
        read_plan(tmp_path / "missing.txt")
    assert info.value.file == str(tmp_path / "missing.txt") and "no such file" in str(info.value)
    with pytest.raises(InputError, match="directory"):
        read_plan(tmp_path)
    bad = tmp_path / "bad.txt"
    bad.write_bytes(b"ASSEMBLY(HighestLevel) \xff\xfe")
    with pytest.raises(InputError, match="UTF-8") as info:
        read_plan(bad)
    assert info.value.file == str(bad)
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    with pytest.raises(InputError, match="empty") as info:
        read_plan(empty)
    assert info.value.file == str(empty)
    broken = tmp_path / "broken.txt"
    broken.write_text("# x\nASSEMBLY(HighestLevel) BOLT1 ?")
    with pytest.raises(InputError) as info:
        read_plan(broken)
    assert (info.value.file, info.value.line, info.value.column) == (str(broken), 2, 30)


# ---------------------------------------------------------------- feasibility problems

def problems(text):
    return check_feasibility(parse_plan(text))


def only(text, *needles):
    found = problems(text)
    assert len(found) == len(needles), found
    for n, f in zip(needles, found):
        assert n in f, (n, f)
    return found


def test_reference_to_missing_bolt():
    only("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () (BOLT7) ()",
         "slot 3 of CUBE1 (line 1, column 47) refers to BOLT7, which does not exist")


def test_reference_to_later_bolt():
    found = problems("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () (BOLT2,a) "
                     "ASSEMBLY(ComplexNut) BOLT2 CUBE1 (BOLT1) () (BOLT2) ()")
    assert any("slot 3 of BAR1" in f and "BOLT2, which comes only later" in f for f in found)


@pytest.mark.parametrize("text, needle", [
    ("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () ()", "CUBE1 (line 1, column 30) has 3 slots, a CUBE has 4"),
    ("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () () CUBE1 (BOLT1) () () ()",
     "BAR1 (line 1, column 30) has 4 slots, a BAR has 3 or 5 or 7"),
    ("ASSEMBLY(HighestLevel) BOLT1 RNUT1 (BOLT1) ()", "RNUT1 (line 1, column 30) has 2 slots, a RNUT has 1"),
    ("ASSEMBLY(HighestLevel) BOLT1 RING1 CUBE1 (BOLT1) () () ()", "RING1 (line 1, column 30) has 0 slots"),
])
def test_wrong_slot_counts(text, needle):
    found = problems(text)
    assert any(needle in f for f in found), found


def test_chain_not_ending_in_a_nut():
    found = problems("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1,a) () () CUBE1 () () () ()")
    assert any("the chain of BOLT1 (BOLT1 ⊑ BAR1) ends in BAR1, not in a nut" in f for f in found)
    found = problems("ASSEMBLY(HighestLevel) BOLT1 ASSEMBLY(ComplexMisc) BOLT2 RING1 (BOLT2) "
                     "CUBE1 (BOLT2) () () () CUBE2 (BOLT1) () () ()")
    assert any("BOLT1" in f and "holds nothing on BOLT1" in f for f in found)
    found = problems("ASSEMBLY(HighestLevel) BOLT1 RNUT1 (BOLT2) ")
    assert any("BOLT1 (line 1, column 24) carries nothing" in f for f in found)


def test_slot_used_twice():
    only("ASSEMBLY(HighestLevel) BOLT1 CUBE1 (BOLT1) () (BOLT1) ()",
         "BOLT1 is used twice on CUBE1: slots 1 and 3")
    found = problems("ASSEMBLY(HighestLevel) BOLT1 RING1 (BOLT1) RING1 (BOLT1) CUBE1 (BOLT1) () () ()")
    assert any("RING1 (line 1, column 44) appears twice in the plan (first (line 1, column 30))" in f
               for f in found), found


def test_side_flags():
    found = problems("ASSEMBLY(HighestLevel) BOLT1 BAR1 (BOLT1) () () CUBE1 (BOLT1,a) () () ()")
    assert any("slot 1 of BAR1" in f and "without a side flag" in f for f in found)
    assert any("slot 1 of CUBE1" in f and "only bar slots have one" in f for f in found)


def test_object_attached_to_no_bolt_and_nut_part_not_on_the_bolt():
    found = problems("ASSEMBLY(HighestLevel) BOLT1 BAR1 () () () CUBE1 (BOLT1) () () ()")
    assert any("BAR1 (line 1, column 30) is attached to no bolt" in f for f in found)
    assert any("misc-part BAR1" in f and "holds nothing on BOLT1" in f for f in found)


# ---------------------------------------------------------------- generated plans

def _slot(bolts, bar):
    free = st.just(Slot())
    if not bolts:
        return free
    bolt = st.sampled_from(bolts)
    held = (st.builds(Slot, bolt, st.sampled_from(["a", "b"])) if bar else st.builds(Slot, bolt))
    xy = st.one_of(st.none(), st.tuples(st.integers(-999, 999).map(float),
                                        st.floats(-1e4, 1e4, allow_nan=False).map(lambda v: round(v, 2))))
    return st.one_of(free, held).flatmap(
        lambda s: xy.map(lambda c: Slot(s.bolt, s.side, c)))


COLORS = st.one_of(st.none(), st.sampled_from(["red", "yellow", "blue", "green", "orange"]))


@st.composite
def assemblies(draw, function="HighestLevel", depth=0, counter=None):
    counter = counter if counter is not None else {}

    def number(kind):
        counter[kind] = counter.get(kind, 0) + 1
        return counter[kind]

    def obj(kind, bolts):
        n = draw(st.sampled_from(plans.SLOT_COUNTS[kind]))
        slots = tuple(draw(_slot(bolts, kind == "BAR")) for _ in range(n))
        xy = draw(st.one_of(st.none(), st.tuples(st.integers(0, 640), st.integers(0, 480))))
        xy = None if xy is None else (float(xy[0]), float(xy[1]))
        return Part(kind, number(kind), slots, draw(COLORS), xy)

    bolts = counter.setdefault("_bolts", [])
    nested = depth < 2
    if nested and draw(st.booleans()):
        bolt = draw(assemblies("ComplexBolt", depth + 1, counter))
    else:
        bolt = obj("BOLT", [])
        bolts.append(bolt.name)
    misc = []
    for _ in range(draw(st.integers(0, 2))):
        if nested and draw(st.booleans()):
            misc.append(draw(assemblies("ComplexMisc", depth + 1, counter)))
        else:
            misc.append(obj(draw(st.sampled_from(["BAR", "RING", "FELLY", "SOCKET"])), list(bolts)))
    if nested and draw(st.booleans()):
        nut = draw(assemblies("ComplexNut", depth + 1, counter))
    else:
        nut = obj(draw(st.sampled_from(["CUBE", "RNUT"])), list(bolts))
    return Assembly(function, bolt, tuple(misc), nut)


@settings(max_examples=60, deadline=None)
@given(assemblies())
def test_generated_plans_round_trip(root):
    plan = Plan(root)
    text = format_plan(plan)
    again = parse_plan(text)
    assert again == plan
    assert format_plan(again) == text
    # a pretty layout with newlines and comments parses to the same plan
    spaced = text.replace(" ASSEMBLY(", "\n  # nested\n  ASSEMBLY(").replace(") (", ")\n(")
    assert parse_plan(spaced) == plan
    check_feasibility(again)   # total: never raises on any parsable plan


def test_indented_layout_parses_to_the_same_plan():
    for path in sorted(PLANS.glob("*.txt")):
        p = read_plan(path)
        text = format_plan(p, indent=4)
        assert parse_plan(text) == p
        assert len(text.splitlines()) == sum(1 for _ in p.root.walk())


def test_nesting_depth_limit():
    def deep(n):
        return ("ASSEMBLY(HighestLevel) BOLT1 " +
                "".join(f"ASSEMBLY(ComplexNut) BOLT{i} " for i in range(2, n + 1)) +
                "CUBE1 (BOLT1) () () ()")
    p = parse_plan(deep(plans.MAX_DEPTH))
    assert p.root.depth() == plans.MAX_DEPTH
    assert len(format_plan(p)) == len(deep(plans.MAX_DEPTH))
    text = deep(plans.MAX_DEPTH + 50)
    with pytest.raises(InputError, match="nested too deeply") as info:
        parse_plan(text, file="d.txt")
    assert info.value.line == 1
    assert text[info.value.column - 1:].startswith(f"ASSEMBLY(ComplexNut) BOLT{plans.MAX_DEPTH + 1} ")


def test_cli_format_indent(capsys):
    from ernest.cli import main
    path = PLANS / "fig4-4b.txt"
    assert main(["plan", "format", str(path), "--indent", "2"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[1] == "  BOLT3" and parse_plan(out) == read_plan(path)
    assert main(["plan", "format", str(path), "--indent", "-1"]) == 2
